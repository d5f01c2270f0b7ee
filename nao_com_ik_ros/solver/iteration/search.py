"""The search of every stance, from a feasible posture to the closest one (section 4, generalised).

One run (``outer_iteration.Run``) on a space of postures over the torso position p — free
feet's ``TorsoSpace`` or planted feet's ``PlantedSpace``, the same methods:

1. eq. 8 with Broyden's correction while every step stays feasible and the error falls;
2. where eq. 8 met the boundary near the target, the paper's clamp: its step cut back
   onto the feasible set, and eq. 8 on from there;
3. where a limit still binds, the constrained search (``constrained_search``) to the
   feasible posture whose COM is closest. The feasible set is not convex (``restarts``): a
   target far outside (more than :data:`FAR_OUTSIDE` from where eq. 8 met the boundary)
   starts from the sampled posture whose COM is closest, and from the closest on no limit
   too where that one sits on a limit; a nearer one starts where eq. 8 stopped and is
   searched again from the closest sample should it stall above tolerance.
"""
from __future__ import annotations

from .constrained_search import constrained_descent
from .outer_iteration import Outcome, Run
from .restarts import SECOND_START_MARGIN, restart_point, starts

#: m: a COM error this large where eq. 8 meets the boundary means a target far outside
FAR_OUTSIDE = 0.05
_IMPROVEMENT = 1e-6  # m: a restart must beat the first optimum by this much to count


def search(run: Run, ev) -> None:
    """The module doc's search from the feasible posture ``ev``; the answer is ``run.best``
    (``run.stalled`` at a constrained optimum above tolerance)."""
    space, stance = run.space, run.stance
    outcome = run.free_descent(ev)
    if outcome is Outcome.BOUNDARY and run.best_error <= FAR_OUTSIDE and run.blocked is not None:
        clamped = space.retract(stance, run.best, run.blocked, tolerance=1e-7)
        if clamped is not run.best:
            outcome = run.free_descent(clamped)
    if outcome is not Outcome.BOUNDARY:
        return
    if run.best_error > FAR_OUTSIDE:
        seeds = starts(space, stance, run.best_error, run.best)
        constrained_descent(run, run.best if seeds.best is None else seeds.best)
        if seeds.free is not None and seeds.free_error < run.best_error + SECOND_START_MARGIN \
                and run.best_error > run.tolerance:
            _again(run, seeds.free)  # the first start's limit may be a corner
    elif constrained_descent(run, run.best) is Outcome.STALLED:
        # the optimum found may be a local one: again from the closest sampled posture
        seed = restart_point(space, stance, run.best_error - _IMPROVEMENT, run.best)
        if seed is not None:
            _again(run, seed)


def _again(run: Run, seed) -> None:
    """The constrained search once more, from ``seed``; the verdict is its. With the budget
    used up first there is none: the answer is the best so far (``max_iterations``)."""
    if run.out_of_budget():
        run.stalled = False
        return
    run.stalled = constrained_descent(run, seed) is Outcome.STALLED
