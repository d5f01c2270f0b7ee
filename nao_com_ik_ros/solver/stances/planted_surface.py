"""Planted feet: the torso yaw and ``HipYawPitch`` that hold both feet's yaws, for a torso position.

In planted mode each foot's yaw about W's z is fixed. With ``HipYawPitch`` h = 0 that is
impossible in general once the torso pitches (``stance_modes``' doc), so the torso yaw ψ
and h are the two extra unknowns, fixed by the two yaw conditions

    yaw_L(p, ψ, h) = yaw_L*,   yaw_R(p, ψ, h) = yaw_R*.

For a torso position p they have a solution (ψ(p), h(p)) near the nominal one, and the
planted postures form a 3-D surface parametrised by p, like the paper's postures: the
solver iterates on p only (eq. 8, Broyden, the constrained search), and every posture
it looks at is completed here. The yaws depend on (ψ, h) almost linearly (∂yaw/∂ψ ≈ 1,
∂yaw/∂h ≈ ∓0.72 on NAO, whose HipYawPitch axes are tilted 45°), so the completion is a
chord Newton iteration on the yaws alone (``StancePostures.yaws``: hip roll and the sole's
total pitch, not the whole leg), started from a first-order prediction from the nearest
posture already completed: usually two or three yaw evaluations, each a fraction of a
leg solution. The chord Jacobian and the prediction's sensitivity ∂(ψ, h)/∂p are the
yaws' exact derivatives at the solve's start (``StancePostures.yaw_jacobian``, one pass),
the sensitivity then refined by a secant after every completion.
"""
from __future__ import annotations

import math
from typing import Callable, Optional, Sequence

from .stance_postures import StanceEvaluation, StancePostures, wrap

YAW_TOLERANCE = 1e-7  #: rad: a planted foot's yaw in every returned posture (10 nm at the toe)
_ITERATIONS = 8


class PostureSurface:
    """The postures of one stance as a function of the torso position p alone."""

    def __init__(self, ps: StancePostures) -> None:
        self.ps = ps
        self.planted = ps.planted
        # chord Jacobian inverse (∂yaw/∂(ψ, h))⁻¹ and sensitivity ∂(ψ, h)/∂p, row-major
        self._jq_inv = (0.5, 0.5, -0.7, 0.7)
        self._s = (0.0,) * 6
        self._rate = 0.01  # observed contraction of the chord iteration (error after / before a step)
        #: called before each posture is looked at (a deadline-free solve's checkpoint, see
        #: ComIkSolver.solve); None: not at all
        self.checkpoint: Optional[Callable[[], None]] = None

    @property
    def chord(self) -> tuple:
        """The chord Jacobian inverse and ∂(ψ, h)/∂p (carried to a warm-started solve)."""
        return self._jq_inv, self._s

    @chord.setter
    def chord(self, value: tuple) -> None:
        self._jq_inv, self._s = value

    def calibrate(self, p: Sequence[float], psi: float, h: float) -> tuple[float, float]:
        """The chord Jacobian ∂yaw/∂(ψ, h) and ∂(ψ, h)/∂p at (p, ψ, h), exactly, from one
        pass over the feet's yaws (``StancePostures.yaw_jacobian``); returns (ψ, h)
        corrected by one chord step."""
        ps = self.ps
        (y0l, y0r), (gl, gr) = ps.yaw_jacobian((p[0], p[1], p[2], psi, h))
        a, b, c, d = gl[3], gl[4], gr[3], gr[4]  # ∂yaw_L/∂ψ, ∂yaw_L/∂h, ∂yaw_R/∂ψ, ∂yaw_R/∂h
        det = a * d - b * c
        if abs(det) > 1e-9:
            i00, i01, i10, i11 = d / det, -b / det, -c / det, a / det
            self._jq_inv = (i00, i01, i10, i11)
            # ∂(ψ, h)/∂p = −Jq⁻¹·Jp
            self._s = tuple(-(i00 * gl[k] + i01 * gr[k]) for k in range(3)) + tuple(
                -(i10 * gl[k] + i11 * gr[k]) for k in range(3))
        i00, i01, i10, i11 = self._jq_inv
        tl, tr = ps.yaw_targets
        el, er = wrap(y0l - tl), wrap(y0r - tr)
        return psi - (i00 * el + i01 * er), h - (i10 * el + i11 * er)

    def complete(self, p: Sequence[float], psi: float, h: float,
                 near: Optional[Sequence[float]] = None) -> Optional[tuple[float, float]]:
        """(ψ, h) that should hold both yaws at p, from (ψ, h) at the torso position ``near``
        (first-order prediction) or at p itself; None if the iteration diverges. The last
        chord step is not checked here: :meth:`at` checks the yaws of the posture itself."""
        ps = self.ps
        s = self._s
        if near is not None:
            dx, dy, dz = p[0] - near[0], p[1] - near[1], p[2] - near[2]
            psi += s[0] * dx + s[1] * dy + s[2] * dz
            h += s[3] * dx + s[4] * dy + s[5] * dz
        i00, i01, i10, i11 = self._jq_inv
        tl, tr = ps.yaw_targets
        px, py, pz = p[0], p[1], p[2]
        previous = math.inf
        for _ in range(_ITERATIONS):
            yl, yr = ps.yaws((px, py, pz, psi, h))
            el, er = wrap(yl - tl), wrap(yr - tr)
            size = max(abs(el), abs(er))
            if size <= YAW_TOLERANCE:
                return psi, h
            psi -= i00 * el + i01 * er
            h -= i10 * el + i11 * er
            if not (abs(h) < 3.0 and math.isfinite(psi)) or size > previous:
                return None
            if previous != math.inf:
                self._rate = max(1e-4, min(0.5, 0.5 * self._rate + 0.5 * size / previous))
            if 2.0 * self._rate * size <= YAW_TOLERANCE:
                return psi, h  # the chord step should leave the yaws within tolerance: at() checks
            previous = size
        return None

    def _secant(self, a: StanceEvaluation, b: StanceEvaluation) -> None:
        """Broyden's update of ∂(ψ, h)/∂p from two completed postures: the prediction then
        follows the iteration's own direction to second order."""
        dp = (b.u[0] - a.u[0], b.u[1] - a.u[1], b.u[2] - a.u[2])
        norm2 = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]
        if norm2 < 1e-12:
            return
        s = self._s
        rpsi = (b.psi - a.psi) - (s[0] * dp[0] + s[1] * dp[1] + s[2] * dp[2])
        rh = (b.hyp - a.hyp) - (s[3] * dp[0] + s[4] * dp[1] + s[5] * dp[2])
        self._s = (s[0] + rpsi * dp[0] / norm2, s[1] + rpsi * dp[1] / norm2, s[2] + rpsi * dp[2] / norm2,
                   s[3] + rh * dp[0] / norm2, s[4] + rh * dp[1] / norm2, s[5] + rh * dp[2] / norm2)

    def at(self, p: Sequence[float], near: Optional[StanceEvaluation] = None,
           guess: Optional[tuple[float, float]] = None) -> StanceEvaluation:
        """The posture at torso position p (planted: completed from the posture ``near``, or
        from the ``guess`` (ψ, h)). A completion that fails is an infeasible posture
        (violation +∞, binding "feet yaw")."""
        if self.checkpoint is not None:
            self.checkpoint()
        ps = self.ps
        if not self.planted:
            return ps.evaluate((p[0], p[1], p[2]))
        if near is not None:
            solved = self.complete(p, near.psi, near.hyp, near.u)
        else:
            solved = self.complete(p, *(guess if guess is not None else (ps.fixed_yaw, ps.fixed_hyp)))
        if solved is not None:
            i00, i01, i10, i11 = self._jq_inv
            tl, tr = ps.yaw_targets
            for _ in range(4):
                ev = ps.evaluate((p[0], p[1], p[2], solved[0], solved[1]))
                el, er = wrap(ev.yaw[0] - tl), wrap(ev.yaw[1] - tr)
                if abs(el) <= YAW_TOLERANCE and abs(er) <= YAW_TOLERANCE:
                    if near is not None:
                        self._secant(near, ev)
                    return ev
                solved = (solved[0] - (i00 * el + i01 * er), solved[1] - (i10 * el + i11 * er))
        fallback = (near.psi, near.hyp) if near is not None else (guess or (ps.fixed_yaw, ps.fixed_hyp))
        ev = ps.evaluate((p[0], p[1], p[2], fallback[0], fallback[1]))
        ev.violation, ev.binding = math.inf, "feet yaw"
        return ev
