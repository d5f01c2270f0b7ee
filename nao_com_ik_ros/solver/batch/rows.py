"""The batch's rows on arrays: both legs, the COM and the 22 constraints, and their first-order model.

For M rows (one torso orientation, ankle distance and target each) and M torso positions
p (m): both legs by the closed form of ``leg_kinematics`` (eq. 9–14) in one call on
(2, M) arrays (left leg first), the whole-body COM

    X_c(p) = p + R·(fixed moment)/M + Σ leg moments/M,

and the constraints g(p) ≤ 0 of ``feasible_set`` (g[0:10] angle − upper, g[10:20]
lower − angle, each leg's five joints in turn, in ``TorsoSpace.values``'s form smooth at
full stretch; g[20:22] reach excess, m). :func:`linearise` gives J = ∂X_c/∂p and
G = ∂g/∂p by forward differences, as ``TorsoSpace.linearise`` did.
"""
from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..numerics.array_ops import ARRAY
from ..stances.feasible_set import PROBE_STEP
from ..legs.leg_kinematics import LegBodies, LegFrame, LegSolution, leg_angles, solve_leg

if TYPE_CHECKING:
    from ..modes.paper_mode import PaperMode

_STRETCHED = 1e-6  #: m from full stretch within which a leg counts as straight


class Rows:
    """What is fixed for M rows: both legs' frames, packed (2, 15, M) as each leg's m (9),
    q (3), n (3) so that a subset of rows is one copy (``pair``: one frame of (2, M)
    entries, both legs in one evaluation; ``frames``: each leg's); the COM's constant part
    R·(fixed moment)/M (M, 3) m; the targets (M, 3) m."""

    __slots__ = ("packed", "offset", "target", "pair", "frames")

    def __init__(self, packed: np.ndarray, offset: np.ndarray, target: np.ndarray) -> None:
        self.packed, self.offset, self.target = packed, offset, target
        self.pair = LegFrame(tuple(packed[:, :9].transpose(1, 0, 2)), tuple(packed[:, 9:12].transpose(1, 0, 2)),
                             tuple(packed[:, 12:].transpose(1, 0, 2)))
        self.frames = tuple(LegFrame(tuple(leg[:9]), tuple(leg[9:12]), tuple(leg[12:])) for leg in packed)

    @classmethod
    def of(cls, frames: list[LegFrame], offset: np.ndarray, target: np.ndarray) -> "Rows":
        return cls(np.array([list(fr.m) + list(fr.q) + list(fr.n) for fr in frames], dtype=float), offset, target)

    def take(self, rows: np.ndarray) -> "Rows":
        return Rows(self.packed[:, :, rows], self.offset[rows], self.target[rows])


class _Pair(NamedTuple):
    bodies: LegBodies  #: both legs' masses and first moments as (2, 1) arrays
    lower: np.ndarray  #: (5, 2, 1) rad
    upper: np.ndarray


_PAIRS: dict[int, tuple] = {}


def _pair(solver: "PaperMode") -> _Pair:
    """Both legs as one ``LegBodies`` whose masses are (2, 1) arrays (left, right): the
    closed form of ``leg_kinematics`` then solves both legs of M rows in one (2, M) call."""
    legs = solver.legs
    entry = _PAIRS.get(id(legs))
    if entry is None or entry[0] is not legs:
        left, right = legs
        assert (left.thigh, left.tibia) == (right.thigh, right.tibia)
        masses = tuple(np.array([[a], [b]]) for a, b in zip(left.masses, right.masses))
        coms = tuple(tuple(np.array([[a], [b]]) for a, b in zip(ca, cb)) for ca, cb in zip(left.coms, right.coms))
        pair = _Pair(replace(left, masses=masses, coms=coms), np.array([left.lower, right.lower]).T[..., None],
                     np.array([left.upper, right.upper]).T[..., None])
        if len(_PAIRS) > 8:
            _PAIRS.clear()
        entry = _PAIRS[id(legs)] = (legs, pair)
    return entry[1]


def legs_at(solver: "PaperMode", rows: Rows, p: np.ndarray) -> LegSolution:
    """Both legs at M torso positions (``solve_leg``): fields (2, M), left leg first."""
    return solve_leg(_pair(solver).bodies, rows.pair, p[:, 0], p[:, 1], p[:, 2], ARRAY)


def angles_at(solver: "PaperMode", rows: Rows, p: np.ndarray) -> tuple:
    """Both legs' five angles and reach excess (``leg_angles``, no mass moments): (2, M) each."""
    return leg_angles(_pair(solver).bodies, rows.pair, p[:, 0], p[:, 1], p[:, 2], ARRAY)


def angle_columns(legs) -> np.ndarray:
    """Both legs' five angles ((2, M) each, ``legs_at`` or ``angles_at``) as (M, 10): the
    left leg's five, then the right's, as the leg joints' columns without HipYawPitch."""
    return np.stack(legs[:5]).transpose(2, 1, 0).reshape(-1, 10)


def com_of(solver: "PaperMode", rows: Rows, p: np.ndarray, legs: LegSolution) -> np.ndarray:
    """X_c = p + R·(fixed moment)/M + Σ leg moments/M (M, 3)."""
    return p + rows.offset + np.stack(legs.moment, -1).sum(axis=0) / solver.mass


def feasible(solver: "PaperMode", legs) -> np.ndarray:
    """Both legs reach and every angle is inside its limits (the plain test of ``evaluate``)."""
    pair, a = _pair(solver), np.stack(legs[:5])
    return np.all(legs[5] <= 0, axis=0) & np.all((a >= pair.lower) & (a <= pair.upper), axis=(0, 1))


def values(solver: "PaperMode", legs) -> np.ndarray:
    """g(p) (M, 22) in ``TorsoSpace.values``'s form, smooth at full stretch: the pitch limits
    as u·|u| ≶ β² (β, γ the thigh– and tibia–line angles of the leg's triangle). ``legs``:
    both legs' five angles and reach excess, (2, M) each."""
    roll, pitch, knee, ankle_pitch, ankle_roll, excess = legs[:6]
    pair = _pair(solver)
    l1, l2, lo, hi = pair.bodies.thigh, pair.bodies.tibia, pair.lower, pair.upper
    s = np.minimum(l1 + l2 + excess, l1 + l2)
    beta = np.arccos(np.clip((l1 * l1 + s * s - l2 * l2) / (2.0 * l1 * s), -1.0, 1.0))
    gamma = np.arccos(np.clip((l2 * l2 + s * s - l1 * l1) / (2.0 * l2 * s), -1.0, 1.0))
    theta, phi = pitch + beta, pitch + knee + ankle_pitch
    u_hi, u_lo, a_hi, a_lo = theta - hi[1], theta - lo[1], phi - theta - hi[3], phi - theta - lo[3]
    upper = [roll - hi[0], u_hi * np.abs(u_hi) - beta * beta, knee - hi[2], a_hi * np.abs(a_hi) - gamma * gamma,
             ankle_roll - hi[4]]
    lower = [lo[0] - roll, beta * beta - u_lo * np.abs(u_lo), lo[2] - knee, gamma * gamma - a_lo * np.abs(a_lo),
             lo[4] - ankle_roll]
    # (5, 2, M) → each leg's five in a row: g[0:10] upper, g[10:20] lower, g[20:22] reach
    return np.concatenate([np.stack(upper, 1).reshape(10, -1), np.stack(lower, 1).reshape(10, -1), excess]).T


def reach_normals(rows: Rows, p: np.ndarray) -> np.ndarray:
    """∂(reach excess)/∂p of both legs (M, 2, 3): (p − Mᵀ·q)/‖·‖."""
    m, q = rows.packed[:, :9], rows.packed[:, 9:12]  # (2, 9, M), (2, 3, M)
    u = p[:, None] - np.stack([m[:, k] * q[:, 0] + m[:, 3 + k] * q[:, 1] + m[:, 6 + k] * q[:, 2]
                               for k in range(3)], -1).transpose(1, 0, 2)
    return u / np.maximum(np.linalg.norm(u, axis=2), 1e-300)[..., None]


def linearise(solver: "PaperMode", rows: Rows, p: np.ndarray, com: np.ndarray, g: np.ndarray,
              nominal_jacobian: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """J = ∂X_c/∂p (M, 3, 3) and G = ∂g/∂p (M, 22, 3) by forward differences along the
    directions D (rows of (M, 3, 3)): the axes, or with a leg within _STRETCHED of full
    stretch the reach sphere's two tangents and inward normal (the COM's √-response
    there replaced by the model's J). Elsewhere a probe out of reach is taken backwards."""
    n = len(p)
    slack = -g[:, 20:]
    straight = np.argmin(slack, axis=1)
    stretched = slack[np.arange(n), straight] < _STRETCHED
    d = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    if stretched.any():
        normal = reach_normals(rows.take(stretched), p[stretched])[np.arange(stretched.sum()), straight[stretched]]
        axis = np.argmin(np.abs(normal), axis=1)  # t1 = normal × the axis it is least along
        t1 = np.cross(normal, np.eye(3)[axis])
        t1 /= np.linalg.norm(t1, axis=1)[:, None]
        d[stretched] = np.stack([t1, np.cross(normal, t1), -normal], 1)
    # the three probes of every row in one evaluation: (M·3,) rows, row-major (row, probe)
    step = np.full((n, 3), PROBE_STEP)
    probe = (p[:, None] + PROBE_STEP * d).reshape(-1, 3)
    each = rows.take(np.repeat(np.arange(n), 3))
    legs = legs_at(solver, each, probe)
    back = np.repeat(~stretched, 3) & (legs.reach_excess > 0).any(axis=0)
    if back.any():
        step.reshape(-1)[back] = -PROBE_STEP
        probe[back] = (p[:, None] - PROBE_STEP * d).reshape(-1, 3)[back]
        legs = merge(legs, legs_at(solver, each.take(back), probe[back]), back)
    jac = np.swapaxes(((com_of(solver, each, probe, legs).reshape(n, 3, 3) - com[:, None]) / step[..., None]), 1, 2)
    grads = np.swapaxes((values(solver, legs).reshape(n, 3, 22) - g[:, None]) / step[..., None], 1, 2)
    jac = jac.copy()
    jac[stretched, :, 2] = d[stretched, 2] @ nominal_jacobian.T  # the model's J along the normal
    return jac @ d, grads @ d


def merge(legs: LegSolution, sub: LegSolution, mask: np.ndarray) -> LegSolution:
    """``legs`` with the rows at ``mask`` replaced by ``sub``'s."""
    fields = [np.array(a, copy=True) for a in tuple(legs[:6]) + tuple(legs.moment)]
    for a, b in zip(fields, tuple(sub[:6]) + tuple(sub.moment)):
        a[:, mask] = b
    return LegSolution(*fields[:6], tuple(fields[6:]))
