"""The ``make run`` commander: the target list, a short --once run, the plot."""
from __future__ import annotations

import pytest

from helpers_node_ros import next_domain_id
from nao_com_ik_ros import demo_commander
from nao_com_ik_ros.demo_commander import demo_targets
from nao_com_ik_ros.visualization import ClosedLoopRecording, plot_closed_loop


def test_targets_include_the_paper_cases_mapped_into_w():
    targets = {t.name: t for t in demo_targets()}
    a, d, e = targets["paper A"], targets["paper D"], targets["paper E"]
    assert a.com == pytest.approx((0.0, -0.05, 0.2)) and a.ankle_distance == pytest.approx(0.1)
    assert d.com == pytest.approx((0.0, -0.15, 0.2)) and d.rpy == pytest.approx((0.0, -0.4, 0.2))
    assert e.com == pytest.approx((0.0, -0.2, 0.24)) and e.ankle_distance == pytest.approx(0.2)
    assert not d.reachable and not e.reachable and targets["paper C"].reachable


def test_once_run_exits_zero_and_plots(tmp_path, monkeypatch, capsys):
    # restored afterwards; the demo sets its own domain and the localhost discovery range
    monkeypatch.setenv("ROS_DOMAIN_ID", "0")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    plot = tmp_path / "run.png"
    code = demo_commander.main(["--once", "--only", "stand,paper C,paper D", "--dwell", "0.1", "--ramp", "1.0",
                                "--domain-id", str(next_domain_id()), "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == 0, out
    lines = [line for line in out.splitlines() if line.startswith("[")]
    wanted = {"stand", "paper C", "paper D"}
    assert len(lines) == sum(1 for t in demo_targets() if t.name in wanted)
    assert "discovery on this host only" in out and "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST" in out
    by_name = {line.split("]", 1)[1].split()[0] + " " + line.split("]", 1)[1].split()[1]: line
               for line in lines}
    assert "reached" in by_name["paper C"] and "unreachable as expected" in by_name["paper D"]
    assert plot.stat().st_size > 10_000


def test_unknown_target_name_is_an_error(monkeypatch, capsys):
    monkeypatch.setenv("ROS_DOMAIN_ID", "0")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert demo_commander.main(["--once", "--only", "moonwalk", "--domain-id",
                                str(next_domain_id())]) == 2


def test_plot_from_a_recording(tmp_path):
    rec = ClosedLoopRecording()
    for i in range(50):
        rec.t.append(i * 0.01)
        rec.target.append((0.0, -0.05, 0.2))
        rec.measured.append((0.001 * (50 - i) / 50, -0.05, 0.2))
    rec.status_t += [0.0, 0.2]
    rec.status_level += [1, 0]
    rec.status_text += ["max_iterations", "converged"]
    rec.steps.append((0.0, "A"))
    plot_closed_loop(rec, str(tmp_path / "p.png"))
    assert (tmp_path / "p.png").stat().st_size > 5_000
