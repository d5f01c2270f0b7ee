"""The figures: CLI --plot / --figure, the closed-loop plot, make_figures.

Each figure command writes a non-empty PNG of the expected pixel size for a reachable and
an unreachable case, and the data drawn equals the solver's (or the recording's) data:
the error per pass is result.error_history in mm, the stick figure's points are the
forward kinematics of result.joint_positions placed by the torso pose.
"""
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from nao_com_ik_ros import ComIkSolver, cli  # noqa: E402
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, frame_pose  # noqa: E402
from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix  # noqa: E402
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w  # noqa: E402
from nao_com_ik_ros.visualization import (  # noqa: E402
    plot_closed_loop, plot_convergence, plot_posture, record_closed_loop)
from nao_com_ik_ros.visualization.posture_figure import CHAINS, figure_size  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SOLVER = ComIkSolver(model="v50")
RESULTS = {f"case {k}": SOLVER.solve(*paper_to_w(c)) for k, c in PAPER_CASES.items()}
REACHABLE, UNREACHABLE = "A", "D"


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk."""
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def assert_png(path: Path, size: tuple[int, int]) -> None:
    assert path.is_file() and path.stat().st_size > 20_000, path
    assert png_size(path) == size


def lines_by_gid(ax) -> dict:
    return {line.get_gid(): line for line in ax.get_lines() if line.get_gid()}


def test_paper_results_are_what_the_figures_should_show():
    assert RESULTS[f"case {REACHABLE}"].status.value == "converged"
    assert RESULTS[f"case {UNREACHABLE}"].status.value == "unreachable"


# ------------------------------------------------------------------ convergence (--plot)

@pytest.mark.parametrize("case", [REACHABLE, UNREACHABLE])
def test_cli_plot_writes_png(tmp_path, case, capsys):
    path = tmp_path / f"conv_{case}.png"
    assert cli.main(["solve", "--paper", case, "--plot", str(path)]) == 0
    assert_png(path, (1000, 600))


def test_cli_plot_all_cases(tmp_path, capsys):
    path = tmp_path / "conv_all.png"
    assert cli.main(["solve", "--paper", "all", "--plot", str(path)]) == 0
    assert_png(path, (1000, 600))


def test_convergence_data_is_the_error_history(tmp_path):
    figure = plot_convergence(RESULTS, tmp_path / "c.png", tolerance=SOLVER.tolerance)
    ax = figure.axes[0]
    lines = lines_by_gid(ax)
    for label, result in RESULTS.items():
        x, y = lines[f"error:{label}"].get_data()
        np.testing.assert_array_equal(x, np.arange(1, len(result.error_history) + 1))
        np.testing.assert_allclose(y, np.asarray(result.error_history) * 1000.0, rtol=0, atol=1e-12)
    assert np.allclose(lines["tolerance"].get_ydata(), 1000.0 * SOLVER.tolerance)
    assert ax.get_yscale() == "log"
    # the cases that level off above the tolerance have their final error written
    texts = [t.get_text() for t in ax.texts]
    for case in ("D", "E"):
        result = RESULTS[f"case {case}"]
        assert result.com_error > SOLVER.tolerance
        assert f"{case}: {1000.0 * result.error_history[-1]:.2f} mm" in texts
    assert "paper cases A–E" in ax.get_title() and "NAO v50" in ax.get_title()


# ------------------------------------------------------------------ posture (--figure)

def fk_points_in_w(result):
    """The test's own FK of the result: every drawn point in W, mm."""
    model = SOLVER.model
    poses = body_poses(model, result.joint_positions)
    rot, origin = rpy_to_matrix(*result.torso_rpy), np.asarray(result.torso_position)

    def w(p):
        return 1000.0 * (origin + rot @ p)

    pts = {"Torso": w(np.zeros(3)), "Neck": w(poses["HeadYaw"][1])}
    for s in "LR":
        for name, joint in (("Hip", "HipYawPitch"), ("Knee", "KneePitch"), ("Ankle", "AnkleRoll"),
                            ("Shoulder", "ShoulderPitch"), ("Elbow", "ElbowYaw"),
                            ("Wrist", "WristYaw"), ("Hand", "Hand")):
            pts[s + name] = w(poses[s + joint][1])
        pts[s + "Sole"] = w(frame_pose(model, poses, ("l_sole", "r_sole")[s == "R"])[1])
    pts["Pelvis"] = (pts["LHip"] + pts["RHip"]) / 2.0
    return pts


@pytest.mark.parametrize("case", [REACHABLE, UNREACHABLE])
def test_cli_figure_writes_png(tmp_path, case, capsys):
    path = tmp_path / f"posture_{case}.png"
    assert cli.main(["solve", "--paper", case, "--figure", str(path)]) == 0
    width, height = figure_size(1)
    assert_png(path, (round(width * 100), round(height * 100)))


@pytest.mark.parametrize("case", [REACHABLE, UNREACHABLE])
def test_posture_draws_the_fk_of_the_result(tmp_path, case):
    label = f"case {case}"
    result = RESULTS[label]
    figure = plot_posture(SOLVER, {label: result}, tmp_path / "p.png")
    pts = fk_points_in_w(result)
    d = 1000.0 * result.ankle_distance
    # the feet are where the stance says: ankles at W's origin and (0, −d, 0), soles flat
    np.testing.assert_allclose(pts["LAnkle"], [0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(pts["RAnkle"], [0, -d, 0], atol=1e-6)
    axes = {ax.get_gid(): ax for ax in figure.axes}
    for view, (h, v) in (("front", (1, 2)), ("side", (0, 2)), ("top", (0, 1))):
        ax = axes[f"{label}:{view}"]
        lines = lines_by_gid(ax)
        for chain, names in CHAINS.items():
            x, y = lines[f"chain:{chain}"].get_data()
            expected = np.array([pts[n] for n in names])
            np.testing.assert_allclose(x, expected[:, h], atol=1e-9)
            np.testing.assert_allclose(y, expected[:, v], atol=1e-9)
        np.testing.assert_allclose(np.ravel(lines["target_com"].get_data()),
                                   1000.0 * result.target[[h, v]], atol=1e-9)
        np.testing.assert_allclose(np.ravel(lines["achieved_com"].get_data()),
                                   1000.0 * result.com[[h, v]], atol=1e-9)
        bindings = [g for g in lines if g.startswith("binding:")]
        if case == REACHABLE:
            assert bindings == []
        else:
            assert f"binding:{result.binding_joint}" in bindings
    # soles flat on the ground, with their yaw
    top = axes[f"{label}:top"]
    patches = {p.get_gid(): p for p in top.patches if p.get_gid()}
    arrows = {a.get_gid(): a for a in top.texts if a.get_gid()}
    model, poses = SOLVER.model, body_poses(SOLVER.model, result.joint_positions)
    rot, origin = rpy_to_matrix(*result.torso_rpy), np.asarray(result.torso_position)
    for side, yaw in zip("LR", result.foot_yaw):
        corners = patches[f"sole:{side}"].get_xy()[:4]
        ankle_rot, ankle = poses[side + "AnkleRoll"]
        fsr = [model.frames[f"{side}Fsr{c}_frame"][1] for c in ("FL", "FR", "RR", "RL")]
        expected = [1000.0 * (origin + rot @ (ankle + ankle_rot @ np.asarray(c))) for c in fsr]
        np.testing.assert_allclose(corners, np.array(expected)[:, :2], atol=1e-9)
        assert np.allclose(np.array(expected)[:, 2], -1000.0 * model.legs.foot_height)
        arrow = arrows[f"foot_forward:{side}"]
        toe = np.asarray(arrow.xy) - np.asarray(arrow.xyann)
        assert math.atan2(toe[1], toe[0]) == pytest.approx(yaw, abs=1e-9)
    texts = " ".join(t.get_text() for t in figure.texts)
    assert label in texts and "NAO v50" in texts and result.status.value in texts
    if case == UNREACHABLE:
        assert f"remaining COM error {1000.0 * result.com_error:.2f} mm" in texts
        assert result.binding_joint in texts


def test_cli_figure_all_cases_one_row_each(tmp_path, capsys):
    path = tmp_path / "postures.png"
    assert cli.main(["solve", "--paper", "all", "--figure", str(path)]) == 0
    width, height = figure_size(len(PAPER_CASES))
    assert_png(path, (round(width * 100), round(height * 100)))


# ------------------------------------------------------------------ closed loop

@pytest.fixture(scope="module")
def loop_recording():
    targets = [(f"paper {k}", *paper_to_w(PAPER_CASES[k])) for k in (REACHABLE, "E")]
    return record_closed_loop(targets, model="v50", hold=0.6)


def test_offline_loop_reaches_and_reports(loop_recording):
    rec = loop_recording
    assert len(rec.t) == len(rec.target) == len(rec.measured) == 120
    error_at_end_of_a = 1000.0 * math.dist(rec.measured[59], rec.target[59])
    assert error_at_end_of_a < 0.5
    assert rec.status_text[59] == "converged" and rec.status_text[-1] == "unreachable"


def test_closed_loop_plot_data_is_the_recording(tmp_path, loop_recording):
    rec = loop_recording
    path = tmp_path / "loop.png"
    figure = plot_closed_loop(rec, path)
    assert_png(path, (1000, 960))
    lines = {}
    for ax in figure.axes:
        lines.update(lines_by_gid(ax))
    t = np.asarray(rec.t)
    for i, axis in enumerate("xyz"):
        np.testing.assert_array_equal(lines[f"target:{axis}"].get_xdata(), t)
        np.testing.assert_allclose(lines[f"target:{axis}"].get_ydata(),
                                   1000.0 * np.asarray(rec.target)[:, i], atol=1e-12)
        np.testing.assert_allclose(lines[f"measured:{axis}"].get_ydata(),
                                   1000.0 * np.asarray(rec.measured)[:, i], atol=1e-12)
    np.testing.assert_allclose(
        lines["error"].get_ydata(),
        1000.0 * np.linalg.norm(np.asarray(rec.measured) - np.asarray(rec.target), axis=1))
    strip = figure.axes[-1]
    rows = {c.get_gid() for c in strip.collections if c.get_gid()}
    assert {"status:converged", "status:unreachable"} <= rows


# ------------------------------------------------------------------ make_figures, lazy import

def test_make_figures_offline(tmp_path):
    from nao_com_ik_ros.visualization.make_figures import make_figures

    written = make_figures(tmp_path / "figures", closed_loop="offline")
    assert [p.name for p in written] == ["convergence_paper_cases.png", "posture_case_A.png",
                                         "posture_case_D.png", "closed_loop_demo.png"]
    for p in written:
        assert p.is_file() and p.stat().st_size > 20_000 and png_size(p)[0] == 1000


def test_solver_cli_and_recording_do_not_import_matplotlib():
    code = ("import sys; import nao_com_ik_ros, nao_com_ik_ros.cli, nao_com_ik_ros.nodes.com_ik_controller;"
            "from nao_com_ik_ros.visualization import ClosedLoopRecording, record_closed_loop;"
            "assert 'matplotlib' not in sys.modules, 'matplotlib imported'")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
