"""The iteration of a stance solve, on the surface of its postures over the torso position p.

1. The free descent: p ← p + H·(X_tc − X_c) (eq. 8), H ≈ (∂X_c/∂p)⁻¹ from the model at a
   nominal stance, refined by Broyden's update after every pass (``torso_update``), while
   the steps stay feasible and the error falls.
2. The constrained search (its model and steps in ``stance_steps``): linearise the COM
   and the constraints g(p) ≤ 0, take section 2's damped least-squares step within the
   linearised limits (a small active-set QP), pull the result back onto the limits along
   the linearised constraints (the paper's clamp, generalised), and keep it only if the
   error falls (else halve it). It ends at the tolerance (converged) or at a constrained
   optimum (unreachable: the run is ``stalled``).
"""
from __future__ import annotations

import math
import time
from typing import Callable, Optional, Sequence

import numpy as np

from ..numerics.array_ops import SCALAR
from ..stances.planted_surface import PostureSurface
from ..stances.stance_postures import StanceEvaluation
from .stance_steps import LIMIT_MARGIN, Linearisation, qp_step, restore_step
from .torso_update import broyden_update, torso_shift

STEP_TOLERANCE = 1e-7  #: a constrained step shorter than this: an optimum
GAIN_TOLERANCE = 1e-6  #: m: a kept constrained step gaining less than this ends the search
CRAWL_GAIN, _CRAWL_STEPS = 1e-4, 6  #: m over kept steps: a search gaining less has ended
DAMPING = 1e-6  #: λ of section 2's step, relative to tr(AᵀA)/3
_HALVINGS = 5
_CLAMP_STEPS = 4  #: least-norm steps back onto the linearised limits per trial step
_H_BOUND = 5.0  #: an update giving H an entry this large is not trusted


class OutOfTime(Exception):
    """A run's deadline passed in the middle of a pass: the best posture so far stands
    (``max_iterations``), as when it passes between two."""


class StanceRun:
    """Iteration state of one stance solve."""

    def __init__(self, surface: PostureSurface, tolerance: float, budget: int, deadline: float,
                 checkpoint: Optional[Callable[[], None]] = None) -> None:
        self.surface, self.ps = surface, surface.ps
        self.tolerance, self.budget, self.deadline = tolerance, budget, deadline
        # called between passes (ComIkSolver.solve); a run with a deadline is bounded by it.
        # Also at each posture looked at: a constrained step here takes up to a millisecond,
        # so there a deadline, once a posture is held, ends the run (see OutOfTime)
        if deadline == math.inf:
            self.checkpoint = surface.checkpoint = checkpoint
        else:
            self.checkpoint, surface.checkpoint = None, self._check_deadline
        self.passes = 0
        self.best: Optional[StanceEvaluation] = None
        self.best_error = math.inf
        self.history: list[float] = []
        self.stalled = False
        self.h: Optional[tuple[float, ...]] = None
        self.state: Optional[tuple] = None  #: (stance key, H, ∂(ψ, h)/∂p) for a warm start

    def _check_deadline(self) -> None:
        if self.best is not None and time.perf_counter() > self.deadline:
            raise OutOfTime

    def out_of_budget(self) -> bool:
        if self.passes >= self.budget or (self.deadline != math.inf and time.perf_counter() > self.deadline):
            return True
        if self.checkpoint is not None:
            self.checkpoint()
        return False

    def record(self, ev: StanceEvaluation) -> float:
        """Count a pass at a feasible posture; returns its COM error."""
        self.passes += 1
        error = self.ps.com_error(ev)
        if error < self.best_error:
            self.best, self.best_error = ev, error
        self.history.append(self.best_error)
        return error


def _broyden(h: tuple[float, ...], dp: Sequence[float], dc: Sequence[float]) -> tuple[float, ...]:
    """Broyden's good update of H (``torso_update``), refused where it blows H up."""
    out = broyden_update(h, dp, dc, SCALAR)
    return out if max(abs(v) for v in out) < _H_BOUND else h


def descend(run: StanceRun, ev: StanceEvaluation, h: tuple[float, ...]) -> None:
    """Eq. 8 with Broyden's correction while the steps stay feasible and the error falls;
    then the constrained search."""
    surface, ps = run.surface, run.ps
    error = run.record(ev)
    t = ps.target
    while True:
        if error <= run.tolerance:
            run.h = h
            return
        if run.out_of_budget():
            run.h = h
            return
        run.h = h  # what a warm start takes on, should the deadline pass in this pass
        c, p = ev.com, ev.p
        dp = torso_shift(h, (t[0] - c[0], t[1] - c[1], t[2] - c[2]))
        trial = surface.at((p[0] + dp[0], p[1] + dp[1], p[2] + dp[2]), near=ev)
        if not trial.feasible:
            break
        new_error = run.record(trial)
        tc = trial.com
        h = _broyden(h, dp, (tc[0] - c[0], tc[1] - c[1], tc[2] - c[2]))
        if new_error >= error:
            break
        ev, error = trial, new_error
    run.h = None  # secants along a boundary describe the boundary, not the COM
    constrained(run, run.best)

def constrained(run: StanceRun, ev: StanceEvaluation) -> None:
    """Section 2's damped steps within the linearised limits (module doc, 2)."""
    surface, ps = run.surface, run.ps
    error = ps.com_error(ev)
    target = np.array(ps.target)
    recent = [math.inf] * _CRAWL_STEPS  # the error some kept steps ago
    while not run.out_of_budget():
        if error <= run.tolerance:
            return
        lin = Linearisation(surface, ev)
        step = qp_step(lin.jc, lin.com - target, lin.g + 2 * LIMIT_MARGIN, lin.jg, DAMPING)
        if not float(np.sqrt(step @ step)) >= STEP_TOLERANCE:
            run.stalled = True
            return
        for _ in range(_HALVINGS):
            p = ev.p
            trial = surface.at((p[0] + float(step[0]), p[1] + float(step[1]), p[2] + float(step[2])), near=ev)
            for _ in range(_CLAMP_STEPS):  # the clamp: back onto the limits along the linearised constraints
                if trial is None or trial.feasible or trial.violation == math.inf:
                    break
                trial = restore_step(surface, trial, lin)
            if trial is not None and trial.feasible:
                trial_error = run.record(trial)
                if trial_error < error:
                    break
                if run.out_of_budget():
                    return
            step = 0.5 * step
        else:
            run.stalled = True
            return
        gain, ev, error = error - trial_error, trial, trial_error
        if error <= run.tolerance:
            return
        recent = recent[1:] + [error + gain]
        # a crawl along a curved edge, far from the tolerance, that no longer gains
        # CRAWL_GAIN over _CRAWL_STEPS kept steps: the end of that edge
        if gain < GAIN_TOLERANCE or (recent[0] - error < CRAWL_GAIN and error - CRAWL_GAIN > run.tolerance):
            run.stalled = True
            return
