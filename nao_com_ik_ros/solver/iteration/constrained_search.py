"""The closest feasible COM when limits bind: a trust-region active-set search on the torso.

Unknown: the torso position p (three numbers); objective: ‖X_c(p) − X_tc‖; constraints:
the space's: the 22 of ``feasible_set`` (joint limits and leg reach), and for planted feet
h's two limits (``planted_space``). X_c is nearly affine in p and the
constraints are smooth (their pitch ones written to stay so at full stretch), so each
pass linearises both at the current feasible point (in closed form, ``leg_derivatives``) and takes
the step of ``active_set`` — section 2's LM step with the limits linearised instead of
clamped afterwards — within a trust radius:

    δ = argmin ‖r + J·δ‖² + κ·(u·δ)²  s.t.  g + G·δ ≤ −margin, ‖δ‖ ≤ radius   (1), limits linearised
    p ← p + δ, pulled back onto g ≤ 0 along G where the boundary curves   (2), the clamp

κ·(u·δ)² is what the boundary's curvature costs along u, the last step's direction: the
binding limits' second-order remainders there, g_j(p + δ) − (g_j + G_j·δ) = ½·δᵀ∇²g_j·δ,
weighted by their multipliers μ_j (κ = Σ μ_j·2·remainder_j/‖δ‖²), the Lagrangian's term
that Gauss–Newton leaves out. Without it a step along a curved boundary promises more than
the boundary gives, and the search crawls in steps it then has to take back.

A step is kept only if it lowers the error (the paper's rule); the radius doubles after
a full step the model predicted well, halves after one it did not, and shrinks after a
step that had to be undone. Near a constrained optimum this is Newton's method on the
active constraints. It stops when the model sees no more gain (a KKT point), when the
error reaches the tolerance (a reachable target whose path touched a limit), or when the
budget is used up.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .active_set import Curvature, constrained_step
from ..stances.feasible_set import Evaluation, Linearisation, Vector
from .outer_iteration import Outcome, Run
from .torso_update import torso_shift

STEP_TOLERANCE = 1e-7  #: m: a requested step shorter than this means a constrained optimum
GAIN_TOLERANCE = 1e-4  #: m: steps gaining less than this (from the best) end the search
TRUST_RADIUS = 0.01  #: m, the longest first step; doubled after a full step the model predicted well
MAX_TRUST_RADIUS = 0.2  #: m, about the size of the feasible set
CRAWL_GAIN = 2e-4  #: m: kept steps gaining less than this over _CRAWL_PASSES of them end the search
_CRAWL_PASSES = 4
_NEAR = 0.02  #: m: closer than this, a stalled search also tries eq. 8's own step
MIN_TRUST_RADIUS = 1e-4  #: m: a step that must be shorter than this to help ends the search
_REACHED = 1e-3  #: m: a trial farther out of reach tells nothing of the limits' curvature (its angles are clipped)
_inverses: dict[tuple[float, ...], np.ndarray] = {}  #: (∂X_c/∂p) of each nominal H seen


def constrained_descent(run: Run, ev: Evaluation) -> Outcome:
    """From the feasible ``ev`` to a feasible point of least COM error (locally)."""
    space, stance = run.space, run.stance
    target = stance.target
    run.free = run.secants = False  # secants along a boundary describe the boundary, not the COM
    if ev is not run.best:
        run.record(ev)  # a fresh start counts as a pass
    norm = math.dist(space.com(stance, ev), stance.target)
    radius, lin, rescued, curvature = TRUST_RADIUS, None, False, None
    recent = [math.inf] * _CRAWL_PASSES  # the error some kept steps ago
    nominal_jacobian = _inverses.get(run.nominal_h)
    if nominal_jacobian is None:  # the solver's own H, one per solver: worked out once
        if len(_inverses) > 16:
            _inverses.clear()
        nominal_jacobian = _inverses[run.nominal_h] = np.linalg.inv(np.reshape(run.nominal_h, (3, 3)))
    while not run.out_of_budget():
        trial = None
        if radius >= MIN_TRUST_RADIUS:
            if lin is None:
                lin = space.linearise(stance, ev, nominal_jacobian)
            # far from tolerance, a step the model gives less than GAIN_TOLERANCE is not tried
            worth = GAIN_TOLERANCE if norm - GAIN_TOLERANCE > run.tolerance else 0.0
            trial, length, predicted, curvature = _step(run, ev, lin, target, radius, worth, curvature)
            if trial is None:
                radius = 0.25 * length if length > 0.0 else 0.0
                continue
        elif norm < _NEAR and not rescued:
            # Close to the target a leg may be nearly straight, where the COM moves like the
            # square root of the torso's distance from full stretch and no linearisation
            # holds: try eq. 8's own step, cut back onto the feasible set, once.
            trial, rescued = _eq8_retracted(run, ev), True
            length = radius = TRUST_RADIUS
            predicted = math.inf
        if trial is None:
            break
        _, _, trial_norm = run.record(trial)
        if trial_norm < norm:
            gain, ev, norm, lin = norm - trial_norm, trial, trial_norm, None
            if norm <= run.tolerance:
                return Outcome.CONVERGED
            recent = recent[1:] + [norm + gain]
            if predicted < GAIN_TOLERANCE or (gain < GAIN_TOLERANCE and length < 10.0 * MIN_TRUST_RADIUS) \
                    or recent[0] - norm < CRAWL_GAIN:  # a crawl along a curved edge: near its end
                radius = 0.0  # too little to gain here: an optimum, up to the rescue above
            elif gain < 0.1 * predicted:  # the model promised much more: trust it less
                radius = 0.5 * length
            elif length >= 0.99 * radius:
                radius = min(2.0 * radius, MAX_TRUST_RADIUS)
            continue
        # a step that made things worse: a shorter one, unless even this one promised little
        radius = 0.0 if predicted < GAIN_TOLERANCE else 0.5 * length
    else:
        return Outcome.BUDGET
    run.stalled = True
    return Outcome.STALLED


def _step(run: Run, ev: Evaluation, lin: Linearisation, target: Vector, radius: float, worth: float,
          curvature: Curvature) -> tuple[Optional[Evaluation], float, float, Curvature]:
    """The active-set step within ``radius`` (m), pulled back onto the feasible set: (the
    feasible trial or None, the step's length in m (0 at a KKT point, or where the model's
    own optimum lies inside the radius and gains less than ``worth``, m), the COM error gain
    the linear model predicts for it (m), and the curvature estimate of (1) for the next
    step: learnt from this one's trial where it says more than ``curvature``)."""
    space, stance = run.space, run.stance
    (c0, c1, c2), (t0, t1, t2) = lin.com, target
    r0, r1, r2 = c0 - t0, c1 - t1, c2 - t2
    delta, working = constrained_step(lin.jacobian, (r0, r1, r2), lin.values, lin.gradients, radius,
                                      space.search_margins, curvature)
    length = math.sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2])
    if not length >= STEP_TOLERANCE:  # also NaN: a KKT point, nothing left to gain
        return None, 0.0, 0.0, curvature
    j0, j1, j2 = lin.jacobian
    d0, d1, d2 = delta
    m0 = r0 + j0[0] * d0 + j0[1] * d1 + j0[2] * d2
    m1 = r1 + j1[0] * d0 + j1[1] * d1 + j1[2] * d2
    m2 = r2 + j2[0] * d0 + j2[1] * d1 + j2[2] * d2
    predicted = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2) - math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    if predicted < worth and length < 0.99 * radius:  # the model's optimum, and nothing to gain
        return None, 0.0, predicted, curvature
    p = ev.p
    trial = space.evaluate(stance, (p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]))
    left, right = trial.legs
    if working and trial.violation != math.inf and max(left.reach_excess, right.reach_excess) <= _REACHED:
        curvature = _curvature(space.values(trial), lin, delta, length, working) or curvature
    if trial.feasible:
        return trial, length, predicted, curvature
    corrected = space.correct(stance, trial, lin.gradients, steps=3)
    if corrected is None:
        # where the normals are nearly parallel Newton cannot settle: the step's feasible part
        corrected = space.retract(stance, ev, trial.p, tolerance=1e-2 * length)
        if corrected is ev:  # no feasible part at all: only a much shorter step may fit
            return None, 0.4 * length, predicted, curvature
    return corrected, length, predicted, curvature


def _curvature(g: list[float], lin: Linearisation, delta: list[float], length: float,
               working: list[tuple[int, float]]) -> Curvature:
    """κ and u of the module doc from the constraints ``g`` at p + δ (m of step ``length``)
    and the working set's (index, μ) pairs; None where the boundary does not curve inwards."""
    d0, d1, d2 = delta
    kappa = 0.0
    for j, mu in working:
        if mu > 0.0:
            row = lin.gradients[j]
            kappa += mu * 2.0 * (g[j] - (lin.values[j] + row[0] * d0 + row[1] * d1 + row[2] * d2))
    if not kappa > 0.0:
        return None
    return kappa / (length * length), (d0 / length, d1 / length, d2 / length)


def _eq8_retracted(run: Run, ev: Evaluation) -> Evaluation | None:
    """The torso shifted by eq. 8 (with the model's H) from ``ev``, or the last feasible
    point on the way there; None if that is ``ev`` itself."""
    com = run.space.com(run.stance, ev)
    shift = torso_shift(run.nominal_h, tuple(t - c for t, c in zip(run.stance.target, com)))
    trial = run.space.retract(run.stance, ev, tuple(p + s for p, s in zip(ev.p, shift)))
    return None if trial is ev else trial
