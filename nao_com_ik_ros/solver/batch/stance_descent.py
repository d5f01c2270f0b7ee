"""The free descent of a stance solve on arrays of rows: eq. 8 with Broyden's correction,
each posture completed (planted feet) by the torso yaw ψ and ``HipYawPitch`` h that hold
both feet's yaws, for all rows at once.

Per row as ``StanceModes.solve``: the torso placed by eq. 8 from the nominal bent-knee
posture, then p ← p + H·(X_tc − X_c) with H from the model's nominal inverse Jacobian,
refined by Broyden's update (``torso_update``), while the postures stay feasible and the
error falls. The completion is a chord Newton iteration on the two yaws, its Jacobian
∂yaw/∂(ψ, h) taken per row by differences at the start, each step predicted to first
order from the last posture (∂(ψ, h)/∂p = −(∂yaw/∂(ψ, h))⁻¹·∂yaw/∂p, implicit
differentiation of the yaw conditions, by differences once at the start); a completed
posture holds both yaws to ``YAW_TOLERANCE`` by its own evaluation. A row ends here only
converged; any other (a start outside the feasible set, a step leaving it or not
lowering the error, a completion that fails, the pass budget) is left to the single
solve, which also decides its stance.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..iteration.torso_update import broyden_update, torso_shift
from ..numerics.array_ops import ARRAY
from ..stances.planted_surface import YAW_TOLERANCE
from ..stances.stance_postures import StanceModel
from .stance_rows import RowPostures, evaluate_rows, rotations, wrap_rows, yaws_rows

_CHORD_STEPS = 8  #: chord steps of a completion
_PROBE = 1e-6  #: rad / m: the differences of the chord Jacobian and the prediction


class Descent(NamedTuple):
    """What the rows that converged here hold (arrays over those rows, ``rows`` their index)."""

    rows: np.ndarray
    p: np.ndarray
    psi: np.ndarray
    h: np.ndarray
    postures: RowPostures
    error: np.ndarray
    passes: np.ndarray


class _Stance(NamedTuple):
    sm: StanceModel
    roll: np.ndarray
    pitch: np.ndarray
    ankles: tuple[np.ndarray, np.ndarray]
    fixed: tuple[float, float, float]
    planted: bool
    targets: np.ndarray  #: (N, 2) the (left, right) foot yaws a planted row holds

    def take(self, keep: np.ndarray) -> "_Stance":
        return self._replace(roll=self.roll[keep], pitch=self.pitch[keep],
                             ankles=(self.ankles[0][keep], self.ankles[1][keep]), targets=self.targets[keep])

    def at(self, p: np.ndarray, psi: np.ndarray, h: np.ndarray) -> RowPostures:
        return evaluate_rows(self.sm, self.roll, self.pitch, self.ankles, self.fixed, p, psi, h, self.planted)

    def yaws(self, p: np.ndarray, psi: np.ndarray, h: np.ndarray) -> np.ndarray:
        return yaws_rows(self.sm, self.roll, self.pitch, self.ankles, p, psi, h)

    def yaw_errors(self, yaw: np.ndarray) -> np.ndarray:
        return wrap_rows(yaw - self.targets)


def _chord(stance: _Stance, p: np.ndarray, psi: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row (∂yaw/∂(ψ, h))⁻¹ (N, 2, 2) and ∂(ψ, h)/∂p (N, 2, 3), by differences."""
    base = stance.yaws(p, psi, h)
    jq = np.stack([(stance.yaws(p, psi + _PROBE, h) - base) / _PROBE,
                   (stance.yaws(p, psi, h + _PROBE) - base) / _PROBE], -1)  # (N, 2 yaws, 2 unknowns)
    jp = np.stack([(stance.yaws(p + _PROBE * np.eye(3)[k], psi, h) - base) / _PROBE for k in range(3)], -1)
    det = jq[:, 0, 0] * jq[:, 1, 1] - jq[:, 0, 1] * jq[:, 1, 0]
    det = np.where(np.abs(det) > 1e-9, det, np.nan)  # a singular chord: those rows' completions fail
    inv = np.stack([np.stack([jq[:, 1, 1], -jq[:, 0, 1]], -1), np.stack([-jq[:, 1, 0], jq[:, 0, 0]], -1)], 1)
    inv = inv / det[:, None, None]
    return inv, -np.einsum("nij,njk->nik", inv, jp)


def _complete(stance: _Stance, p: np.ndarray, psi: np.ndarray, h: np.ndarray,
              inv: np.ndarray) -> tuple[np.ndarray, np.ndarray, RowPostures, np.ndarray]:
    """(ψ, h) holding both yaws at p by chord steps from (ψ, h) (on the yaws alone), the
    postures there and whether each row's completion held: its posture's own yaws within
    ``YAW_TOLERANCE``."""
    for _ in range(_CHORD_STEPS):
        e = stance.yaw_errors(stance.yaws(p, psi, h))
        held = np.all(np.abs(e) <= YAW_TOLERANCE, axis=1)
        if held.all():
            break
        step = np.einsum("nij,nj->ni", inv, e)
        psi, h = np.where(held, psi, psi - step[:, 0]), np.where(held, h, h - step[:, 1])
    posture = stance.at(p, psi, h)
    held = np.all(np.abs(stance.yaw_errors(posture.yaw)) <= YAW_TOLERANCE, axis=1)
    held &= np.isfinite(psi) & (np.abs(h) < 3.0)
    return psi, h, posture, held


def descend(sm: StanceModel, target: np.ndarray, roll: np.ndarray, pitch: np.ndarray, psi: np.ndarray,
            ankles: tuple[np.ndarray, np.ndarray], planted: bool, h0: float, yaw_targets: np.ndarray,
            nominal_h: tuple[float, ...], tolerance: float, budget: int) -> Descent:
    """The free descent of N rows of one stance kind (module doc); ``psi`` the torso yaws
    to start from (free feet: kept), ``h0`` the HipYawPitch (free feet: kept), ``yaw_targets``
    (N, 2) the feet's yaws (planted)."""
    n = len(target)
    stance = _Stance(sm, roll, pitch, ankles, sm.fixed_moment(None), planted, yaw_targets)
    r = np.stack(rotations(roll, pitch, psi), -1).reshape(n, 3, 3)
    p = target - r @ np.array(sm.nominal_com_in_torso)  # eq. 8 from the nominal posture
    h = np.full(n, h0)
    inv = sens = None
    if planted:
        inv, sens = _chord(stance, p, psi, h)
        e = stance.yaw_errors(stance.yaws(p, psi, h))  # one chord step from the calibration
        step = np.einsum("nij,nj->ni", inv, e)
        psi, h = psi - step[:, 0], h - step[:, 1]
        psi, h, posture, ok = _complete(stance, p, psi, h, inv)
    else:
        posture = stance.at(p, psi, h)
        ok = np.ones(n, dtype=bool)
    rows = np.arange(n)
    live = ok & posture.feasible
    out_rows, out_p, out_psi, out_h, out_posture, out_error, out_passes = [], [], [], [], [], [], []
    hm = tuple(np.full(n, v) for v in nominal_h)
    passes = np.ones(n, dtype=int)
    error = np.linalg.norm(target - posture.com, axis=1)
    com = posture.com

    def keep(mask: np.ndarray) -> None:
        nonlocal rows, stance, target, p, psi, h, posture, error, com, passes, hm, inv, sens
        rows, stance, target, p, psi, h = rows[mask], stance.take(mask), target[mask], p[mask], psi[mask], h[mask]
        posture = _take(posture, mask)
        error, com, passes, hm = error[mask], com[mask], passes[mask], tuple(v[mask] for v in hm)
        if planted:
            inv, sens = inv[mask], sens[mask]

    keep(live)
    while len(rows):
        done = error <= tolerance
        if done.any():
            out_rows.append(rows[done]), out_p.append(p[done]), out_psi.append(psi[done]), out_h.append(h[done])
            out_posture.append(_take(posture, done)), out_error.append(error[done]), out_passes.append(passes[done])
        go = ~done & (passes < budget)
        keep(go)
        if not len(rows):
            break
        dp = np.stack(torso_shift(hm, tuple((target - com).T)), -1)
        trial = p + dp
        if planted:
            predicted = np.einsum("nij,nj->ni", sens, dp)
            t_psi, t_h, t_posture, held = _complete(stance, trial, psi + predicted[:, 0], h + predicted[:, 1], inv)
        else:
            t_psi, t_h, t_posture, held = psi, h, stance.at(trial, psi, h), np.ones(len(rows), dtype=bool)
        fine = held & t_posture.feasible
        t_error = np.linalg.norm(target - t_posture.com, axis=1)
        hm = broyden_update(hm, tuple(dp.T), tuple((t_posture.com - com).T), ARRAY)
        better = fine & (t_error < error)
        p, psi, h, posture, com = trial, t_psi, t_h, t_posture, t_posture.com
        error, passes = t_error, passes + 1
        keep(better)  # the others: the single solve (a limit in the way, or the error no longer falling)
    if not out_rows:
        empty = np.zeros(0, dtype=int)
        return Descent(empty, np.zeros((0, 3)), np.zeros(0), np.zeros(0), None, np.zeros(0), empty)
    return Descent(np.concatenate(out_rows), np.concatenate(out_p), np.concatenate(out_psi), np.concatenate(out_h),
                   _concatenate(out_posture), np.concatenate(out_error), np.concatenate(out_passes))


def _take(posture: RowPostures, mask: np.ndarray) -> RowPostures:
    legs = tuple(type(sol)(*(v[mask] for v in sol[:6]), tuple(v[mask] for v in sol.moment)) for sol in posture.legs)
    frames = tuple(type(f)(tuple(v[mask] for v in f.m), tuple(v[mask] for v in f.q), tuple(v[mask] for v in f.n))
                   for f in posture.frames)
    return RowPostures(legs, frames, posture.com[mask], posture.yaw[mask], posture.feasible[mask])


def _concatenate(parts: list[RowPostures]) -> RowPostures:
    legs = tuple(type(parts[0].legs[k])(*(np.concatenate([p.legs[k][j] for p in parts]) for j in range(6)),
                                        tuple(np.concatenate([p.legs[k].moment[j] for p in parts]) for j in range(3)))
                 for k in range(2))
    return RowPostures(legs, (), np.concatenate([p.com for p in parts]), np.concatenate([p.yaw for p in parts]),
                       np.concatenate([p.feasible for p in parts]))
