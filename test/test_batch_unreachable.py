"""The batch's vectorised constrained search: unreachable rows on arrays, as good as solve()."""
from __future__ import annotations

import numpy as np
import pytest

from test_batch import assert_feasible_rows
from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.bench.solver_benchmark import random_reachable_targets, random_unreachable_targets
from nao_com_ik_ros.solver.batch import paper_batch as batch_module
from nao_com_ik_ros.solver.batch.constrained import _NEAREST, _TAIL, step
from nao_com_ik_ros.solver.stances.feasible_set import LIMIT_MARGIN, REACH_MARGIN

SOLVERS = {(version, hyp): ComIkSolver(version, hip_yaw_pitch=hyp) for version, hyp in
           (("v40", 0.0), ("v50", 0.0), ("v40", -0.25))}
IMPOSSIBLE = [((0.0, -0.05, 0.2), (1.7, 0.0, 0.0), 0.1),  # torso rolled on its side
              ((0.0, -0.45, 0.2), (0.0, 0.0, 0.0), 0.9),  # ankles farther apart than the legs span
              ((0.0, -0.05, 0.2), (0.0, 0.0, 3.1), 0.1)]  # torso turned round


class _CountingSolver:
    """Counts the single solves a batch falls back on."""

    def __init__(self, solver: ComIkSolver, monkeypatch) -> None:
        self.calls = 0
        original = solver.solve

        def solve(*args, **kwargs):
            self.calls += 1
            return original(*args, **kwargs)

        monkeypatch.setattr(solver, "solve", solve)


@pytest.mark.parametrize("version,hip_yaw_pitch,seed,count", [("v40", 0.0, 11, 300), ("v50", 0.0, 12, 300),
                                                               ("v40", -0.25, 13, 200)])
def test_unreachable_rows_vectorised_feasible_and_as_close_as_solve(version, hip_yaw_pitch, seed, count,
                                                                   monkeypatch):
    solver = SOLVERS[version, hip_yaw_pitch]
    t = random_unreachable_targets(solver, count, seed)
    counter = _CountingSolver(solver, monkeypatch)
    batch = solver.solve_batch(t.coms, t.torso_rpys, t.ankle_distances)
    assert counter.calls <= 2 * _TAIL  # every row finished on the arrays but a search's last stragglers
    monkeypatch.undo()
    assert_feasible_rows(solver, batch, t.coms, t.torso_rpys, t.ankle_distances)
    assert set(batch.status) <= {"unreachable", "converged"}
    gaps, same = [], 0
    for i in range(len(t.coms)):
        single = solver.solve(t.coms[i], t.torso_rpys[i], t.ankle_distances[i])
        gaps.append(batch.com_error[i] - single.com_error)
        same += batch.status[i] == str(single.status)
        if batch.status[i] == "unreachable":
            assert batch.com_error[i] > solver.tolerance
            assert "unreachable" in batch.reason(i)
    gaps = np.array(gaps)
    assert np.mean(gaps <= 1e-3) >= 0.99, np.sort(gaps)[-5:]
    assert np.median(gaps) <= 1e-5
    assert same >= 0.99 * len(gaps)


def test_mixed_batch_never_fails_as_a_whole():
    solver = SOLVERS["v50", 0.0]
    reachable = random_reachable_targets(solver, 40, 21)
    unreachable = random_unreachable_targets(solver, 60, 22)
    coms = np.concatenate([reachable.coms, unreachable.coms, [r[0] for r in IMPOSSIBLE],
                           [[3e4, -1e4, 2e4], [0.0, -0.05, -40.0]]])
    rpys = np.concatenate([reachable.torso_rpys, unreachable.torso_rpys, [r[1] for r in IMPOSSIBLE], np.zeros((2, 3))])
    ds = np.concatenate([reachable.ankle_distances, unreachable.ankle_distances, [r[2] for r in IMPOSSIBLE],
                         [0.1, 0.1]])
    order = np.random.default_rng(3).permutation(len(coms))  # rows of every kind interleaved
    coms, rpys, ds = coms[order], rpys[order], ds[order]
    batch = solver.solve_batch(coms, rpys, ds)
    assert_feasible_rows(solver, batch, coms, rpys, ds)
    kind = np.concatenate([np.zeros(40), np.ones(60), np.full(3, 2), np.ones(2)])[order]
    assert np.all(batch.status[kind == 0] == "converged")
    assert set(batch.status[kind == 1]) <= {"unreachable", "converged"}
    assert np.all(batch.status[kind == 2] == "infeasible_stance")
    for i in np.flatnonzero(kind == 2):
        assert "no double-support posture" in batch.reason(int(i))
        assert batch.iterations[i] == 0
    assert np.all(batch.iterations[kind != 2] >= 1)


def test_limit_touching_rows_converge_in_the_search(monkeypatch):
    """Reachable targets near the edge of the feasible set: eq. 8's steps leave it, and
    the rows whose clamp cannot finish them converge in the constrained search (on the
    arrays however few they are)."""
    monkeypatch.setattr(batch_module, "_VECTORISED_FROM", 1)
    solver = SOLVERS["v40", 0.0]
    t = random_reachable_targets(solver, 400, 31, tilt=0.35, yaw=0.4, ankle_distance=(0.06, 0.24))
    batch = solver.solve_batch(t.coms, t.torso_rpys, t.ankle_distances)
    assert_feasible_rows(solver, batch, t.coms, t.torso_rpys, t.ankle_distances)
    assert np.mean(batch.status == "converged") >= 0.995


@pytest.mark.parametrize("rows", [1, 2, 5])
def test_a_few_rows_on_the_arrays(rows, monkeypatch):
    """The search on arrays for as few rows as its last stragglers: the same answers."""
    monkeypatch.setattr(batch_module, "_VECTORISED_FROM", 1)
    solver = SOLVERS["v50", 0.0]
    t = random_unreachable_targets(solver, rows, 40 + rows)
    coms = np.concatenate([t.coms, [IMPOSSIBLE[0][0]]])
    rpys = np.concatenate([t.torso_rpys, [IMPOSSIBLE[0][1]]])
    ds = np.concatenate([t.ankle_distances, [IMPOSSIBLE[0][2]]])
    b = solver.solve_batch(coms, rpys, ds)
    assert_feasible_rows(solver, b, coms, rpys, ds)
    assert b.status[-1] == "infeasible_stance"
    for i in range(rows):
        single = solver.solve(coms[i], rpys[i], ds[i])
        assert b.status[i] == str(single.status)
        assert b.com_error[i] <= single.com_error + 1e-3


def test_enumerated_step_solves_the_linearised_problem():
    """(1) of ``batch_constrained``: the enumerated step is feasible for the linearised
    constraints and inside the trust radius, never worse than no step; where the radius
    does not bind and no more than _NEAREST constraints are near (as on NAO), no random
    feasible step does better."""
    rng = np.random.default_rng(5)
    n = 300
    jac = np.eye(3) * 0.8 + rng.normal(size=(n, 3, 3)) * 0.1
    r = rng.normal(size=(n, 3)) * 0.05
    grads = rng.normal(size=(n, 22, 3))
    g = -np.abs(rng.normal(size=(n, 22))) * 0.01
    g[:, _NEAREST:] -= 100.0 * np.linalg.norm(grads[:, _NEAREST:], axis=2)  # the rest far away
    margins = 2.0 * np.array([LIMIT_MARGIN] * 20 + [REACH_MARGIN] * 2)
    bound = np.maximum(-g - margins, 0.0)
    for radius in (np.full(n, 10.0), np.full(n, 0.01)):
        delta = step(jac, r, g, grads, radius)
        # to rounding: a step on a plane of its subset is not cut
        assert np.all(np.einsum("nij,nj->ni", grads, delta) <= bound + 1e-9 * np.linalg.norm(grads, axis=2)
                      * np.linalg.norm(delta, axis=1)[:, None])
        assert np.all(np.linalg.norm(delta, axis=1) <= radius + 1e-12)
        cost = np.linalg.norm(r + np.einsum("nij,nj->ni", jac, delta), axis=1)
        assert np.all(cost <= np.linalg.norm(r, axis=1) + 1e-15)
    delta = step(jac, r, g, grads, np.full(n, 10.0))
    cost = np.linalg.norm(r + np.einsum("nij,nj->ni", jac, delta), axis=1)
    for _ in range(100):  # random feasible steps near the optimum
        trial = delta + rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-6, -2)
        ok = np.all(np.einsum("nij,nj->ni", grads, trial) <= bound, axis=1)
        trial_cost = np.linalg.norm(r + np.einsum("nij,nj->ni", jac, trial), axis=1)
        assert np.all(cost[ok] <= trial_cost[ok] + 1e-12)
