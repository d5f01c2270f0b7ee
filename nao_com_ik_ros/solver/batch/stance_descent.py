"""The free descent of a planted stance's solve on arrays of rows: eq. 8 with Broyden's
correction, each posture completed by the torso yaw ψ and ``HipYawPitch`` h that hold both
feet's yaws, for all rows at once.

Per row as ``StanceModes.solve``: the torso placed by eq. 8 from the nominal bent-knee
posture, then p ← p + H·(X_tc − X_c) with H from the model's nominal inverse Jacobian,
refined by Broyden's update (``torso_update``), while the postures stay feasible and the
error falls. The completion is Newton's method on the closed-form yaw conditions
(``yaw_conditions``, on arrays) with their exact Jacobian, each step predicted to first
order from the last posture (∂(ψ, h)/∂p = −J_q⁻¹·J_p, implicit differentiation); a
completed posture holds both yaws to ``YAW_TOLERANCE`` by its own evaluation. A row ends here only
converged; any other (a start outside the feasible set, a step leaving it or not
lowering the error, a completion that fails, the pass budget) is left to the single
solve, which also decides its stance.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...kinematics.rotations import rpy_entries
from ..iteration.torso_update import broyden_update, placement_for_stance, torso_shift
from ..numerics.array_ops import ARRAY
from ..stances.planted_surface import LAST_STEP, YAW_TOLERANCE
from ..stances.yaw_conditions import foot_terms, sensitivity, yaw_conditions
from ..stances.stance_postures import StanceModel
from .stance_rows import RowPostures, evaluate_rows, wrap_rows

_NEWTON_STEPS = 6  #: Newton steps of a completion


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
    targets: np.ndarray  #: (N, 2) the (left, right) foot yaws a row holds
    terms: tuple  #: R₀ = Ry(θ)·Rx(φ) per row and the legs' ``foot_terms``

    @classmethod
    def of(cls, sm: StanceModel, roll: np.ndarray, pitch: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
           targets: np.ndarray) -> "_Stance":
        r0 = rpy_entries(roll, pitch, np.zeros_like(roll), np)
        terms = (r0, foot_terms(sm, r0, tuple(tuple(a.T) for a in ankles), targets.T, ARRAY))
        return cls(sm, roll, pitch, ankles, sm.fixed_moment(None), targets, terms)

    def take(self, keep: np.ndarray) -> "_Stance":
        return self._replace(roll=self.roll[keep], pitch=self.pitch[keep],
                             ankles=(self.ankles[0][keep], self.ankles[1][keep]), targets=self.targets[keep],
                             terms=_rows_of(self.terms, keep))

    def at(self, p: np.ndarray, psi: np.ndarray, h: np.ndarray) -> RowPostures:
        return evaluate_rows(self.sm, self.roll, self.pitch, self.ankles, self.fixed, p, psi, h, self.terms[0])

    def yaw_errors(self, yaw: np.ndarray) -> np.ndarray:
        return wrap_rows(yaw - self.targets)

    def newton(self, p: np.ndarray, psi: np.ndarray, h: np.ndarray) -> tuple:
        """Per row the Newton step (Δψ, Δh) on (f_L, f_R) = 0, max |f| (m), and J_q⁻¹ with the
        conditions' rows (for ``yaw_conditions.sensitivity``)."""
        (fl, fr), (gl, gr) = yaw_conditions(ARRAY, *self.terms, p[:, 0], p[:, 1], p[:, 2], psi, h)
        a, b, c, d = gl[3], gl[4], gr[3], gr[4]
        det = a * d - b * c
        det = np.where(np.abs(det) > 1e-12, det, np.nan)  # singular: those rows' completions fail
        i00, i01, i10, i11 = d / det, -b / det, -c / det, a / det
        size = np.maximum(np.abs(fl), np.abs(fr))
        return i00 * fl + i01 * fr, i10 * fl + i11 * fr, size, ((i00, i01, i10, i11), gl, gr)


def _rows_of(tree: object, keep: np.ndarray) -> object:
    """``tree`` (nested tuples of arrays over rows, and constants) at the rows ``keep``."""
    if isinstance(tree, tuple):
        return tuple(_rows_of(t, keep) for t in tree)
    return tree[keep] if isinstance(tree, np.ndarray) else tree


def _complete(stance: _Stance, p: np.ndarray, psi: np.ndarray,
              h: np.ndarray) -> tuple[np.ndarray, np.ndarray, RowPostures, np.ndarray, tuple]:
    """(ψ, h) holding both yaws at p by Newton steps from (ψ, h), the postures there, whether
    each row's completion held (its posture's own yaws within ``YAW_TOLERANCE``) and
    ∂(ψ, h)/∂p per row."""
    for _ in range(_NEWTON_STEPS):
        dpsi, dh, size, jacobians = stance.newton(p, psi, h)
        psi, h = psi - dpsi, h - dh
        if not (size > LAST_STEP).any():
            break
    posture = stance.at(p, psi, h)
    held = np.all(np.abs(stance.yaw_errors(posture.yaw)) <= YAW_TOLERANCE, axis=1)
    held &= np.isfinite(psi) & (np.abs(h) < 3.0)
    return psi, h, posture, held, sensitivity(*jacobians)


def descend(sm: StanceModel, target: np.ndarray, roll: np.ndarray, pitch: np.ndarray, psi: np.ndarray,
            ankles: tuple[np.ndarray, np.ndarray], yaw_targets: np.ndarray, nominal_h: tuple[float, ...],
            tolerance: float, budget: int) -> Descent:
    """The free descent of N planted rows (module doc); ``psi`` the torso yaws to start
    from, ``yaw_targets`` (N, 2) the feet's yaws."""
    n = len(target)
    stance = _Stance.of(sm, roll, pitch, ankles, yaw_targets)
    # eq. 8 from the nominal posture, with the legs' response to where the ankles are
    p = np.stack(placement_for_stance(rpy_entries(roll, pitch, psi, np), sm.nominal_com_in_torso, sm.nominal_ankles,
                                      nominal_h, tuple(tuple(a.T) for a in ankles), tuple(target.T)), -1)
    psi, h, posture, ok, sens = _complete(stance, p, psi, np.zeros(n))
    rows = np.arange(n)
    live = ok & posture.feasible
    out_rows, out_p, out_psi, out_h, out_posture, out_error, out_passes = [], [], [], [], [], [], []
    hm = tuple(np.full(n, v) for v in nominal_h)
    passes = np.ones(n, dtype=int)
    error = np.linalg.norm(target - posture.com, axis=1)
    com = posture.com

    def keep(mask: np.ndarray) -> None:
        nonlocal rows, stance, target, p, psi, h, posture, error, com, passes, hm, sens
        if mask.all():
            return
        rows, stance, target, p, psi, h = rows[mask], stance.take(mask), target[mask], p[mask], psi[mask], h[mask]
        posture = _take(posture, mask)
        error, com, passes, hm = error[mask], com[mask], passes[mask], tuple(v[mask] for v in hm)
        sens = tuple(v[mask] for v in sens)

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
        dx, dy, dz = dp.T
        t_psi, t_h, t_posture, held, t_sens = _complete(
            stance, trial, psi + sens[0] * dx + sens[1] * dy + sens[2] * dz,
            h + sens[3] * dx + sens[4] * dy + sens[5] * dz)
        fine = held & t_posture.feasible
        t_error = np.linalg.norm(target - t_posture.com, axis=1)
        hm = broyden_update(hm, tuple(dp.T), tuple((t_posture.com - com).T), ARRAY)
        better = fine & (t_error < error)
        p, psi, h, posture, com, sens = trial, t_psi, t_h, t_posture, t_posture.com, t_sens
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
