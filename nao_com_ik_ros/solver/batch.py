"""Many COM targets at once (trajectories, look-up tables, workspace maps, benchmarks).

The same passes as the single solve — closed-form legs, COM, Broyden-corrected eq. 8 —
run on numpy arrays of all targets still iterating (``array_ops.ARRAY``). A target whose
step would leave the feasible set, or whose error stops falling, is finished by the
single solver (the constrained search); so every row is what ``ComIkSolver.solve``
guarantees: a feasible posture, converged or honestly not.

A batch never fails as a whole for a row's sake. A row whose stance admits no
double-support posture gets status ``infeasible_stance``, the nominal bent-knee posture
(inside every limit) at the nominal torso position, and its reason in
``BatchResult.stance_reasons``. Only input wrong for the whole call raises: shapes,
non-finite numbers, an ankle distance ≤ 0.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InfeasibleStanceError, InvalidInputError
from ..model import LEG_JOINT_NAMES
from .array_ops import ARRAY
from .leg_kinematics import LegFrame, leg_frames, solve_leg
from .results import BatchResult, SolveStatus
from .torso_update import broyden_update, torso_shift
from .validation import finite_array

if TYPE_CHECKING:
    from .com_ik_solver import ComIkSolver

_SOLVED_COLUMNS = [i for i, name in enumerate(LEG_JOINT_NAMES) if not name.endswith("HipYawPitch")]


def rpy_matrices(rpy: np.ndarray) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) for each row (N×3×3)."""
    cr, cp, cy = np.cos(rpy).T
    sr, sp, sy = np.sin(rpy).T
    return np.stack([
        np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
        np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
        np.stack([-sp, cp * sr, cp * cr], -1)], -2)


def _take(frame: LegFrame, rows: np.ndarray) -> LegFrame:
    return LegFrame(tuple(v[rows] for v in frame.m), tuple(v[rows] for v in frame.q),
                    tuple(v[rows] for v in frame.n))


def solve_batch(solver: "ComIkSolver", coms: Any, torso_rpys: Any, ankle_distances: Any) -> BatchResult:
    """Solve N targets: ``coms`` (N, 3) m, ``torso_rpys`` (N, 3) rad, ``ankle_distances`` (N,) m."""
    target = finite_array("coms", coms, (-1, 3))
    n = len(target)
    rpy = finite_array("torso_rpys", torso_rpys, (n, 3))
    d = finite_array("ankle_distances", ankle_distances, (n,))
    if (d <= 0).any():
        raise InvalidInputError("ankle_distances", f"must be > 0 (first bad row {int(np.argmax(d <= 0))})")

    rotation = rpy_matrices(rpy)
    ankles = (np.zeros((n, 3)), np.stack([np.zeros(n), -d, np.zeros(n)], -1))
    frames = [leg_frames(rotation, ankle, hyp.T, np.array(hip))
              for ankle, hyp, hip in zip(ankles, solver._hyp_rotations, solver._hips_in_pelvis)]
    offset = rotation @ solver._zero_pose_moment / solver._mass
    p = target - rotation @ np.array(solver._nominal_com_t)  # eq. 8 from the nominal posture, as solve()
    h = tuple(np.full(n, v) for v in solver._initial_inverse_jacobian)

    joints = np.zeros((n, len(LEG_JOINT_NAMES)))
    joints[:, 0] = joints[:, 6] = solver.hip_yaw_pitch
    com_out, error_out, torso_out = np.zeros((n, 3)), np.full(n, np.inf), np.zeros((n, 3))
    passes = np.zeros(n, dtype=int)
    status = np.full(n, SolveStatus.MAX_ITERATIONS.value, dtype=object)
    hand_over = np.zeros(n, dtype=bool)
    lower, upper = np.array(solver._lower), np.array(solver._upper)
    legs_bodies, mass = solver._legs, solver._mass

    # the rows still iterating here, and their state
    rows, goal = np.arange(n), target
    previous_norm = np.full(n, np.inf)
    last: tuple[np.ndarray, np.ndarray] | None = None  # (p, COM) of the previous pass
    for k in range(solver.max_iterations):
        legs = [solve_leg(leg, fr, p[:, 0], p[:, 1], p[:, 2], ARRAY) for leg, fr in zip(legs_bodies, frames)]
        angles = np.stack([a for sol in legs for a in sol[:5]], -1)
        feasible = ((legs[0].reach_excess <= 0) & (legs[1].reach_excess <= 0)
                    & np.all((angles >= lower) & (angles <= upper), axis=1))
        com = p + offset + (np.stack(legs[0].moment, -1) + np.stack(legs[1].moment, -1)) / mass
        err = goal - com
        norm = np.sqrt(np.einsum("ij,ij->i", err, err))
        if last is not None:
            h = broyden_update(h, tuple((p - last[0]).T), tuple((com - last[1]).T), ARRAY)
        good = feasible & (norm < previous_norm)
        hand_over[rows[~good]] = True  # the constrained search is needed: the single solver
        kept = rows[good]
        joints[kept[:, None], _SOLVED_COLUMNS] = angles[good]
        com_out[kept], error_out[kept], torso_out[kept], passes[kept] = com[good], norm[good], p[good], k + 1
        done = good & (norm <= solver.tolerance)
        status[rows[done]] = SolveStatus.CONVERGED.value
        keep = good & ~done
        rows, goal, p, com, err = rows[keep], goal[keep], p[keep], com[keep], err[keep]
        if not len(rows):
            break
        frames = [_take(fr, keep) for fr in frames]
        offset, h, previous_norm = offset[keep], tuple(v[keep] for v in h), norm[keep]
        last = (p, com)
        p = p + np.stack(torso_shift(h, tuple(err.T)), -1)  # eq. 8, Broyden-corrected
    hand_over[rows] = True  # pass budget used up here: let the single solver finish the job

    reasons: dict[int, str] = {}
    for i in np.flatnonzero(hand_over):
        try:
            r = solver.solve(target[i].tolist(), rpy[i].tolist(), float(d[i]))
        except InfeasibleStanceError as error:
            status[i], reasons[int(i)] = SolveStatus.INFEASIBLE_STANCE.value, str(error)
            joints[i], torso_out[i], com_out[i] = solver._nominal_posture(rotation[i], float(d[i]))
            error_out[i], passes[i] = float(np.linalg.norm(target[i] - com_out[i])), 0
            continue
        joints[i] = [r.joint_positions[name] for name in LEG_JOINT_NAMES]
        com_out[i], error_out[i], torso_out[i] = r.com, r.com_error, r.torso_position
        passes[i], status[i] = r.iterations, r.status.value
    return BatchResult(status=status.astype(str), com_error=error_out, iterations=passes,
                       joint_positions=joints, joint_names=LEG_JOINT_NAMES, com=com_out,
                       torso_position=torso_out, stance_reasons=reasons)
