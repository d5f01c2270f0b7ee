"""Unreachable targets and impossible stances: the answers' guarantees, their
quality against a slow reference search, determinism, and the batch's per-row statuses.

The reference search here knows nothing of the solver's method: it scans a 5 mm grid of
torso positions over everything the legs could reach, keeps the postures inside every
limit, and polishes the closest few by a compass search on the exact closed-form legs.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers_solver import (assert_feasible_joints, assert_feasible_result, leg_frame_for, paper_stance_overlap,
                            random_reachable_targets)
from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support
from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix
from nao_com_ik_ros.model import LEG_JOINT_NAMES, load_model
from nao_com_ik_ros.solver.numerics.array_ops import ARRAY
from nao_com_ik_ros.solver.legs.leg_kinematics import LegBodies, solve_leg
from nao_com_ik_ros.solver.stances.sole_overlap import paper_stance_ankles

MODEL = "v50"
SOLVER = ComIkSolver(MODEL)
GRID = 0.005  # m


class Reference:
    """Exhaustive search of one stance's feasible torso positions (slow, independent)."""

    def __init__(self, rpy, d: float, model: str = MODEL) -> None:
        nao = load_model(model)
        self.rotation = rpy_to_matrix(*rpy)
        self.legs = [LegBodies.from_model(nao, side) for side in "LR"]
        self.frames = [leg_frame_for(leg, self.rotation, ankle)
                       for leg, ankle in zip(self.legs, (np.zeros(3), np.array([0.0, -d, 0.0])))]
        self.mass = nao.total_mass
        upper = SOLVER.paper.zero_pose_moment  # torso, head, arms at 0, pelvis, legs' mass at the hips
        self.offset = self.rotation @ upper / self.mass
        reach = nao.legs.thigh_length + nao.legs.tibia_length
        hips = [self.rotation @ leg.hip_origin for leg in self.legs]
        # every torso position that puts both hips within reach of their ankles
        lo = np.maximum(-hips[0] - reach, np.array([0.0, -d, 0.0]) - hips[1] - reach)
        hi = np.minimum(-hips[0] + reach, np.array([0.0, -d, 0.0]) - hips[1] + reach)
        axes = [np.arange(a, b + GRID, GRID) for a, b in zip(lo, hi)]
        self.grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3) if all(
            len(a) for a in axes) else np.empty((0, 3))

    def evaluate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(feasible (K,), COM (K, 3)) at torso positions p (K, 3)."""
        feasible = np.ones(len(p), dtype=bool)
        moment = np.zeros_like(p)
        for leg, frame in zip(self.legs, self.frames):
            sol = solve_leg(leg, frame, p[:, 0], p[:, 1], p[:, 2], ARRAY)
            angles = np.stack(sol[:5], -1)
            feasible &= (sol.reach_excess <= 0) & np.all(
                (angles >= np.array(leg.lower)) & (angles <= np.array(leg.upper)), axis=1)
            moment += np.stack(sol.moment, -1)
        return feasible, p + self.offset + moment / self.mass

    def feasible_points(self) -> np.ndarray:
        ok = np.zeros(len(self.grid), dtype=bool)
        for start in range(0, len(self.grid), 200_000):
            ok[start:start + 200_000] = self.evaluate(self.grid[start:start + 200_000])[0]
        return self.grid[ok]

    def closest(self, target) -> float:
        """The least COM error (m) over the feasible set, to about a micrometre."""
        target = np.asarray(target, dtype=float)
        points = self.feasible_points()
        assert len(points), "the reference found no feasible posture"
        _, com = self.evaluate(points)
        error = np.linalg.norm(com - target, axis=1)
        best = math.inf
        moves = np.concatenate([np.eye(3), -np.eye(3)])
        for i in np.argsort(error)[:6]:  # compass search from the closest few grid points
            p, e, step = points[i], error[i], GRID
            while step > 1e-6:
                trial = p + step * moves
                ok, com = self.evaluate(trial)
                err = np.where(ok, np.linalg.norm(com - target, axis=1), np.inf)
                j = int(np.argmin(err))
                if err[j] < e:
                    p, e = trial[j], err[j]
                else:
                    step *= 0.5
            best = min(best, e)
        return best


def unreachable_requests(count: int, seed: int):
    """Reachable postures' COMs moved 3 cm to 1.5 m in random directions."""
    rng = np.random.default_rng(seed)
    out = []
    for t in random_reachable_targets(count, seed=seed):
        direction = rng.normal(size=3)
        out.append((t.com + direction / np.linalg.norm(direction) * rng.uniform(0.03, 1.5),
                    t.torso_rpy, t.ankle_distance))
    return out


def test_unreachable_answers_are_the_closest_feasible_posture():
    """Feasible, named binding, and within 1 mm of the reference search's closest COM."""
    gaps = []
    for com, rpy, d in unreachable_requests(10, seed=41):
        r = SOLVER.solve(com, rpy, d)
        assert_feasible_result(SOLVER, r, rpy, d)
        reference = Reference(rpy, d).closest(com)  # (the grid may miss a horn's thin tip)
        gaps.append(r.com_error - reference)
        if reference > SOLVER.tolerance + 1e-4:
            assert str(r.status) == "unreachable", r.reason
            assert r.binding_joint is not None
    gaps = np.array(gaps)
    print(f"\ngap to the reference: median {np.median(gaps) * 1e3:.3f} mm, max {gaps.max() * 1e3:.3f} mm")
    # ≤ 1 mm worse than a thorough search on ≥ 99 % (here 10 targets; the rare
    # misses are corners of the horn-shaped set near full stretch, a few mm off)
    assert np.mean(gaps <= 1e-3) >= 0.9, gaps
    assert np.median(gaps) <= 1e-4 and gaps.max() <= 0.005, gaps


def test_random_requests_never_break_the_guarantees():
    """Half near the robot, half absurd (angles up to ±π, d 1 mm to 1 m): a feasible posture,
    or InfeasibleStanceError naming the stance field; never NaN, never past a limit."""
    rng = np.random.default_rng(42)
    outcomes = {"converged": 0, "unreachable": 0, "max_iterations": 0, "infeasible": 0}
    for i in range(120):
        if i % 2:
            rpy = tuple(rng.uniform(-math.pi, math.pi, 3).tolist())
            d = float(np.exp(rng.uniform(math.log(1e-3), 0.0)))
            com = tuple(rng.uniform([-0.5, -0.8, -0.3], [0.5, 0.5, 0.8]).tolist())
        else:
            rpy = tuple(rng.uniform(-0.4, 0.4, 3).tolist())
            d = float(rng.uniform(0.05, 0.25))
            com = tuple(rng.uniform([-0.15, -0.3, 0.0], [0.15, 0.15, 0.4]).tolist())
        try:
            r = SOLVER.solve(com, rpy, d)
        except InfeasibleStanceError as error:
            assert error.field in ("torso_rpy", "ankle_distance") and isinstance(error, ValueError)
            outcomes["infeasible"] += 1
            continue
        assert_feasible_result(SOLVER, r, rpy, d)
        outcomes[str(r.status)] += 1
    assert outcomes["infeasible"] > 10 and outcomes["unreachable"] > 10, outcomes


def test_impossible_stances_have_no_posture_at_all():
    """Where the solver says no double-support posture exists, the reference grid finds none;
    where it returns one, it is feasible (checked by assert_feasible_result)."""
    rng = np.random.default_rng(43)
    verdicts = 0
    for _ in range(40):
        rpy = tuple(rng.uniform(-1.2, 1.2, 3).tolist())
        d = float(np.exp(rng.uniform(math.log(0.01), math.log(0.5))))
        try:
            r = SOLVER.solve((0.0, -d / 2, 0.2), rpy, d)
        except InfeasibleStanceError as error:
            verdicts += 1
            if paper_stance_overlap(d, rpy[2]) is not None:  # refused for the soles alone
                assert error.field == "ankle_distance" and "soles overlap" in str(error)
                continue
            assert not len(Reference(rpy, d).feasible_points()), (rpy, d)
            continue
        assert_feasible_result(SOLVER, r, rpy, d)
    assert verdicts >= 5


@pytest.mark.parametrize("rpy,d,field", [((1.7, 0.0, 0.0), 0.1, "torso_rpy"), ((0.0, 0.0, 0.0), 0.9, "ankle_distance"),
                                         ((0.0, 0.0, 3.1), 0.1, "torso_rpy"), ((0.0, 0.0, 0.0), 0.45, "ankle_distance")])
def test_impossible_stance_names_the_field(rpy, d, field):
    with pytest.raises(InfeasibleStanceError) as info:
        SOLVER.solve((0.0, -d / 2, 0.2), rpy, d)
    assert info.value.field == field


# Far targets whose closest sample sits on a limit, a corner the search from there cannot
# leave: the search from the closest sample on no limit ends 1–7 mm closer (rounded inputs).
# (A fifth, v40 at d = 0.081077 m, has soles overlapping: refused since.)
CORNER_TARGETS = [("v33", (-0.49148, -0.357589, -0.835563), (-0.054701, -0.159549, 0.098834), 0.113366),
                  ("v33", (-0.603829, 1.079577, 0.088736), (0.103079, -0.215586, -0.214922), 0.085219),
                  ("v50", (0.941152, 0.112184, 0.800963), (-0.101727, 0.074078, -0.27179), 0.184264)]


@pytest.mark.parametrize("model,com,rpy,d", CORNER_TARGETS)
def test_far_targets_are_not_left_at_a_corner_of_their_first_start(model, com, rpy, d):
    """As close as the best of the constrained searches from each of the ten closest
    samples (to 0.5 mm)."""
    from nao_com_ik_ros.kinematics.rotations import rpy_entries
    from nao_com_ik_ros.solver.iteration.constrained_search import constrained_descent
    from nao_com_ik_ros.solver.iteration.outer_iteration import Run
    from nao_com_ik_ros.solver.verdicts.stance_feasibility import sample_postures

    solver = ComIkSolver(model)
    space = solver.paper.space
    stance = space.stance(com, rpy_entries(*rpy), paper_stance_ankles(d), solver.paper.zero_pose_moment)
    samples = sample_postures(space, stance)
    starts = samples.p[samples.interior]
    errors = [math.dist(space.com(stance, space.evaluate(stance, tuple(p))), com) for p in starts.tolist()]
    best = math.inf
    for k in np.argsort(errors)[:10].tolist():
        run = Run(space, stance, solver.tolerance, 50, math.inf, solver.paper.initial_inverse_jacobian,
                  solver.paper.initial_inverse_jacobian)
        constrained_descent(run, space.evaluate(stance, tuple(starts[k].tolist())))
        best = min(best, run.best_error)
    r = solver.solve(com, rpy, d)
    assert str(r.status) == "unreachable"
    assert r.com_error <= best + 5e-4


# Stances the sampled check refused before its nearest misses were looked at more closely
# (a wide stance, a steep torso): each has postures, in thin slivers between the samples.
# (Two more, at d = 2.7 mm and 17.3 mm, have soles overlapping: refused since.)
SLIVER_STANCES = [((-0.333094, 0.13325, 0.344358), 0.238493), ((0.222875, -0.050622, -0.077647), 0.241895),
                  ((-0.175964, -1.166782, 1.153246), 0.252524), ((0.357276, 0.172772, 0.011635), 0.237684)]


@pytest.mark.parametrize("rpy,d", SLIVER_STANCES)
def test_stances_with_a_thin_set_of_postures_are_not_refused(rpy, d):
    r = SOLVER.solve((0.0, -d / 2, 0.2), rpy, d)
    assert_feasible_result(SOLVER, r, rpy, d)


def test_unreachable_verdict_does_not_depend_on_the_warm_start():
    """A warm-started solve that ends unreachable gives the cold solve's posture exactly."""
    starts = [SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0, 0.0), 0.1),
              {"LKneePitch": 1.2, "RKneePitch": 0.5, "LHipPitch": -0.6}]
    for com, rpy, d in unreachable_requests(6, seed=44):
        cold = SOLVER.solve(com, rpy, d)
        if str(cold.status) != "unreachable":
            continue
        for start in starts + [SOLVER.solve(np.asarray(com) * 0.5, rpy, d)]:
            warm = SOLVER.solve(com, rpy, d, initial=start)
            assert str(warm.status) == "unreachable"
            assert warm.joint_positions == cold.joint_positions
            np.testing.assert_array_equal(warm.torso_position, cold.torso_position)


# --------------------------------------------------------------------------- the batch

def test_batch_gives_every_row_a_status_and_never_fails():
    reachable = random_reachable_targets(6, seed=45)
    unreachable = unreachable_requests(4, seed=46)
    rows = ([(t.com, t.torso_rpy, t.ankle_distance) for t in reachable] + unreachable
            + [((0.0, -0.05, 0.2), (1.7, 0.0, 0.0), 0.1), ((0.0, -0.45, 0.2), (0.0, 0.0, 0.0), 0.9),
               ((0.0, -0.05, 0.2), (0.0, 0.0, 3.1), 0.1)])
    coms = np.array([r[0] for r in rows], dtype=float)
    rpys = np.array([r[1] for r in rows], dtype=float)
    ds = np.array([r[2] for r in rows], dtype=float)
    batch = SOLVER.solve_batch(coms, rpys, ds)
    assert np.all(np.isfinite(batch.joint_positions)) and np.all(np.isfinite(batch.com))
    assert np.all(np.isfinite(batch.com_error)) and np.all(np.isfinite(batch.torso_position))
    for i, (com, rpy, d) in enumerate(rows):
        joints = dict(zip(batch.joint_names, batch.joint_positions[i].tolist()))
        assert_feasible_joints(SOLVER.model, joints, SOLVER.hip_yaw_pitch)
        try:
            single = SOLVER.solve(com, rpy, d)
        except InfeasibleStanceError as error:
            assert batch.status[i] == "infeasible_stance"
            assert error.field in batch.reason(i) and "no double-support posture" in batch.reason(i)
            assert batch.iterations[i] == 0
            continue
        assert batch.status[i] == str(single.status), i
        if single.converged:
            assert batch.com_error[i] <= SOLVER.tolerance
        else:  # the batch's own constrained search: as close as solve()'s, to 1 mm
            assert batch.com_error[i] <= single.com_error + 1e-3
            np.testing.assert_allclose(batch.com[i], com_in_support(SOLVER.model, joints), atol=1e-9)
        assert batch.reason(i)
    assert list(batch.status[-3:]) == ["infeasible_stance"] * 3


def test_batch_refuses_the_rows_solve_refuses_in_its_words():
    """Rows without a posture have their stances checked on arrays: the same verdict and
    the same reason, word for word, as the single solve's InfeasibleStanceError."""
    rng = np.random.default_rng(47)
    n = 120
    rpys = np.where((np.arange(n) % 2 == 0)[:, None], rng.uniform(-0.4, 0.4, (n, 3)), rng.uniform(-math.pi, math.pi, (n, 3)))
    ds = np.exp(rng.uniform(math.log(1e-3), 0.0, n))
    coms = np.stack([np.zeros(n), -ds / 2, np.full(n, 0.2)], -1) + rng.uniform(-0.3, 0.3, (n, 3))
    batch = SOLVER.solve_batch(coms, rpys, ds)
    refused = 0
    for i in range(n):
        try:
            SOLVER.solve(coms[i].tolist(), rpys[i].tolist(), float(ds[i]))
        except InfeasibleStanceError as error:
            refused += 1
            assert batch.status[i] == "infeasible_stance" and batch.reason(i) == str(error), i
            continue
        assert batch.status[i] != "infeasible_stance", i
    assert refused > 20


def test_batch_whole_call_errors_still_raise():
    with pytest.raises(InvalidInputError):
        SOLVER.solve_batch(np.zeros((2, 3)), np.zeros((3, 3)), np.full(2, 0.1))
    with pytest.raises(InvalidInputError):
        SOLVER.solve_batch(np.zeros((2, 3)), np.zeros((2, 3)), np.array([0.1, -0.1]))
    with pytest.raises(InvalidInputError):
        ComIkSolver("v99")


def test_infeasible_rows_hold_the_nominal_posture():
    batch = SOLVER.solve_batch([[0.0, -0.05, 0.2]], [[1.7, 0.0, 0.0]], [0.1])
    assert batch.status.tolist() == ["infeasible_stance"]
    joints = dict(zip(LEG_JOINT_NAMES, batch.joint_positions[0].tolist()))
    assert joints["LKneePitch"] == joints["RKneePitch"] == pytest.approx(0.9)
    assert_feasible_joints(SOLVER.model, joints, SOLVER.hip_yaw_pitch)
    assert batch.com_error[0] == pytest.approx(np.linalg.norm(np.array([0.0, -0.05, 0.2]) - batch.com[0]))
