"""Step stances (the other ankle anywhere on the ground) and single support."""
from __future__ import annotations

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.bench.stance_benchmark import random_stance_targets

from helpers_solver import soles_overlap_in
from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver(model="v40")


def test_step_stances_planted_by_independent_fk():
    targets = random_stance_targets("v40", "step", 250, seed=5)
    for t in targets:
        s = t.spec
        r = SOLVER.solve(t.com, t.torso_rpy, feet="planted", other_ankle=s.other_ankle,
                         other_foot_yaw=s.other_foot_yaw)
        assert_stance_result(SOLVER, r, "planted", "double", s.other_ankle, s.other_foot_yaw)
        assert str(r.status) == "converged", (t, r.reason)


def test_single_support_planted_by_independent_fk():
    targets = random_stance_targets("v40", "single", 250, seed=6)
    supports = {t.spec.support for t in targets}
    assert supports == {"left", "right"}
    lifted = 0
    for t in targets:
        s = t.spec
        r = SOLVER.solve(t.com, t.torso_rpy, feet="planted", support=s.support,
                         other_ankle=s.other_ankle, other_foot_yaw=s.other_foot_yaw)
        assert_stance_result(SOLVER, r, "planted", s.support, s.other_ankle, s.other_foot_yaw)
        assert str(r.status) == "converged", (t, r.reason)
        lifted += s.other_ankle[2] > 0.005
    assert lifted > 100


def test_free_feet_step_and_single_support_by_independent_fk():
    rng = np.random.default_rng(3)
    for k in range(120):
        support = ("double", "left", "right")[k % 3]
        sign = 1.0 if support == "right" else -1.0
        other = (float(rng.uniform(-0.05, 0.05)), sign * float(rng.uniform(0.08, 0.14)),
                 0.0 if support == "double" else float(rng.uniform(0.0, 0.03)))
        rpy = tuple(rng.uniform(-0.15, 0.15, 3))
        mid = 0.5 * np.array(other) if support == "double" else 0.2 * np.array(other)
        com = (mid[0] + rng.uniform(-0.02, 0.03), mid[1] + rng.uniform(-0.02, 0.02), rng.uniform(0.17, 0.23))
        if soles_overlap_in(rpy, dict(support=support, other_ankle=other)):
            continue  # refused: test_sole_overlap_refusal
        r = SOLVER.solve(com, rpy, feet="free", support=support, other_ankle=other)
        assert_stance_result(SOLVER, r, "free", support, other)
        assert r.torso_rpy == pytest.approx(rpy, abs=0)


def test_single_support_frames_and_shorthand():
    """W's origin is the support ankle; ankle_distance d is (0, −d, 0), (0, +d, 0) for right."""
    left = SOLVER.solve((0.01, -0.01, 0.21), (0.0, 0.05), feet="planted", support="left", ankle_distance=0.1)
    assert left.other_ankle == (0.0, -0.1, 0.0)
    assert_stance_result(SOLVER, left, "planted", "left", (0.0, -0.1, 0.0))
    right = SOLVER.solve((0.01, 0.01, 0.21), (0.0, 0.05), feet="planted", support="right",
                         other_ankle=(0.0, 0.1, 0.02))
    assert_stance_result(SOLVER, right, "planted", "right", (0.0, 0.1, 0.02))
    # mirror images: the right-support posture is the left-support one reflected in x–z
    mirrored = SOLVER.solve((0.01, -0.01, 0.21), (0.0, 0.05), feet="planted", support="left",
                            other_ankle=(0.0, -0.1, 0.02))
    assert right.com_error == pytest.approx(mirrored.com_error, abs=2e-5)
    assert right.torso_rpy[2] == pytest.approx(-mirrored.torso_rpy[2], abs=1e-5)
    assert len(right.support_polygon) == 4 and len(mirrored.support_polygon) == 4


def test_double_support_step_equals_paper_for_the_paper_stance():
    """other_ankle (0, −d, 0) in free double support is the paper's own solve."""
    a = SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.1, 0.05), other_ankle=(0.0, -0.1, 0.0))
    b = SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.1, 0.05), 0.1)
    assert a.joint_positions == b.joint_positions
    assert a.support == "double" and a.feet == "free" and a.support_margin > 0


def test_stance_errors():
    with pytest.raises(InvalidInputError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), support="left", other_ankle=(0.0, -0.1, -0.01))
    assert e.value.field == "other_ankle"
    with pytest.raises(InvalidInputError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), other_ankle=(0.0, 0.0, 0.0))
    assert e.value.field == "other_ankle"
    with pytest.raises(InfeasibleStanceError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), support="left", other_ankle=(0.0, -0.1, 0.3))
    assert e.value.field == "other_ankle"
    with pytest.raises(InfeasibleStanceError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), (1.3, 0.0, 0.0), support="left", other_ankle=(0.0, -0.1, 0.01))
    assert e.value.field == "torso_rpy"
