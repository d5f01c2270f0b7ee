"""A stance batch of many rows runs its free descents on arrays: every row is still a
feasible posture of its stance (by FK), and agrees with the single solve of that row."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.bench.stance_benchmark import random_stance_targets
from nao_com_ik_ros.bench.stance_refusal_check import random_request
from nao_com_ik_ros.solver.stances.support_polygon import support_polygon
from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver("v40")


def _row(b, i, target, feet, support, ankles):
    """Row i of a batch as the fields assert_stance_result reads."""
    bearing = {"double": "LR", "left": "L", "right": "R"}[support]
    yaws = dict(zip("LR", b.foot_yaw[i]))
    polygon = support_polygon([(s, ankles[s][:2], yaws[s]) for s in bearing], "v40")
    return SimpleNamespace(status=b.status[i], reason=b.reason(i), feet=feet, support=support,
                           other_ankle=b.other_ankle[i], joint_positions=dict(zip(b.joint_names, b.joint_positions[i])),
                           torso_rpy=b.torso_rpy[i], torso_position=b.torso_position[i], foot_yaw=b.foot_yaw[i],
                           com=b.com[i], com_error=b.com_error[i], target=target, support_polygon=polygon,
                           support_margin=b.support_margin[i])


@pytest.mark.parametrize("feet", ["planted", "free"])
def test_rows_solved_on_arrays_are_postures_of_their_stance_and_agree_with_single_solves(feet):
    targets = random_stance_targets("v40", "planted", 40, seed=5)
    coms = np.array([t.com for t in targets])
    others = np.array([t.spec.other_ankle for t in targets])
    others[::3, 0] = 0.03  # some step stances, one foot ahead
    rpys = np.array([(*t.torso_rpy[:2], 0.05) for t in targets]) if feet == "free" else np.array(
        [t.torso_rpy for t in targets])
    b = SOLVER.solve_batch(coms, rpys, feet=feet, other_ankle=others)
    converged = 0
    for i in range(len(coms)):
        single = SOLVER.solve(coms[i], rpys[i], feet=feet, other_ankle=others[i])
        assert b.status[i] == single.status.value
        np.testing.assert_allclose(b.joint_positions[i], [single.joint_positions[n] for n in b.joint_names],
                                   atol=1e-6)
        ankles = {"L": (0.0, 0.0, 0.0), "R": tuple(others[i])}
        assert_stance_result(SOLVER, _row(b, i, coms[i], feet, "double", ankles), feet, "double", others[i])
        converged += b.status[i] == "converged"
    assert converged >= 30


def test_the_other_foot_yaw_may_differ_per_row():
    targets = random_stance_targets("v40", "step", 24, seed=6)
    coms = np.array([t.com for t in targets])
    rpys = np.array([t.torso_rpy for t in targets])
    others = np.array([t.spec.other_ankle for t in targets])
    yaws = np.array([t.spec.other_foot_yaw for t in targets])
    b = SOLVER.solve_batch(coms, rpys, feet="planted", other_ankle=others, other_foot_yaw=yaws)
    for i in range(len(coms)):
        single = SOLVER.solve(coms[i], rpys[i], feet="planted", other_ankle=others[i], other_foot_yaw=yaws[i])
        assert b.status[i] == single.status.value == "converged"
        np.testing.assert_allclose(b.joint_positions[i], [single.joint_positions[n] for n in b.joint_names],
                                   atol=1e-6)
        ankles = {"L": (0.0, 0.0, 0.0), "R": tuple(others[i])}
        assert_stance_result(SOLVER, _row(b, i, coms[i], "planted", "double", ankles), "planted", "double",
                             others[i], yaws[i])
    with pytest.raises(InvalidInputError) as e:
        SOLVER.solve_batch(coms, rpys, feet="planted", other_ankle=others, other_foot_yaw=np.full(len(coms), 4.0))
    assert e.value.field == "other_foot_yaw"


def test_the_support_may_differ_per_row():
    """Left and right single supports in one batch: each row is its single solve's posture
    of its own stance, and a bad support names the field (and the row)."""
    targets = random_stance_targets("v40", "single", 30, seed=7)
    coms = np.array([t.com for t in targets])
    rpys = np.array([t.torso_rpy for t in targets])
    others = np.array([t.spec.other_ankle for t in targets])
    yaws = np.array([t.spec.other_foot_yaw for t in targets])
    supports = [t.spec.support for t in targets]
    assert {"left", "right"} <= set(supports)
    b = SOLVER.solve_batch(coms, rpys, feet="planted", support=supports, other_ankle=others, other_foot_yaw=yaws)
    assert list(b.support) == supports
    for i in range(len(coms)):
        single = SOLVER.solve(coms[i], rpys[i], feet="planted", support=supports[i], other_ankle=others[i],
                              other_foot_yaw=yaws[i])
        assert b.status[i] == single.status.value == "converged"
        np.testing.assert_allclose(b.joint_positions[i], [single.joint_positions[n] for n in b.joint_names],
                                   atol=1e-6)
        assert b.support_margin[i] == pytest.approx(single.support_margin, abs=1e-9)
        ankles = {"L": (0.0, 0.0, 0.0), "R": tuple(others[i])} if supports[i] == "left" else {
            "R": (0.0, 0.0, 0.0), "L": tuple(others[i])}
        assert_stance_result(SOLVER, _row(b, i, coms[i], "planted", supports[i], ankles), "planted", supports[i],
                             others[i], yaws[i])
    for bad in (supports[:-1], supports[:-1] + ["up"]):
        with pytest.raises(InvalidInputError) as e:
            SOLVER.solve_batch(coms, rpys, feet="planted", support=bad, other_ankle=others, other_foot_yaw=yaws)
        assert e.value.field == "support"


@pytest.mark.parametrize("support", ["left", "double"])
def test_a_free_feet_batch_gives_each_row_its_single_solves_verdict(support: str) -> None:
    """Random free-feet requests, half absurd, one batch: each row's status is its single
    solve's, refusals (``infeasible_stance``) included, and a refused row holds no NaN angle."""
    rng = np.random.default_rng(11)
    requests = []
    while len(requests) < 60:
        com, rpy, kw = random_request(rng, len(requests) % 2 == 1)
        if kw["feet"] == "free" and kw["support"] == support:
            requests.append((com, rpy, kw))
    b = SOLVER.solve_batch(np.array([r[0] for r in requests]), np.array([r[1] for r in requests]), feet="free",
                           support=support, other_ankle=np.array([r[2]["other_ankle"] for r in requests]))
    single = []
    for com, rpy, kw in requests:
        try:
            single.append(str(SOLVER.solve(com, rpy, **kw).status))
        except InfeasibleStanceError:
            single.append("infeasible_stance")
    assert list(b.status) == single
    assert {"infeasible_stance", "unreachable"} <= set(single)  # both verdicts exercised
    assert np.isfinite(b.joint_positions).all()


def test_a_free_feet_batch_row_is_not_refused_where_the_single_solve_looks_closer() -> None:
    """Two free stances with postures in thin slivers (from test_stance_impossible's
    posture-built ones): the paper's samples miss them by 0.13 and 0.19 rad, the single
    solve finds a posture by its closer look, and so must their batch rows."""
    stances = [((-0.006895831136423551, 0.5017391753442766, -2.65830113532211),
                (0.32749638059349745, 0.057093720982798725, 0.034830485127003374)),
               ((0.23992368175114415, -0.0907166673059116, 3.1224073084086266),
                (0.26951950514972234, -0.10260398788138045, 0.04360317553635454))]
    rows = stances * 3  # enough rows without a start for the batch's own stance check
    single = [str(SOLVER.solve((0.0, 0.0, 0.2), rpy, feet="free", support="right", other_ankle=other).status)
              for rpy, other in stances]
    b = SOLVER.solve_batch(np.tile([0.0, 0.0, 0.2], (len(rows), 1)), np.array([r[0] for r in rows]), feet="free",
                           support="right", other_ankle=np.array([r[1] for r in rows]))
    assert list(b.status) == single * 3


def test_planted_rows_with_no_pitch_and_parallel_feet_are_the_free_feet_batch_at_the_feet_yaw() -> None:
    """No torso pitch and parallel feet: a planted batch's rows are the free-feet batch's rows
    with the torso at the feet's yaw (0) to the bit, unreachable ones included, each a planted
    posture of its stance; pitched rows of the same batch are solved as planted ones, and a
    row without posture gets its single solve's error, the nominal legs and no COM."""
    rng = np.random.default_rng(12)
    n = 40
    coms = np.stack([rng.normal(0.0, 0.03, n), rng.uniform(-0.08, -0.02, n), rng.uniform(0.15, 0.3, n)], -1)
    others = np.stack([rng.uniform(-0.03, 0.03, n), -rng.uniform(0.09, 0.13, n), np.zeros(n)], -1)
    rpys = np.stack([rng.normal(0.0, 0.05, n), np.zeros(n)], -1)
    rpys[::5, 1] = 0.1  # pitched rows among them
    others[7] = (0.0, -0.4, 0.0)  # no posture: ankles farther apart than upright legs reach
    b = SOLVER.solve_batch(coms, rpys, feet="planted", other_ankle=others)
    upright = np.flatnonzero(rpys[:, 1] == 0.0)
    free = SOLVER.solve_batch(coms[upright], np.concatenate([rpys[upright], np.zeros((len(upright), 1))], 1),
                              feet="free", other_ankle=others[upright])
    posed = upright != 7
    np.testing.assert_array_equal(b.joint_positions[upright[posed]], free.joint_positions[posed])
    np.testing.assert_array_equal(b.torso_position[upright[posed]], free.torso_position[posed])
    assert list(b.status[upright[posed]]) == list(free.status[posed])
    assert {"converged", "unreachable"} <= set(b.status[upright])
    with pytest.raises(InfeasibleStanceError) as refused:
        SOLVER.solve(coms[7], rpys[7], feet="planted", other_ankle=others[7])
    assert b.status[7] == "infeasible_stance" and b.stance_reasons[7] == str(refused.value)
    assert np.isnan(b.com[7]).all() and np.isfinite(b.joint_positions[7]).all()
    for i in range(n):
        if i != 7:
            ankles = {"L": (0.0, 0.0, 0.0), "R": tuple(others[i])}
            assert_stance_result(SOLVER, _row(b, i, coms[i], "planted", "double", ankles), "planted", "double",
                                 others[i])
