"""The closest feasible COM when limits bind: a sequential active-set search on the torso.

Unknown: the torso position p (three numbers); objective: ‖X_c(p) − X_tc‖; constraints:
the 22 of ``feasible_set`` (joint limits and leg reach). X_c is nearly affine in p and the
constraints are smooth, so each pass linearises both at the current feasible point
(three probe leg solutions) and takes the damped active-set step of ``active_set`` —
section 2's LM step with the limits linearised instead of clamped afterwards:

    δ = argmin ‖r + J·δ‖² + λ·s·‖δ‖²  s.t.  g + G·δ ≤ −margin         (1), linearised limits
    p ← p + δ, pulled back onto g ≤ 0 along G where the boundary curves     (2), the clamp

and the paper's damping rule: a step that lowers the error is kept and λ halved, one that
does not is undone and λ doubled. Near a constrained optimum this is Newton's method on
the active constraints, so it converges in a few passes; it stops when the step it asks
for is shorter than ``STEP_TOLERANCE`` (a KKT point: no feasible direction lowers the
error), when the error reaches the tolerance (a reachable target whose path touched a
limit), or when the budget is used up.
"""
from __future__ import annotations

import math

import numpy as np

from .active_set import linearised_step_one
from .feasible_set import CONSTRAINT_COUNT, LIMIT_MARGIN, REACH_MARGIN, Evaluation
from .outer_iteration import Outcome, Run

STEP_TOLERANCE = 1e-7  #: m: a requested step shorter than this means a constrained optimum
GAIN_TOLERANCE = 2e-5  #: m: steps gaining less than this (from the best) end the search
DAMPING = 1e-6  #: λ of eq. 1, relative to tr(JᵀJ)/3: the map is nearly linear, Gauss–Newton
TRUST_RADIUS = 0.02  #: m, the longest first step; doubled after a full step, halved with it
MAX_TRUST_RADIUS = 0.2  #: m, about the size of the feasible set
MIN_TRUST_RADIUS = 1e-5  #: m: a step that must be shorter than this to help ends the search
_MARGINS = [LIMIT_MARGIN * 2.0] * 20 + [REACH_MARGIN * 2.0] * 2
assert len(_MARGINS) == CONSTRAINT_COUNT


def constrained_descent(run: Run, ev: Evaluation) -> Outcome:
    """From the feasible ``ev`` to a feasible point of least COM error (locally)."""
    space, stance = run.space, run.stance
    target = np.array(stance.target)
    run.free = False  # secants along a boundary describe the boundary, not the COM
    if ev is not run.best:
        run.record(ev)  # a fresh start counts as a pass
    norm = math.dist(space.com(stance, ev), stance.target)
    radius, lin = TRUST_RADIUS, None
    while not run.out_of_budget():
        if lin is None:
            lin = space.linearise(stance, ev)
        delta = linearised_step_one(lin.jacobian, lin.com - target, lin.values, lin.gradients,
                                    radius, _MARGINS)
        length = math.sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2])
        if not length >= STEP_TOLERANCE:  # also NaN: a KKT point, nothing left to gain
            break
        p = ev.p
        trial = space.evaluate(stance, (p[0] + delta[0], p[1] + delta[1], p[2] + delta[2]))
        if not trial.feasible:
            trial = space.correct(stance, trial, lin.gradients)
        if trial is not None:
            _, _, trial_norm = run.record(trial)
            if trial_norm < norm:
                gain, ev, norm, lin = norm - trial_norm, trial, trial_norm, None
                if norm <= run.tolerance:
                    return Outcome.CONVERGED
                if gain < GAIN_TOLERANCE:
                    break
                if length >= 0.99 * radius:
                    radius = min(2.0 * radius, MAX_TRUST_RADIUS)
                continue
        # the boundary curves more than the linearisation says: a shorter step
        radius = 0.5 * length
        if radius < MIN_TRUST_RADIUS:
            break
    else:
        return Outcome.BUDGET
    run.stalled = True
    return Outcome.STALLED
