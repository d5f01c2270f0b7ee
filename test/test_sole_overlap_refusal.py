"""Stances whose soles overlap are refused everywhere: solve, batch rows, CLI."""
from __future__ import annotations

import re

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, cli
from nao_com_ik_ros.kinematics.sole_outline import soles_overlap
from nao_com_ik_ros.solver.stances.sole_overlap import min_parallel_distance, paper_stance_ankles

SOLVER = ComIkSolver("v40")
COM = (0.0, -0.04, 0.2)


def _overlap_mm(error: InfeasibleStanceError) -> float:
    return float(re.search(r"the soles overlap by ([0-9.]+) mm", str(error)).group(1))


def test_parallel_feet_side_by_side_overlap_below_the_soles_inner_edges():
    assert min_parallel_distance("v40") == pytest.approx(0.0812)
    assert SOLVER.solve((0.0, -0.041, 0.2), (0.0, 0.0, 0.0), 0.0815).converged
    with pytest.raises(InfeasibleStanceError) as info:
        SOLVER.solve((0.0, -0.04, 0.2), (0.0, 0.0, 0.0), 0.0805)
    assert info.value.field == "ankle_distance"
    assert _overlap_mm(info.value) == pytest.approx(0.7, abs=0.05)


def test_free_feet_are_checked_at_the_torso_yaw():
    # at d = 0.09 parallel feet are 8.8 mm apart; both turned by the torso's 0.5 rad they overlap
    assert SOLVER.solve(COM, (0.0, 0.0, 0.0), 0.09).converged
    depth = soles_overlap((0, 0, 0), 0.5, (0, -0.09, 0), 0.5, "v40")
    with pytest.raises(InfeasibleStanceError) as info:
        SOLVER.solve(COM, (0.0, 0.0, 0.5), 0.09)
    assert info.value.field == "ankle_distance"
    assert _overlap_mm(info.value) == pytest.approx(depth * 1e3, abs=0.05)


@pytest.mark.parametrize("stance, field", [
    (dict(feet="planted", other_ankle=(0.0, -0.02, 0.0)), "ankle_distance"),  # the case of the node
    (dict(feet="planted", ankle_distance=0.05), "ankle_distance"),
    (dict(feet="planted", other_ankle=(0.06, -0.07, 0.0)), "other_ankle"),  # a step stance, one foot ahead
    (dict(feet="planted", other_ankle=(0.0, -0.1, 0.0), other_foot_yaw=0.6), "other_foot_yaw"),  # toe turned in
    (dict(feet="planted", other_ankle=(0.0, -0.05, 0.0), other_foot_yaw=0.6), "ankle_distance"),  # parallel too
    (dict(feet="planted", support="left", other_ankle=(0.0, -0.06, 0.02)), "other_ankle"),  # swing foot too low
    (dict(feet="free", support="left", other_ankle=(0.0, -0.06, 0.0)), "other_ankle"),
])
def test_stance_modes_refuse_overlapping_soles(stance, field):
    with pytest.raises(InfeasibleStanceError) as info:
        SOLVER.solve(COM, (0.0, 0.05) if stance["feet"] == "planted" else (0.0, 0.05, 0.0), **stance)
    assert info.value.field == field
    assert _overlap_mm(info.value) > 0.0


def test_a_swing_foot_lifted_over_the_other_sole_does_not_overlap():
    r = SOLVER.solve((0.0, -0.01, 0.2), (0.0, 0.05), feet="planted", support="left", other_ankle=(0.0, -0.06, 0.05))
    assert np.isfinite(r.com_error)  # solved (converged or not): the stance was not refused


def test_a_paper_batch_row_with_overlapping_soles_is_infeasible_with_the_reason():
    coms = np.array([COM, COM, COM])
    b = SOLVER.solve_batch(coms, np.zeros((3, 3)), np.array([0.1, 0.05, 0.1]))
    assert list(b.status) == ["converged", "infeasible_stance", "converged"]
    assert "the soles overlap by" in b.reason(1) and b.reason(1).startswith("ankle_distance")
    single = SOLVER.solve(COM, (0.0, 0.0, 0.0), 0.1)
    np.testing.assert_allclose(b.joint_positions[0], [single.joint_positions[n] for n in b.joint_names])
    nominal = SOLVER.paper.nominal_posture(np.eye(3), paper_stance_ankles(0.05))[0]
    np.testing.assert_allclose(b.joint_positions[1], nominal)


def test_a_planted_batch_row_with_overlapping_soles_is_infeasible_with_the_reason():
    others = np.array([[0.0, -0.1, 0.0], [0.0, -0.03, 0.0]])
    b = SOLVER.solve_batch(np.array([COM, COM]), np.array([[0.0, 0.05], [0.0, 0.05]]), feet="planted",
                           other_ankle=others)
    assert list(b.status) == ["converged", "infeasible_stance"]
    assert "the soles overlap by" in b.reason(1)


def test_cli_exits_2_with_the_message(capsys):
    assert cli.main(["solve", "--com", "0", "-0.02", "0.2", "--ankle-distance", "0.04"]) == 2
    assert "the soles overlap by" in capsys.readouterr().err
    assert cli.main(["solve", "--com", "0", "-0.02", "0.2", "--rpy", "0", "0", "--feet", "planted",
                     "--other-ankle", "0", "-0.02", "0"]) == 2
    assert "the soles overlap by" in capsys.readouterr().err
