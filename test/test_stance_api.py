"""The stance modes through ``ComIkSolver.solve`` / ``solve_batch`` keywords."""
from __future__ import annotations

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InvalidInputError
from nao_com_ik_ros.solver.results.stance_results import PaperResult, StanceResult

from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver(model="v50")


def test_default_solve_is_the_papers_and_carries_the_margin():
    r = SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.1, 0.0), 0.1)
    assert isinstance(r, PaperResult)
    assert r.feet == "free" and r.support == "double" and r.other_ankle == (0.0, -0.1, 0.0)
    assert r.support_margin > 0 and len(r.support_polygon) >= 4
    assert_stance_result(SOLVER, r, "free", "double", (0.0, -0.1, 0.0))


def test_solve_keywords_reach_the_stance_modes():
    r = SOLVER.solve((0.02, -0.05, 0.2), (0.0, 0.15), feet="planted")
    assert isinstance(r, StanceResult) and str(r.status) == "converged"
    assert_stance_result(SOLVER, r, "planted", "double", (0.0, -0.1, 0.0))
    r = SOLVER.solve((0.01, -0.01, 0.21), (0.0, 0.05), feet="planted", support="left", other_ankle=(0.0, -0.1, 0.02))
    assert_stance_result(SOLVER, r, "planted", "left", (0.0, -0.1, 0.02))
    r = SOLVER.solve((0.03, -0.05, 0.2), (0.0, 0.1, 0.0), other_ankle=(0.05, -0.11, 0.0))
    assert_stance_result(SOLVER, r, "free", "double", (0.05, -0.11, 0.0))
    r = SOLVER.solve((0.0, 0.01, 0.21), (0.0, 0.05), 0.1, feet="planted", support="right", other_foot_yaw=0.05)
    assert_stance_result(SOLVER, r, "planted", "right", (0.0, 0.1, 0.0), 0.05)
    warm = SOLVER.solve((0.001, 0.011, 0.21), (0.0, 0.05), 0.1, r, feet="planted", support="right",
                        other_foot_yaw=0.05)
    assert_stance_result(SOLVER, warm, "planted", "right", (0.0, 0.1, 0.0), 0.05)
    with pytest.raises(InvalidInputError) as e:
        SOLVER.solve((0.0, -0.05, 0.2), feet="sliding")
    assert e.value.field == "feet"


def test_solve_batch_keywords():
    coms = np.array([[0.02, -0.05, 0.2], [0.03, -0.05, 0.205]])
    b = SOLVER.solve_batch(coms, np.zeros((2, 2)), feet="planted", other_ankle=(0.04, -0.1, 0.0))
    assert list(b.status) == ["converged", "converged"] and b.torso_rpy.shape == (2, 3)
    assert np.all(b.support_margin > 0)
    plain = SOLVER.solve_batch(coms, np.zeros((2, 3)), np.full(2, 0.1))
    assert list(plain.status) == ["converged", "converged"]
