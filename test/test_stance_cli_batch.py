"""The stance modes through the CLI and the batch call (6)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, cli

from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver(model="v50")
OLD_KEYS = {"status", "reason", "iterations", "com_error", "com", "error_history", "joint_positions",
            "torso_position", "foot_yaw", "model", "binding_joint", "target", "torso_rpy", "ankle_distance"}
NEW_KEYS = {"feet", "support", "other_ankle", "support_polygon", "support_margin"}


def run_json(capsys, *args):
    assert cli.main(["solve", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_cli_planted_json(capsys):
    out = run_json(capsys, "--com", "0.02", "-0.05", "0.2", "--rpy", "0.0", "0.15", "--feet", "planted")
    assert OLD_KEYS | NEW_KEYS <= set(out)
    assert out["feet"] == "planted" and out["support"] == "double" and out["other_ankle"] == [0.0, -0.1, 0.0]
    assert out["status"] == "converged" and len(out["torso_rpy"]) == 3 and out["torso_rpy"][:2] == [0.0, 0.15]
    assert all(abs(y) < 2e-7 for y in out["foot_yaw"])
    assert out["support_margin"] > 0 and len(out["support_polygon"]) >= 4
    direct = SOLVER.solve((0.02, -0.05, 0.2), (0.0, 0.15), feet="planted")
    assert out["torso_rpy"][2] == pytest.approx(direct.torso_rpy[2], abs=1e-12)


def test_cli_single_support_and_step(capsys):
    out = run_json(capsys, "--com", "0.01", "-0.01", "0.21", "--rpy", "0", "0.05", "--feet", "planted",
                   "--support", "left", "--other-ankle", "0", "-0.1", "0.02")
    assert out["support"] == "left" and out["other_ankle"] == [0.0, -0.1, 0.02] and len(out["support_polygon"]) == 4
    out = run_json(capsys, "--com", "0.03", "-0.05", "0.2", "--rpy", "0", "0.1", "0", "--other-ankle", "0.05",
                   "-0.11", "0", "--model", "v40")
    assert out["feet"] == "free" and out["model"] == "v40" and out["torso_rpy"] == [0.0, 0.1, 0.0]
    out = run_json(capsys, "--com", "0.0", "0.01", "0.21", "--rpy", "0", "0.05", "--feet", "planted",
                   "--support", "right", "--ankle-distance", "0.1", "--other-foot-yaw", "0.05")
    assert out["other_ankle"] == [0.0, 0.1, 0.0] and out["foot_yaw"][0] == pytest.approx(0.05, abs=2e-7)


def test_cli_table_shows_torso_yaw_and_margin(capsys):
    assert cli.main(["solve", "--com", "0.02", "-0.05", "0.2", "--rpy", "0.0", "0.15", "--feet", "planted"]) == 0
    text = capsys.readouterr().out
    assert "torso yaw" in text and "margin (mm)" in text and "feet planted" in text
    assert cli.main(["solve", "--paper", "A"]) == 0
    text = capsys.readouterr().out
    assert "margin (mm)" in text and "static stability margin" in text


def test_cli_paper_json_keeps_every_key(capsys):
    out = run_json(capsys, "--paper", "all")
    for case in out.values():
        assert OLD_KEYS | NEW_KEYS <= set(case) and case["feet"] == "free" and case["support"] == "double"


@pytest.mark.parametrize("args, flag", [
    (["--com", "0", "0", "0.2", "--rpy", "0", "0", "0", "--feet", "planted"], "--rpy"),
    (["--com", "0", "0", "0.2", "--rpy", "0", "0"], "--rpy"),
    (["--com", "0", "0", "0.2", "--ankle-distance", "0.1", "--other-ankle", "0", "-0.1", "0"], "--other-ankle"),
    (["--com", "0", "0", "0.2", "--other-foot-yaw", "0.1"], "other_foot_yaw"),
    (["--com", "0", "0", "0.2", "--other-ankle", "0", "-0.1", "0.02"], "other_ankle"),
    (["--paper", "A", "--feet", "planted"], "--feet"),
])
def test_cli_errors_exit_2(capsys, args, flag):
    assert cli.main(["solve", *args]) == 2
    assert flag in capsys.readouterr().err


def test_batch_planted_per_row_other_ankle_and_infeasible_row():
    coms = np.array([[0.02, -0.05, 0.2], [0.04, -0.055, 0.2], [0.0, -0.3, 0.2], [0.0, 0.0, 0.2]])
    others = np.array([[0.0, -0.1, 0.0], [0.04, -0.11, 0.0], [0.0, -0.6, 0.0], [0.0, -0.1, 0.0]])
    b = SOLVER.solve_batch(coms, np.tile([0.0, 0.1], (4, 1)), feet="planted", other_ankle=others)
    assert list(b.status[:2]) == ["converged", "converged"]
    assert b.status[2] == "infeasible_stance" and "ankle_distance" in b.reason(2)
    assert b.status[3] in ("converged", "unreachable")
    for i in (0, 1, 3):
        single = SOLVER.solve(coms[i], (0.0, 0.1), feet="planted", other_ankle=others[i])
        np.testing.assert_allclose(b.joint_positions[i], [single.joint_positions[n] for n in b.joint_names])
        assert b.torso_rpy[i][2] == pytest.approx(single.torso_rpy[2]) and b.support_margin[i] == pytest.approx(
            single.support_margin)
        assert_stance_result(SOLVER, single, "planted", "double", others[i])
    assert np.all(np.isfinite(b.joint_positions)) and np.isnan(b.support_margin[2])


def test_batch_paper_stance_goes_to_the_vectorised_solver():
    coms = np.array([[0.0, -0.05, 0.2], [0.01, -0.04, 0.21]])
    b = SOLVER.solve_batch(coms, np.zeros((2, 3)), 0.1)
    ref = SOLVER.solve_batch(coms, np.zeros((2, 3)), np.full(2, 0.1))
    np.testing.assert_array_equal(b.joint_positions, ref.joint_positions)
    for i in range(2):
        single = SOLVER.solve(coms[i], (0.0, 0.0, 0.0), ankle_distance=0.1)
        assert b.support_margin[i] == pytest.approx(single.support_margin, abs=1e-6)
        np.testing.assert_allclose(b.foot_yaw[i], single.foot_yaw, atol=1e-6)
