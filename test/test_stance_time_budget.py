"""A stance-mode solve with a time budget ends within it, mid-pass if need be.

A constrained step in the stance modes looks at many postures (up to a millisecond), so a
deadline is looked at before each posture once a posture is held: the solve then returns
the best posture so far as ``max_iterations``. The clock is replaced by one that advances
a fixed amount at every reading, so that the deadline passes at every point of the search
in turn, deterministically; each answer must be a feasible posture of its stance that is
no better than the unbounded solve's closest one.
"""
from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from nao_com_ik_ros.solver.iteration import outer_iteration
from nao_com_ik_ros.solver.com_ik_solver import ComIkSolver

from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver("v40")
TICK = 1e-5  #: s the fake clock advances at each reading

#: (stance keywords, a target far outside what the stance can reach)
CASES = [
    (dict(feet="planted", ankle_distance=0.1), (0.35, -0.05, 0.05)),
    (dict(feet="planted", other_ankle=(0.04, -0.11, 0.0), other_foot_yaw=0.1), (-0.3, 0.2, 0.3)),
    (dict(feet="planted", support="left", other_ankle=(0.0, -0.1, 0.02), other_foot_yaw=0.05), (0.0, -0.4, 0.15)),
]


@pytest.fixture
def stepping_clock(monkeypatch):
    """time.perf_counter replaced by a clock that advances TICK at every reading."""
    readings = itertools.count()
    monkeypatch.setattr(time, "perf_counter", lambda: 100.0 + next(readings) * TICK)


@pytest.fixture
def interruptions(monkeypatch):
    """How often a solve ended within a pass (the module's private exception, counted)."""
    seen = []

    class Counted(outer_iteration.OutOfTime):
        def __init__(self, *args):
            super().__init__(*args)
            seen.append(1)

    monkeypatch.setattr(outer_iteration, "OutOfTime", Counted)
    return seen


@pytest.mark.parametrize("stance, target", CASES)
def test_a_deadline_within_a_pass_returns_the_best_posture_so_far(stance, target, stepping_clock, interruptions):
    rpy = (0.05, -0.1)
    closest = SOLVER.solve(target, rpy, **stance)  # no budget: the verdict
    assert str(closest.status) == "unreachable"
    ample = SOLVER.solve(target, rpy, time_budget=1e3, **stance)  # the clock read as under a budget
    assert str(ample.status) == "unreachable" and ample.com_error == closest.com_error
    # the clock readings a budgeted solve's search takes (the last reading is the solve time's own)
    readings = ample.solve_time / TICK - 1
    statuses = set()
    for fraction in np.linspace(0.02, 0.95, 24):
        result = SOLVER.solve(target, rpy, time_budget=fraction * readings * TICK, **stance)
        statuses.add(str(result.status))
        support = stance.get("support", "double")
        other = stance.get("other_ankle", (0.0, -stance.get("ankle_distance", 0.1), 0.0))
        assert_stance_result(SOLVER, result, "planted", support, other, stance.get("other_foot_yaw", 0.0))
        assert result.com_error >= closest.com_error - 1e-9
        assert result.iterations <= closest.iterations
    assert statuses == {"max_iterations"}
    assert interruptions, "no deadline passed within a pass: the test did not reach that path"


def test_without_a_deadline_no_pass_is_cut(stepping_clock, interruptions):
    stance, target = CASES[0]
    result = SOLVER.solve(target, (0.05, -0.1), **stance)
    assert str(result.status) == "unreachable"
    assert not interruptions
