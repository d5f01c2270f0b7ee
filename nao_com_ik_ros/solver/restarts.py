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
closer. Either way the choice depends on the request alone, not on any warm start.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .feasible_set import Evaluation, Stance, TorsoSpace
from .stance_feasibility import sample_postures

_EXACT = 4  #: best-ranked samples whose COM is worked out exactly


def restart_point(space: TorsoSpace, stance: Stance, error: float) -> Optional[Evaluation]:
    """The feasible sampled torso position whose COM is closest to the target, if closer
    than ``error`` (m), evaluated; else None. The COM is nearly p + R·(fixed moment)/M plus
    the legs' share: the samples are ranked by that, and the few best evaluated exactly."""
    samples = sample_postures(space, stance)
    p = samples.p[samples.interior]
    if not len(p):
        return None
    rough = p + np.array(stance.com_offset) - np.array(stance.target)
    best, best_error = None, error
    for i in np.argsort(np.einsum("ij,ij->i", rough, rough))[:_EXACT].tolist():
        ev = space.evaluate(stance, tuple(p[i].tolist()))
        e = math.dist(space.com(stance, ev), stance.target)
        if ev.feasible and e < best_error:
            best, best_error = ev, e
    return best
