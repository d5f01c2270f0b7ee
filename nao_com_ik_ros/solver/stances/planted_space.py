"""The planted postures as the search sees them: the same face as ``feasible_set``'s TorsoSpace.

A planted stance's postures are a 3-D surface over the torso position p
(``planted_surface``: each p completed by the (ψ, h) that hold the feet's yaws), so the
one search of every stance (``iteration``: eq. 8, the constrained search, restarts) runs on
them through :class:`PlantedSpace`: postures, COMs and constraints at a p, their first-order
model, and the steps back into the feasible set. The constraints g(p) ≤ 0 are the legs' 22
(in ``leg_linearisation``'s smooth form) and h's two limits:

    g[0:22] as ``feasible_set``'s,  g[22] = h − upper,  g[23] = lower − h

Their Jacobians are in closed form: the legs' (``leg_linearisation``) with the frames held,
plus the completion's share through ∂(ψ, h)/∂p = −J_q⁻¹·J_p, by implicit differentiation of
the yaw conditions: ∂/∂ψ in closed form (the torso turning about W's z is, to a leg, a torso
shift of e_z × (A − p), and turns the COM about p) and ∂/∂h in closed form (``leg_derivatives``:
to a leg, h turns the ankle seen from the hip and W's vertical about the HipYawPitch axis).
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

from ...kinematics.rotations import yaw_turned
from ..legs.leg_linearisation import linearise_legs, smooth_limits
from .feasible_set import (LIMIT_MARGIN, REACH_MARGIN, Linearisation, constraints_to_restore,
                           correct_point, least_norm_step, project_point, retract)
from .planted_surface import PostureSurface
from .stance_postures import StanceEvaluation, StancePostures

_MARGINS = [LIMIT_MARGIN] * 20 + [REACH_MARGIN] * 2 + [LIMIT_MARGIN] * 2  #: kept inside each bound by a correction
_NEAR = 0.02  #: m: a posture completed from one farther than this starts from its (ψ, h) alone


def limits(ps: StancePostures, ev: StanceEvaluation) -> list[float]:
    """g at ``ev``: the legs' limits in the smooth form (22) and h's (2), kept on ``ev``."""
    if ev.g is None:
        ev.g = smooth_limits(ps.sm.legs, ev.legs) + [ev.hyp - ps.sm.hyp_upper, ps.sm.hyp_lower - ev.hyp]
    return ev.g


def _leg_of(i: int) -> int:
    """The leg of constraint i < 22 (g's order: upper limits, lower limits, reaches)."""
    return (i % 10) // 5 if i < 20 else i - 20


def _completed_row(ps: StancePostures, p: Sequence[float], s: Sequence[float], i: int, base: Sequence[float],
                   by_h: float) -> list[float]:
    """∂g_i/∂p with the completion's share (module doc): ``base`` the row with the frames
    held, ``by_h`` ∂g_i/∂h, ``s`` ∂(ψ, h)/∂p; the torso's turn ψ is, to a leg, a shift
    e_z × (A − p) of the torso (none for h's own limits)."""
    by_psi = 0.0
    if i < 22:
        ankle = ps.ankles[_leg_of(i)]
        by_psi = -base[0] * (ankle[1] - p[1]) + base[1] * (ankle[0] - p[0])
    return [base[k] + by_psi * s[k] + by_h * s[3 + k] for k in range(3)]


class PlantedSpace:
    """The search's view of one planted stance (``surface``): every method takes the
    stance's :class:`StancePostures` where TorsoSpace takes its Stance."""

    #: kept inside each bound by a constrained step (``active_set``): the legs' as TorsoSpace's
    search_margins = [2.0 * m for m in _MARGINS]

    def __init__(self, surface: PostureSurface) -> None:
        self.surface, self.ps = surface, surface.ps
        self.last: Optional[StanceEvaluation] = None  #: the latest feasible posture: completions start there

    def evaluate(self, ps: StancePostures, p: Sequence[float],
                 near: Optional[StanceEvaluation] = None) -> StanceEvaluation:
        """The posture at p, completed from ``near`` (default: the latest feasible one)."""
        near = near or self.last
        if near is not None and math.dist(p, near.p) > _NEAR:
            ev = self.surface.at(p, guess=(near.psi, near.hyp))  # too far for the first-order prediction
        else:
            ev = self.surface.at(p, near=near)
        if ev.feasible:
            self.last = ev
        return ev

    def values(self, ev: StanceEvaluation) -> list[float]:
        """g of ``limits`` at the posture ``ev`` (TorsoSpace.values)."""
        return limits(self.ps, ev)

    @staticmethod
    def com(ps: StancePostures, ev: StanceEvaluation) -> tuple[float, float, float]:
        return ev.com

    def bindings(self, ev: StanceEvaluation, at_least_one: bool = False) -> list[str]:
        """The binding constraints' names, ``HipYawPitch`` among them (TorsoSpace.bindings)."""
        sm = self.ps.sm
        room = min(sm.hyp_upper - ev.hyp, ev.hyp - sm.hyp_lower)
        return sm.space.bindings(ev, at_least_one, ((room, "LHipYawPitch"),))

    def sampling_stance(self, ps: StancePostures, ev: StanceEvaluation) -> tuple:
        """The free-feet stance of ``ev``'s torso yaw and h, whose joint-space samples
        (``stance_feasibility``) seed restarts: (its TorsoSpace, its Stance)."""
        return ps.sm.space, ps.free_stance(ev.psi, ev.hyp)

    # ------------------------------------------------------------------ first-order model

    def linearise(self, ps: StancePostures, ev: StanceEvaluation,
                  nominal_jacobian: Optional[np.ndarray] = None) -> Linearisation:
        """COM, constraints and their gradients in p at a posture (module doc; a stretched
        leg's COM response is the model's nominal one, set on the StanceModel)."""
        sm, p = ps.sm, ev.p
        jc, jg, stretched, shares, (dg_h, dm_h) = linearise_legs(sm.leg_gradients, ev.frames, p, ev.legs,
                                                                 1.0 / sm.mass, sm.nominal_jacobian, sm.axes)
        g0 = list(limits(ps, ev))
        s = self.surface.sensitivity_at(ev)
        s_psi, s_h = s[:3], s[3:]
        # ∂/∂ψ: leg i sees a torso shift t_i = e_z × (A_i − p); the COM turns about p
        c = ev.com
        dc_psi = [-(c[1] - p[1]), c[0] - p[0], 0.0]
        for i, ankle in enumerate(ps.ankles):
            t = (-(ankle[1] - p[1]), ankle[0] - p[0], 0.0)
            for k, row in enumerate(shares[i]):
                dc_psi[k] += row[0] * t[0] + row[1] * t[1]
        # ∂/∂h: the legs' in closed form (their frames turning with h), the pelvis bodies'
        # moment e + a·cos h + b·sin h turned into W, and h's own limits
        _, pa, pb = sm.pelvis_terms
        ch, sh = math.cos(ev.hyp), math.sin(ev.hyp)
        d0, d1, d2 = (-sh * pa[k] + ch * pb[k] for k in range(3))
        r = yaw_turned(ps.r0, math.cos(ev.psi), math.sin(ev.psi))
        dc_h = [(r[3 * k] * d0 + r[3 * k + 1] * d1 + r[3 * k + 2] * d2 + dm_h[k]) / sm.mass for k in range(3)]
        jacobian = [[row[k] + a * s_psi[k] + b * s_h[k] for k in range(3)] for row, a, b in zip(jc, dc_psi, dc_h)]
        gradients = [_completed_row(ps, p, s, i, jg[i], dg_h[i]) for i in range(22)] + [
            _completed_row(ps, p, s, i, (0.0, 0.0, 0.0), 1.0 if i == 22 else -1.0) for i in (22, 23)]
        return Linearisation(c, jacobian, g0, gradients, stretched)

    # ------------------------------------------------------------------ back into the feasible set

    def newton_step(self, ps: StancePostures, ev: StanceEvaluation,
                    gradients: Optional[list[list[float]]] = None) -> Optional[StanceEvaluation]:
        """One least-norm step from ``ev`` onto g = −margin for its violated or binding
        constraints along ``gradients`` (None: taken here), TorsoSpace's step; None where undefined."""
        g = limits(ps, ev)
        picked = constraints_to_restore(g, _MARGINS)
        rows = self._rows(ps, ev, picked) if gradients is None else [gradients[i] for i in picked]
        step = least_norm_step(g, _MARGINS, picked, rows)
        if step is None:
            return None
        p = ev.p
        return self.evaluate(ps, (p[0] - step[0], p[1] - step[1], p[2] - step[2]), near=ev)

    def _rows(self, ps: StancePostures, ev: StanceEvaluation, picked: list[int]) -> list[list[float]]:
        """The gradients in p of the ``picked`` constraints alone (:meth:`linearise`'s rows,
        without the COM's and the other leg's): a step back into the feasible set needs no more."""
        sm, p = ps.sm, ev.p
        s = self.surface.sensitivity_at(ev)
        legs = {}
        for leg in {_leg_of(i) for i in picked if i < 22}:
            up, lo, normal, _, _, (h_up, h_lo, _) = sm.leg_gradients[leg](ev.frames[leg], p, ev.legs[leg], False,
                                                                         sm.axes[leg])
            legs[leg] = (up + lo, h_up + h_lo, normal)
        rows = []
        for i in picked:
            if i >= 22:  # h's own limits
                base, by_h = (0.0, 0.0, 0.0), 1.0 if i == 22 else -1.0
            else:
                limit_rows, h_rows, normal = legs[_leg_of(i)]
                k = 5 * (i // 10) + i % 5  # the leg's upper limits, then its lower ones
                base, by_h = (normal, 0.0) if i >= 20 else (limit_rows[k], h_rows[k])
            rows.append(_completed_row(ps, p, s, i, base, by_h))
        return rows

    def correct(self, ps: StancePostures, ev: StanceEvaluation, gradients: list[list[float]],
                steps: int = 5) -> Optional[StanceEvaluation]:
        """A posture just outside the feasible set brought back in (``feasible_set.correct_point``)."""
        return correct_point(self, ps, ev, gradients, steps)

    def project(self, ev: StanceEvaluation, steps: int = 8) -> Optional[StanceEvaluation]:
        """Newton steps with the gradients taken afresh at every step; None if that fails."""
        return project_point(self, self.ps, ev, steps)

    def retract(self, ps: StancePostures, anchor: StanceEvaluation, p: Sequence[float],
                tolerance: float = 1e-9) -> StanceEvaluation:
        """p if feasible, else the last feasible point on the segment from the feasible
        ``anchor`` to p (bisection to ``tolerance``, m)."""
        return retract(self, ps, anchor, p, tolerance)
