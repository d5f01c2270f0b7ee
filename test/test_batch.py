"""ComIkSolver.solve_batch: many targets at once, each row what a single solve guarantees."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("nao_com_ik_ros.solver.batch.paper_batch")

from helpers_solver import assert_feasible_joints, assert_feasible_stance, random_reachable_targets  # noqa: E402
from nao_com_ik_ros import ComIkSolver, InvalidInputError  # noqa: E402
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support  # noqa: E402
from nao_com_ik_ros.model import LEG_JOINT_NAMES  # noqa: E402
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w  # noqa: E402

SOLVER = ComIkSolver("v50")
STATUSES = ("converged", "max_iterations", "unreachable", "infeasible_stance")


def arrays(targets):
    return (np.array([t.com for t in targets]), np.array([t.torso_rpy for t in targets]),
            np.array([t.ankle_distance for t in targets]))


def assert_feasible_rows(solver, batch, coms, rpys, ds):
    """Every row: a feasible double-support posture whose COM and error agree with FK."""
    n = len(coms)
    assert batch.joint_positions.shape == (n, 12)
    assert batch.com.shape == (n, 3) and batch.torso_position.shape == (n, 3)
    assert batch.com_error.shape == (n,) and batch.iterations.shape == (n,) and len(batch.status) == n
    assert tuple(batch.joint_names) == LEG_JOINT_NAMES
    assert np.all(np.isfinite(batch.joint_positions)) and np.all(np.isfinite(batch.com))
    assert np.all(np.isfinite(batch.torso_position)) and np.all(np.isfinite(batch.com_error))
    for i in range(n):
        joints = {name: float(v) for name, v in zip(batch.joint_names, batch.joint_positions[i])}
        assert_feasible_joints(solver.model, joints, solver.hip_yaw_pitch)
        if batch.status[i] == "infeasible_stance":  # the nominal posture: no stance to check it in
            assert batch.iterations[i] == 0 and batch.reason(i)
            continue
        w = assert_feasible_stance(solver.model, joints, batch.torso_position[i], rpys[i], ds[i])
        np.testing.assert_allclose(batch.com[i], w.com, rtol=0, atol=1e-10)
        np.testing.assert_allclose(batch.com[i], com_in_support(solver.model, joints), rtol=0, atol=1e-9)
        assert batch.com_error[i] == pytest.approx(np.linalg.norm(coms[i] - batch.com[i]), rel=1e-9, abs=1e-12)
        assert str(batch.status[i]) in STATUSES
        assert 1 <= batch.iterations[i] <= solver.max_iterations
        if batch.status[i] == "converged":
            assert batch.com_error[i] <= solver.tolerance


def test_batch_converges_on_random_reachable_targets():
    targets = random_reachable_targets(400, seed=99)
    coms, rpys, ds = arrays(targets)
    batch = SOLVER.solve_batch(coms, rpys, ds)
    assert_feasible_rows(SOLVER, batch, coms, rpys, ds)
    assert np.mean(batch.status == "converged") >= 0.995
    assert np.median(batch.iterations) <= 4


@pytest.mark.parametrize("count", [60, 240])  # few handed-over rows go to solve(); many to the array search
def test_batch_agrees_with_single_solves(count):
    targets = random_reachable_targets(count, seed=98)
    coms, rpys, ds = arrays(targets)
    rng = np.random.default_rng(1)
    coms[::3] += rng.normal(size=(count // 3, 3)) * 0.05  # a third displaced: some unreachable
    batch = SOLVER.solve_batch(coms, rpys, ds)
    assert_feasible_rows(SOLVER, batch, coms, rpys, ds)
    gaps = []
    for i in range(len(coms)):
        single = SOLVER.solve(coms[i], rpys[i], ds[i])
        assert str(batch.status[i]) == str(single.status), i
        if single.converged:
            assert batch.com_error[i] <= SOLVER.tolerance
        else:  # the closest feasible posture, found by a search of its own: as close
            gaps.append(batch.com_error[i] - single.com_error)
    assert gaps and max(gaps) <= 1e-3, gaps


def test_batch_of_the_paper_cases():
    cases = [paper_to_w(PAPER_CASES[n]) for n in "ABCDE"]
    coms = np.array([c[0] for c in cases])
    rpys = np.array([c[1] for c in cases])
    ds = np.array([c[2] for c in cases])
    batch = SOLVER.solve_batch(coms, rpys, ds)
    assert_feasible_rows(SOLVER, batch, coms, rpys, ds)
    assert list(batch.status) == ["converged"] * 3 + ["unreachable"] * 2
    assert np.all(batch.iterations[:3] <= 10)
    assert batch.status.dtype.kind in "UO"


def test_batch_accepts_lists_and_a_single_row():
    com, rpy, d = paper_to_w(PAPER_CASES["A"])
    batch = SOLVER.solve_batch([list(com)], [list(rpy)], [d])
    assert batch.status.tolist() == ["converged"]
    single = SOLVER.solve(com, rpy, d)
    np.testing.assert_allclose(batch.joint_positions[0], [single.joint_positions[n] for n in LEG_JOINT_NAMES],
                               atol=1e-6)


@pytest.mark.parametrize("version,hip_yaw_pitch", [("v33", 0.0), ("v40", -0.25)])
def test_batch_other_models_and_hip_yaw_pitch(version, hip_yaw_pitch):
    solver = ComIkSolver(version, hip_yaw_pitch=hip_yaw_pitch)
    targets = random_reachable_targets(80, seed=97, model=version, hip_yaw_pitch=hip_yaw_pitch)
    coms, rpys, ds = arrays(targets)
    batch = solver.solve_batch(coms, rpys, ds)
    assert_feasible_rows(solver, batch, coms, rpys, ds)
    assert np.mean(batch.status == "converged") >= 0.99


GOOD = (np.array([[0.0, -0.05, 0.2]] * 2), np.zeros((2, 3)), np.array([0.1, 0.1]))


@pytest.mark.parametrize("which,value,fields", [
    (0, np.array([[np.nan, -0.05, 0.2], [0.0, -0.05, 0.2]]), {"coms", "com"}),
    (0, np.array([[0.0, -0.05, np.inf], [0.0, -0.05, 0.2]]), {"coms", "com"}),
    (0, np.zeros((2, 2)), {"coms", "com"}),
    (0, np.zeros(3), {"coms", "com"}),
    (0, "abc", {"coms", "com"}),
    (1, np.zeros((3, 3)), {"torso_rpys", "torso_rpy"}),
    (1, np.array([[0.0, np.nan, 0.0], [0.0, 0.0, 0.0]]), {"torso_rpys", "torso_rpy"}),
    (1, np.zeros((2, 4)), {"torso_rpys", "torso_rpy"}),
    (2, np.array([0.1, 0.0]), {"ankle_distances", "ankle_distance"}),
    (2, np.array([0.1, -0.1]), {"ankle_distances", "ankle_distance"}),
    (2, np.array([0.1, np.nan]), {"ankle_distances", "ankle_distance"}),
    (2, np.array([0.1]), {"ankle_distances", "ankle_distance"}),
    (2, np.zeros((2, 1)) + 0.1, {"ankle_distances", "ankle_distance"}),
    (2, None, {"ankle_distances", "ankle_distance"}),
])
def test_batch_invalid_input_names_the_field(which, value, fields):
    args = list(GOOD)
    args[which] = value
    with pytest.raises(InvalidInputError) as info:
        SOLVER.solve_batch(*args)
    assert info.value.field in fields
    assert isinstance(info.value, ValueError)


def test_batch_row_without_any_double_support_posture():
    """A row whose stance cannot exist (ankles 0.5 m apart) gets status infeasible_stance and
    the nominal posture; the other rows are solved as usual (a batch never fails
    as a whole for a row's sake)."""
    coms, rpys, ds = (np.array([[0.0, -0.05, 0.2], [0.0, -0.25, 0.2]]), np.zeros((2, 3)), np.array([0.1, 0.5]))
    batch = SOLVER.solve_batch(coms, rpys, ds)
    assert batch.status.tolist() == ["converged", "infeasible_stance"]
    assert "ankle_distance" in batch.reason(1)
    assert np.all(np.isfinite(batch.joint_positions))
    assert_feasible_rows(SOLVER, batch, coms, rpys, ds)


@settings(max_examples=25, deadline=None, database=None)
@given(st.lists(st.tuples(st.floats(-0.15, 0.15), st.floats(-0.3, 0.1), st.floats(0.05, 0.4),
                          st.floats(-0.4, 0.4), st.floats(-0.4, 0.4), st.floats(-0.5, 0.5),
                          st.floats(0.06, 0.2)), min_size=1, max_size=12))
def test_batch_rows_are_always_feasible(rows):
    a = np.array(rows)
    coms, rpys, ds = a[:, :3], a[:, 3:6], a[:, 6]
    batch = SOLVER.solve_batch(coms, rpys, ds)  # never raises for a row's sake
    assert_feasible_rows(SOLVER, batch, coms, rpys, ds)
    assert all(math.isfinite(e) for e in batch.com_error)
