"""Where the closest feasible posture can be a local optimum, and where to search again.

The feasible set of torso positions is not convex: the knee's upper limit keeps the hip
out of a ball about each ankle, and near full stretch the hip- and ankle-pitch limits
curve sharply onto the reach sphere, leaving thin horns with corners at their tips. A
target far outside sees the COM objective as nearly linear, and a linear objective over
such a set has one local optimum per corner that sticks out in its direction; a descent
stops at the first it meets. Those are the cases that need a second start, and the start
comes from the postures sampled over both legs' joint spaces (``stance_feasibility``):
the feasible sample whose COM comes closest. A target far outside (more than
``com_ik_solver.FAR_OUTSIDE`` from where eq. 8 meets the boundary) starts the constrained
search there straight away; a nearer one starts where eq. 8 met the boundary and is
restarted from the sample only if that search stalls above tolerance and the sample is
closer. A start on a limit can itself be such a corner: where the closest sample sits
on one, the closest sample on none is searched from too (if its COM is within
``SECOND_START_MARGIN`` of the first answer), and the closer answer kept — over 900 far
targets that brought the answers within 1 mm of the thorough multi-start search the
solver used before from 98.8 % of targets to 99.4 % (99.4 % to 99.8 % once the
pull-back after a constrained step ended with a fresh Newton step); it costs some 8 % of
the median unreachable solve, p95 28× → 33–39× a reachable one. Either way the choice
depends on the request alone, not on any warm start.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional

import numpy as np

from ..stances.feasible_set import Evaluation, Stance, TorsoSpace
from ..verdicts.stance_feasibility import sample_postures

_EXACT = 4  #: best-ranked samples whose COM is worked out exactly
#: m: a second start on no limit is tried if its COM is no farther than this beyond the
#: first search's answer (over 800 far targets 8 of the 10 second starts that helped were)
SECOND_START_MARGIN = 0.005


class Starts(NamedTuple):
    """Where the constrained search starts for a far target (see the module doc)."""

    best: Optional[Evaluation]  #: the sample whose COM is closest
    free: Optional[Evaluation]  #: where ``best`` sits on a limit, the closest sample on none
    free_error: float  #: its COM error (m)


def restart_point(space: TorsoSpace, stance: Stance, error: float, at: Evaluation) -> Optional[Evaluation]:
    """The feasible sampled torso position whose COM is closest to the target, if closer
    than ``error`` (m), evaluated; else None. ``at``: the posture the search holds."""
    return starts(space, stance, error, at).best


def starts(space: TorsoSpace, stance: Stance, error: float, at: Evaluation) -> Starts:
    """The closest sample (if closer than ``error``, m) and, where it sits on a limit, the
    closest one on none. The COM is nearly p + R·(fixed moment)/M plus the legs' share:
    the samples are ranked by that, and the few best evaluated exactly. The samples are
    those of the free-feet stance of the posture ``at`` holds (``space.sampling_stance``:
    for planted feet its torso yaw and h), each then evaluated in ``space``."""
    sampled_space, sampled = space.sampling_stance(stance, at)
    samples = sample_postures(sampled_space, sampled)
    p = samples.p[samples.interior]
    if not len(p):
        return Starts(None, None, math.inf)
    rough = p + np.array(sampled.com_offset) - np.array(sampled.target)
    found = []
    for i in np.argsort(np.einsum("ij,ij->i", rough, rough))[:_EXACT].tolist():
        ev = space.evaluate(stance, tuple(p[i].tolist()), near=at)
        e = math.dist(space.com(stance, ev), stance.target)
        if ev.feasible and e < error:
            found.append((e, i, ev))
    if not found:
        return Starts(None, None, math.inf)
    found.sort()
    best = found[0][2]
    if space.bindings(best):
        for e, _, ev in found[1:]:
            if not space.bindings(ev):
                return Starts(best, ev, e)
    return Starts(best, None, math.inf)
