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

from typing import Optional

import numpy as np

from .feasible_set import Stance, TorsoSpace, Vector
from .stance_feasibility import sample_coms, sample_postures


def restart_point(space: TorsoSpace, stance: Stance, error: float) -> Optional[Vector]:
    """The feasible sampled torso position whose COM is closest to the target, if closer
    than ``error`` (m); else None."""
    p = sample_postures(space, stance).p
    if not len(p):
        return None
    d = sample_coms(space, stance, p) - np.array(stance.target)
    dist = np.sqrt((d * d).sum(axis=1))
    i = int(np.argmin(dist))
    return tuple(p[i].tolist()) if dist[i] < error else None
