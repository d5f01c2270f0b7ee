"""The paper's outer iteration (section 4): shift the torso by the COM error, re-solve the legs.

One pass at torso position p: both legs in closed form (eq. 9–14), the whole-body COM
X_c, then the shift of eq. 8 corrected by Broyden's estimate H ≈ (∂X_c/∂p)⁻¹
(``torso_update``):

    p ← p + H·(X_tc − X_c)                                      (8)

:class:`Run` holds one solve's iteration state — passes, the best posture so far, the
COM after each pass, the budget — and :meth:`Run.free_descent` iterates eq. 8 while every
step stays in the feasible set and the error keeps falling. Where a step would leave the
set the constrained search (``constrained_search``) takes over; ``search`` strings them
together for every stance.
"""
from __future__ import annotations

import enum
import math
import time
from typing import Callable, Optional

from ..numerics.array_ops import SCALAR
from ..stances.feasible_set import Evaluation, Stance, TorsoSpace, Vector
from .torso_update import broyden_update, torso_shift

_MAX_INVERSE_JACOBIAN = 5.0  # largest entry of H believed (the model's is ≈ 1.3·I)


class OutOfTime(Exception):
    """A run's deadline passed in the middle of a pass (:meth:`Run.check_deadline`): the
    best posture so far stands (``max_iterations``), as when it passes between two."""


class Outcome(enum.Enum):
    """Why an iteration stopped."""

    CONVERGED = "converged"  #: COM error within tolerance
    BUDGET = "budget"  #: pass or time budget used up
    BOUNDARY = "boundary"  #: the next step would leave the feasible set, or stopped contracting
    STALLED = "stalled"  #: a constrained optimum: no feasible step lowers the error


class Run:
    """The iteration state of one solve: ``space`` and ``stance`` say what is solved (free
    feet: a TorsoSpace and its Stance; planted: a PlantedSpace and its StancePostures),
    ``budget`` passes and ``deadline`` (``time.perf_counter`` s) bound it, ``h0`` starts H.
    ``checkpoint``, if given and there is no deadline, is called between passes (see
    :meth:`ComIkSolver.solve`)."""

    def __init__(self, space: TorsoSpace, stance: Stance, tolerance: float, budget: int,
                 deadline: float, h0: tuple[float, ...], nominal_h: tuple[float, ...],
                 checkpoint: Optional[Callable[[], None]] = None) -> None:
        self.space, self.stance, self.tolerance = space, stance, tolerance
        self.budget, self.deadline = budget, deadline
        # a run with a deadline is bounded by it: pausing it would only cut it shorter
        self.checkpoint = checkpoint if deadline == math.inf else None
        self._h, self.nominal_h = h0, nominal_h
        self._secant: Optional[tuple[tuple[Vector, Vector], tuple[Vector, Vector]]] = None
        self._last: Optional[tuple[Vector, Vector]] = None  # (p, COM) of the last pass
        self.passes = 0
        self.best: Optional[Evaluation] = None
        self.best_error = math.inf
        self.best_com: Vector = (0.0, 0.0, 0.0)
        self.history: list[Vector] = []  #: COM of the posture held after each pass
        self.free = True  #: no step so far met the boundary (see ComIkResult.inverse_jacobian)
        self.stalled = False  #: ended at a constrained optimum above tolerance
        self.blocked: Optional[Vector] = None  #: the infeasible point eq. 8 last asked for
        #: passes update H (off in the constrained search: its steps follow the boundary)
        self.secants = True

    def record(self, ev: Evaluation) -> tuple[Vector, Vector, float]:
        """Count a pass at a feasible evaluation: its COM, the error X_tc − X_c and ‖·‖.
        The best posture so far, and the history, follow."""
        com = self.space.com(self.stance, ev)
        tx, ty, tz = self.stance.target
        error = (tx - com[0], ty - com[1], tz - com[2])
        norm = math.sqrt(error[0] * error[0] + error[1] * error[1] + error[2] * error[2])
        self.passes += 1
        if norm < self.best_error:
            self.best, self.best_error, self.best_com = ev, norm, com
        self.history.append(self.best_com)
        if not self.secants:
            return com, error, norm
        if self._last is not None:
            if self._secant is not None:
                self._apply_secant()
            self._secant = (self._last, (ev.p, com))  # applied when the next step needs H
        self._last = (ev.p, com)
        return com, error, norm

    @property
    def h(self) -> tuple[float, ...]:
        """H ≈ (∂X_c/∂p)⁻¹, with the Broyden update of the latest secant applied."""
        if self._secant is not None:
            self._apply_secant()
        return self._h

    def _apply_secant(self) -> None:
        ((p0, c0), (p1, c1)), self._secant = self._secant, None
        dp = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        if dp == (0.0, 0.0, 0.0):
            return
        h = broyden_update(self._h, dp, (c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]), SCALAR)
        # NAO's ∂X_c/∂p is near 0.8·I: an estimate far off came from a nearly degenerate
        # secant, so start over from the model's
        self._h = h if max(abs(v) for v in h) < _MAX_INVERSE_JACOBIAN else self.nominal_h

    def out_of_budget(self) -> bool:
        """Whether the pass or time budget is used up; if not, the checkpoint is called
        (it may pause the solve, or end it by raising)."""
        if self.passes >= self.budget or (self.deadline != math.inf and time.perf_counter() > self.deadline):
            return True
        if self.checkpoint is not None:
            self.checkpoint()
        return False

    def check_deadline(self) -> None:
        """Raise :class:`OutOfTime` once the deadline has passed and a posture is held: for a
        space whose postures take long to look at (planted feet), called at each one."""
        if self.best is not None and time.perf_counter() > self.deadline:
            raise OutOfTime

    def free_descent(self, ev: Evaluation) -> Outcome:
        """Eq. 8 with the Broyden correction from the feasible ``ev``, while every step stays
        feasible and the error keeps falling. The best posture is ``self.best``."""
        _, error, norm = self.record(ev)
        while norm > self.tolerance:
            if self.out_of_budget():
                return Outcome.BUDGET
            dx, dy, dz = torso_shift(self.h, error)
            p = ev.p
            trial = self.space.evaluate(self.stance, (p[0] + dx, p[1] + dy, p[2] + dz))
            if not trial.feasible:
                self.free = False
                self.blocked = trial.p
                return Outcome.BOUNDARY
            _, new_error, new_norm = self.record(trial)
            if new_norm >= norm:
                return Outcome.BOUNDARY  # no longer contracting: let the constrained search work
            ev, error, norm = trial, new_error, new_norm
        return Outcome.CONVERGED
