"""Where the closest feasible posture can be a local optimum, and where to search again.

The feasible set of torso positions is not convex: the knee's upper limit keeps the hip
out of a ball about each ankle, and near full stretch the hip- and ankle-pitch limits
curve sharply towards the reach sphere, leaving thin horns and several corners. A target
far outside sees the COM objective as nearly linear, and a linear objective over such a
set has one local optimum per corner that sticks out in its direction; the descent from
the nominal stance stops at the first it meets. So an unreachable answer is checked
against the postures sampled over both legs' joint spaces (``stance_feasibility``): the
feasible sample whose COM comes closest seeds a second descent when it beats the first
answer — deterministic, and independent of where the first search started.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .feasible_set import Stance, TorsoSpace, Vector
from .stance_feasibility import sample_postures

_EXACT = 6  #: best-ranked samples whose COM is worked out exactly


def restart_point(space: TorsoSpace, stance: Stance, error: float) -> Optional[Vector]:
    """The feasible sampled torso position whose COM is closest to the target, if closer
    than ``error`` (m); else None. The COM is nearly p + R·(fixed moment)/M plus the legs'
    share: the samples are ranked by that, and the few best evaluated exactly."""
    p = sample_postures(space, stance).p
    if not len(p):
        return None
    rough = p + np.array(stance.com_offset) - np.array(stance.target)
    best, best_error = None, error
    for i in np.argsort(np.einsum("ij,ij->i", rough, rough))[:_EXACT].tolist():
        ev = space.evaluate(stance, tuple(p[i].tolist()))
        e = math.dist(space.com(stance, ev), stance.target)
        if ev.feasible and e < best_error:
            best, best_error = ev.p, e
    return best
