"""Many COM targets at once (trajectories, look-up tables, workspace maps, benchmarks).

The same passes as the single solve — closed-form legs, COM, Broyden-corrected eq. 8 —
run on numpy arrays of all targets still iterating (``array_ops.ARRAY``). A step past a
limit is clamped back onto the feasible set on the arrays too (Newton steps along the
most violated constraint's gradient), so reachable targets whose path touches a limit
stay vectorised. A row whose error stops falling (an unreachable target, most likely) is
finished by the constrained search on arrays too (``batch_unreachable``,
``batch_constrained``, ``batch_rows``): the single solver's trust-region active-set search and its
restarts from joint-space samples, over all such rows at once. So every row is what
``PaperMode.solve`` guarantees: a feasible posture, converged or honestly not. Only a
handful of such rows, or a row for which no feasible posture was found at all (its
stance may admit none), is finished by ``PaperMode.solve`` itself.

A batch never fails as a whole for a row's sake. A row whose stance admits no
double-support posture (its soles overlapping, ``sole_overlap``, or no posture of the
legs at all) gets status ``infeasible_stance``, the nominal bent-knee posture
(inside every limit) at the nominal torso position, and its reason in
``BatchResult.stance_reasons``. Only input wrong for the whole call raises: shapes,
non-finite numbers, an ankle distance ≤ 0.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ...exceptions import InfeasibleStanceError, InvalidInputError
from ...kinematics.rotations import rpy_entries
from ...model import LEG_JOINT_NAMES
from ..numerics.array_ops import ARRAY
from .rows import Rows, angle_columns, angles_at, com_of, feasible, legs_at, merge
from .unreachable import finish
from ..stances.feasible_set import LIMIT_MARGIN, PROBE_STEP, REACH_MARGIN
from ..stances.sole_overlap import paper_stance_overlaps
from ..stances.stance_spec import StanceSpec
from ..legs.leg_kinematics import leg_frames
from ..results.result_types import BatchResult, SolveStatus
from ..verdicts.stance_feasibility import stance_bindings
from ..iteration.torso_update import broyden_update, placement_for_stance, torso_shift
from ..stances.validation import finite_array

if TYPE_CHECKING:
    from ..modes.paper_mode import PaperMode

_FAR = 1e3  #: m: targets beyond are searched for at this distance, in their direction (as solve())
#: hand-over rows from which the constrained search runs on arrays: below, its fixed cost
#: (numpy's per-call overhead over some ten passes) exceeds the single solver's ~1–2 ms
#: per row (measured break-even: 32–40 rows)
_VECTORISED_FROM = 32
_SCREENED_FROM = 4  #: rows without a posture from which their stances are checked on arrays
_CLAMP_STEPS = 6  #: Newton steps of the vectorised clamp before a row goes to the single solver
_SOLVED_COLUMNS = [i for i, name in enumerate(LEG_JOINT_NAMES) if not name.endswith("HipYawPitch")]


def rpy_matrices(rpy: np.ndarray) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) for each row (N×3×3)."""
    return np.stack(rpy_entries(rpy[:, 0], rpy[:, 1], rpy[:, 2], np), -1).reshape(-1, 3, 3)


def _limit_values(solver: "PaperMode", rows: Rows, p: np.ndarray) -> np.ndarray:
    """The 22 constraint values of ``feasible_set`` at N torso positions, plain (angle −
    bound, reach excess), without the legs' mass moments: (N, 22)."""
    a = angles_at(solver, rows, p)
    angles = angle_columns(a)
    return np.concatenate([angles - np.array(solver.upper), np.array(solver.lower) - angles, a[5].T], -1)


def _clamp(solver: "PaperMode", constants: Rows, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's limit clamping, generalised to the torso position and vectorised: Newton
    steps along the gradient of each row's most violated constraint (reach first) until
    every joint is inside its limits. Returns the clamped positions and which succeeded."""
    p = p.copy()
    rows = np.arange(len(p))
    ok = np.zeros(len(p), dtype=bool)
    for _ in range(_CLAMP_STEPS):
        g = _limit_values(solver, constants.take(rows), p[rows])
        inside = g.max(axis=1) <= 0.0
        ok[rows[inside]] = True
        rows, g = rows[~inside], g[~inside]
        if not len(rows):
            break
        sub = constants.take(rows)
        worst = np.where(g[:, 20:].max(axis=1) > 0.0, 20 + np.argmax(g[:, 20:], axis=1), np.argmax(g, axis=1))
        at = np.arange(len(rows))
        value = g[at, worst]
        grad = np.empty((len(rows), 3))
        for k in range(3):
            probe = p[rows].copy()
            probe[:, k] += PROBE_STEP
            grad[:, k] = (_limit_values(solver, sub, probe)[at, worst] - value) / PROBE_STEP
        margin = np.where(worst < 20, LIMIT_MARGIN, REACH_MARGIN)
        size = np.einsum("ij,ij->i", grad, grad)
        p[rows] -= ((value + margin) / np.where(size > 0.0, size, np.inf))[:, None] * grad
    return p, ok


#: a row's stance (its other ankle and support), for the rows the single solver finishes
SpecOf = Callable[[int], StanceSpec]


def _row_ankles(ankles: tuple[np.ndarray, np.ndarray], i: int) -> tuple:
    return tuple(ankles[0][i].tolist()), tuple(ankles[1][i].tolist())


def _impossible_stances(solver: "PaperMode", hand: np.ndarray, rotation: np.ndarray,
                        ankles: tuple[np.ndarray, np.ndarray], all_rows: Rows) -> dict[int, str]:
    """Of the rows without a posture, those whose stance the single solver would refuse,
    with the constraint it names, from the same checks on arrays: the nominal torso
    position infeasible, then no sample fitting both legs (``stance_bindings``). The rest
    (a possible stance, a near miss, ankles beyond any span) are the single solver's."""
    rows = hand[np.linalg.norm(ankles[0][hand] - ankles[1][hand], axis=1) <= solver.max_ankle_distance]
    if len(rows) < _SCREENED_FROM:
        return {}
    nominal = np.array([solver.nominal_torso_position(tuple(rotation[i].ravel().tolist()), _row_ankles(ankles, i))
                        for i in rows.tolist()])
    rows = rows[~feasible(solver, legs_at(solver, all_rows.take(rows), nominal))]
    names = stance_bindings(solver.space, all_rows.take(rows).frames)
    return {int(i): name for i, name in zip(rows.tolist(), names) if name is not None}


def _without_rows(solver: "PaperMode", target: np.ndarray, rpy: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
                  spec_of: SpecOf, refused: dict[int, str]) -> BatchResult:
    """The batch of the rows not ``refused`` (row → reason), and the refused ones as
    ``infeasible_stance`` rows holding the nominal posture."""
    n = len(target)
    keep = np.setdiff1d(np.arange(n), np.fromiter(refused, dtype=int, count=len(refused)))
    joints, torso, com = np.zeros((n, len(LEG_JOINT_NAMES))), np.zeros((n, 3)), np.zeros((n, 3))
    error, passes = np.zeros(n), np.zeros(n, dtype=int)
    status = np.full(n, SolveStatus.INFEASIBLE_STANCE.value, dtype=object)
    reasons = dict(refused)
    if len(keep):
        part = solve_rows(solver, target[keep], rpy[keep], (ankles[0][keep], ankles[1][keep]),
                          lambda i: spec_of(int(keep[i])))
        joints[keep], torso[keep], com[keep] = part.joint_positions, part.torso_position, part.com
        error[keep], passes[keep], status[keep] = part.com_error, part.iterations, part.status
        reasons.update({int(keep[i]): why for i, why in part.stance_reasons.items()})
    rotation = rpy_matrices(rpy)
    for i in refused:
        joints[i], torso[i], com[i] = solver.nominal_posture(rotation[i], _row_ankles(ankles, i))
        error[i] = float(np.linalg.norm(target[i] - com[i]))
    return BatchResult(status=status.astype(str), com_error=error, iterations=passes, joint_positions=joints,
                       joint_names=LEG_JOINT_NAMES, com=com, torso_position=torso, stance_reasons=reasons)


def solve_batch(solver: "PaperMode", coms: Any, torso_rpys: Any, ankle_distances: Any) -> BatchResult:
    """Solve N targets: ``coms`` (N, 3) m, ``torso_rpys`` (N, 3) rad, ``ankle_distances`` (N,) m."""
    target = finite_array("coms", coms, (-1, 3))
    n = len(target)
    rpy = finite_array("torso_rpys", torso_rpys, (n, 3))
    d = finite_array("ankle_distances", ankle_distances, (n,))
    if (d <= 0).any():
        raise InvalidInputError("ankle_distances", f"must be > 0 (first bad row {int(np.argmax(d <= 0))})")
    ankles = (np.zeros((n, 3)), np.stack([np.zeros(n), -d, np.zeros(n)], -1))

    def spec_of(i: int) -> StanceSpec:
        return StanceSpec("free", "double", (0.0, -float(d[i]), 0.0), 0.0)

    overlapping = paper_stance_overlaps(rpy[:, 2], d, solver.model.version)
    if overlapping:
        return _without_rows(solver, target, rpy, ankles, spec_of, overlapping)
    return solve_rows(solver, target, rpy, ankles, spec_of)


def solve_rows(solver: "PaperMode", target: np.ndarray, rpy: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
               spec_of: SpecOf, refused: dict[int, str] | None = None) -> BatchResult:
    """Solve N checked rows of free-feet stances: ``target`` (N, 3), ``rpy`` (N, 3), the
    (left, right) ankles (N, 3) each, ``spec_of(i)`` row i's stance; ``refused`` rows (row
    → reason) are ``infeasible_stance`` without a search."""
    if refused:
        return _without_rows(solver, target, rpy, ankles, spec_of, refused)
    n = len(target)
    rotation = rpy_matrices(rpy)
    frames = [leg_frames(rotation, ankle, hyp.T, np.array(hip))
              for ankle, hyp, hip in zip(ankles, solver.hyp_rotations, solver.hips_in_pelvis)]
    sub = all_rows = Rows.of(frames, rotation @ solver.zero_pose_moment / solver.mass, target)
    h = tuple(np.full(n, v) for v in solver.initial_inverse_jacobian)
    # eq. 8 from the nominal posture with the legs' response to where the ankles are, as solve()
    p = np.stack(placement_for_stance(tuple(rotation.reshape(n, 9).T), solver.nominal_com_t, solver.nominal_ankles,
                                      solver.initial_inverse_jacobian, tuple(tuple(a.T) for a in ankles),
                                      tuple(target.T)), -1)

    joints = np.zeros((n, len(LEG_JOINT_NAMES)))
    joints[:, 0] = joints[:, 6] = solver.hip_yaw_pitch
    com_out, error_out, torso_out = np.zeros((n, 3)), np.full(n, np.inf), np.zeros((n, 3))
    passes = np.zeros(n, dtype=int)
    status = np.full(n, SolveStatus.MAX_ITERATIONS.value, dtype=object)
    hand_over = np.zeros(n, dtype=bool)

    # the rows still iterating here, and their state
    rows = np.arange(n)
    previous_norm = np.full(n, np.inf)
    last: tuple[np.ndarray, np.ndarray] | None = None  # (p, COM) of the previous pass
    for k in range(solver.max_iterations):
        legs = legs_at(solver, sub, p)
        fits = feasible(solver, legs)
        if not fits.all():  # eq. 8 asked for a torso position past a limit: clamp it
            out = np.flatnonzero(~fits)
            clamped, ok = _clamp(solver, sub.take(out), p[out])
            back = out[ok]
            if len(back):
                p = p.copy()
                p[back] = clamped[ok]
                legs = merge(legs, legs_at(solver, sub.take(back), p[back]), back)
                fits[back] = True
        angles = angle_columns(legs)
        com = com_of(solver, sub, p, legs)
        err = sub.target - com
        norm = np.sqrt(np.einsum("ij,ij->i", err, err))
        if last is not None:
            h = broyden_update(h, tuple((p - last[0]).T), tuple((com - last[1]).T), ARRAY)
        good = fits & (norm < previous_norm)
        hand_over[rows[~good]] = True  # stopped contracting: the constrained search
        kept = rows[good]
        joints[kept[:, None], _SOLVED_COLUMNS] = angles[good]
        com_out[kept], error_out[kept], torso_out[kept], passes[kept] = com[good], norm[good], p[good], k + 1
        done = good & (norm <= solver.tolerance)
        status[rows[done]] = SolveStatus.CONVERGED.value
        keep = good & ~done
        rows, p, com, err = rows[keep], p[keep], com[keep], err[keep]
        if not len(rows):
            break
        sub = sub.take(keep)
        h, previous_norm = tuple(v[keep] for v in h), norm[keep]
        last = (p, com)
        p = p + np.stack(torso_shift(h, tuple(err.T)), -1)  # eq. 8, Broyden-corrected
    hand_over[rows] = True  # pass budget used up here: the constrained search finishes the job

    hand = np.flatnonzero(hand_over)
    if len(hand) >= _VECTORISED_FROM:  # the constrained search on arrays (``batch_unreachable``)
        scale = np.linalg.norm(target[hand], axis=1)  # far targets iterated on at _FAR, as solve()
        goal = target[hand] * np.minimum(1.0, _FAR / np.maximum(scale, 1e-300))[:, None]
        sub = Rows(all_rows.packed[:, :, hand], all_rows.offset[hand], goal)
        nominal = np.full((len(hand), 3), np.nan)  # needed only where eq. 8 never had a feasible posture
        for k in np.flatnonzero(~np.isfinite(error_out[hand])):
            nominal[k] = solver.nominal_torso_position(tuple(rotation[hand[k]].ravel().tolist()),
                                                       _row_ankles(ankles, int(hand[k])))
        done = finish(solver, sub, torso_out[hand], error_out[hand], passes[hand], nominal)
        ok, solved = hand[~done.scalar], ~done.scalar
        legs = legs_at(solver, sub.take(solved), done.p[solved])
        joints[ok[:, None], _SOLVED_COLUMNS] = angle_columns(legs)
        com_out[ok] = com_of(solver, sub.take(solved), done.p[solved], legs)
        torso_out[ok], passes[ok], status[ok] = done.p[solved], done.passes[solved], done.status[solved]
        e = target[ok] - com_out[ok]
        error_out[ok] = np.hypot(np.hypot(e[:, 0], e[:, 1]), e[:, 2])  # no overflow for far targets
        hand = hand[done.scalar]

    reasons: dict[int, str] = {}
    bindings = _impossible_stances(solver, hand, rotation, ankles, all_rows)
    for i in hand:  # no feasible posture found yet: the single solver decides the stance
        spec = spec_of(int(i))
        try:
            # the single solver's verdict, from the same samples (the paper's stance: others
            # may take a closer look before they are refused)
            binding = bindings.get(int(i)) if spec.is_paper else None
            if binding is not None:
                raise solver.infeasible_stance(tuple(rpy[i].tolist()), spec, binding)
            if spec.is_paper:
                r = solver.solve(target[i].tolist(), rpy[i].tolist(), -spec.other_ankle[1])
            else:
                r = solver.solve_stance(target[i].tolist(), rpy[i].tolist(), spec)
        except InfeasibleStanceError as error:
            status[i], reasons[int(i)] = SolveStatus.INFEASIBLE_STANCE.value, str(error)
            joints[i], torso_out[i], com_out[i] = solver.nominal_posture(rotation[i], _row_ankles(ankles, int(i)))
            error_out[i], passes[i] = float(np.linalg.norm(target[i] - com_out[i])), 0
            continue
        joints[i] = [r.joint_positions[name] for name in LEG_JOINT_NAMES]
        com_out[i], error_out[i], torso_out[i] = r.com, r.com_error, r.torso_position
        passes[i], status[i] = r.iterations, r.status.value
    return BatchResult(status=status.astype(str), com_error=error_out, iterations=passes,
                       joint_positions=joints, joint_names=LEG_JOINT_NAMES, com=com_out,
                       torso_position=torso_out, stance_reasons=reasons)
