"""Planted feet: the torso yaw and ``HipYawPitch`` that hold both feet's yaws, for a torso position.

In planted mode each foot's yaw about W's z is fixed. With ``HipYawPitch`` h = 0 that is
impossible in general once the torso pitches (``stance_modes``' doc), so the torso yaw ψ
and h are the two extra unknowns, fixed by the two yaw conditions. For a torso position p
they have a solution (ψ(p), h(p)) near the nominal one, and the planted postures form a
3-D surface parametrised by p, like the paper's postures: the solver iterates on p only
(eq. 8, Broyden, the constrained search), and every posture it looks at is completed here.

The completion is Newton's method on the closed-form yaw conditions (f_L, f_R) = 0
(``yaw_conditions``) with their exact 2×2 Jacobian in (ψ, h), started from the first-order
prediction ∂(ψ, h)/∂p = −J_q⁻¹·J_p (implicit differentiation at the last completed
posture): usually one or two steps.
"""
from __future__ import annotations

import math
from typing import Callable, Optional, Sequence

from ..numerics.array_ops import SCALAR
from .stance_postures import StanceEvaluation, StancePostures, wrap
from .yaw_conditions import foot_terms, sensitivity, yaw_conditions

YAW_TOLERANCE = 1e-7  #: rad: a planted foot's yaw in every returned posture (10 nm at the toe)
_CONDITION_TOLERANCE = 1e-12  #: m: |f| (≈ 5e-12 rad of yaw) at which the completion stops
#: m: |f| from which one more Newton step is taken unchecked (quadratic convergence leaves
#: ~|f|²/|k| ≈ 1e-9 m, 1e-8 rad); :meth:`PostureSurface.at` checks the yaws of the posture itself
LAST_STEP = 2e-5
_ITERATIONS = 8


class PostureSurface:
    """The postures of one stance as a function of the torso position p alone."""

    def __init__(self, ps: StancePostures, terms: Optional[tuple] = None) -> None:
        self.ps = ps
        #: what the yaw conditions need of the stance (``foot_terms``; ``terms``: worked out before)
        self.terms = foot_terms(ps.sm, ps.r0, ps.ankles, ps.yaw_targets, SCALAR) if terms is None else terms
        #: ∂(ψ, h)/∂p at the last completed posture, row-major (2 × 3; a warm-started solve
        #: of the same stance takes it over)
        self.sensitivity: tuple = (0.0,) * 6
        #: called before each posture is looked at (a deadline-free solve's checkpoint, see
        #: ComIkSolver.solve); None: not at all
        self.checkpoint: Optional[Callable[[], None]] = None

    def conditions(self, p: Sequence[float], psi: float, h: float) -> tuple:
        """(f_L, f_R) (m) and their derivatives in (p, ψ, h) (``yaw_conditions``)."""
        return yaw_conditions(SCALAR, self.ps.r0, self.terms, p[0], p[1], p[2], psi, h)

    def sensitivity_at(self, ev: StanceEvaluation) -> tuple:
        """∂(ψ, h)/∂p at the completed posture ``ev`` (implicit differentiation of its yaw conditions)."""
        (_, _), (gl, gr) = self.conditions(ev.p, ev.psi, ev.hyp)
        det = gl[3] * gr[4] - gl[4] * gr[3]
        return sensitivity((gr[4] / det, -gl[4] / det, -gr[3] / det, gl[3] / det), gl, gr)

    def _solve(self, p: Sequence[float], psi: float, h: float, trust: bool = False) -> Optional[tuple[float, float]]:
        """Newton's method on (f_L, f_R) = 0 from (ψ, h); on success ∂(ψ, h)/∂p is kept.
        ``trust``: the last step, from |f| ≤ ``LAST_STEP``, is not checked here."""
        previous = math.inf
        for _ in range(_ITERATIONS):
            (fl, fr), (gl, gr) = self.conditions(p, psi, h)
            size = max(abs(fl), abs(fr))
            a, b, c, d = gl[3], gl[4], gr[3], gr[4]
            det = a * d - b * c
            if abs(det) < 1e-12 or not size <= previous or abs(h) > 3.0:
                return None  # singular, diverging (or NaN), or far beyond any joint range
            i00, i01, i10, i11 = d / det, -b / det, -c / det, a / det
            done = size <= _CONDITION_TOLERANCE
            if done or (trust and size <= LAST_STEP):
                self.sensitivity = sensitivity((i00, i01, i10, i11), gl, gr)
                if done:
                    return psi, h
                return psi - (i00 * fl + i01 * fr), h - (i10 * fl + i11 * fr)
            previous = size
            psi -= i00 * fl + i01 * fr
            h -= i10 * fl + i11 * fr
        return None

    def complete(self, p: Sequence[float], psi: float, h: float, near: Optional[Sequence[float]] = None,
                 trust: bool = False) -> Optional[tuple[float, float]]:
        """(ψ, h) holding both yaws at p, from (ψ, h) at the torso position ``near``
        (first-order prediction) or at p itself; None if Newton's method fails. ``trust``:
        see :meth:`_solve`."""
        if near is not None:
            s = self.sensitivity
            dx, dy, dz = p[0] - near[0], p[1] - near[1], p[2] - near[2]
            psi += s[0] * dx + s[1] * dy + s[2] * dz
            h += s[3] * dx + s[4] * dy + s[5] * dz
        return self._solve(p, psi, h, trust)

    def at(self, p: Sequence[float], near: Optional[StanceEvaluation] = None,
           guess: Optional[tuple[float, float]] = None) -> StanceEvaluation:
        """The posture at torso position p, completed from the posture ``near``, or from the
        ``guess`` (ψ, h). A completion that fails is an infeasible posture (violation +∞,
        binding "feet yaw")."""
        if self.checkpoint is not None:
            self.checkpoint()
        ps = self.ps
        start = (near.psi, near.hyp) if near is not None else (guess or (ps.yaw_guess, 0.0))
        tl, tr = ps.yaw_targets
        for trust in (True, False):  # an unchecked last step, then (rarely) checked ones
            solved = self.complete(p, *start, near.u if near is not None else None, trust)
            if solved is None:
                break
            ev = ps.evaluate((p[0], p[1], p[2], solved[0], solved[1]))
            if abs(wrap(ev.yaw[0] - tl)) <= YAW_TOLERANCE and abs(wrap(ev.yaw[1] - tr)) <= YAW_TOLERANCE:
                return ev
            if ev.legs[0].reach_excess > 0.0 or ev.legs[1].reach_excess > 0.0:
                return ev  # a leg out of reach: infeasible by its reach, the yaws of no account
        ev = ps.evaluate((p[0], p[1], p[2], start[0], start[1]))
        ev.violation, ev.binding = math.inf, "feet yaw"
        return ev
