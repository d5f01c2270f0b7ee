"""The few math functions the closed-form kinematics needs, for scalars or arrays.

The leg solution and the torso update are written once, component by component, and
run on Python floats (``SCALAR``: a single solve, where ``math`` is several times
faster than numpy on one number) or on numpy arrays of N targets (``ARRAY``: the
batch solver).
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _clip(x: float, lower: float, upper: float) -> float:
    return lower if x < lower else upper if x > upper else x


def _where(condition: bool, a: float, b: float) -> float:
    return a if condition else b


SCALAR = SimpleNamespace(sqrt=math.sqrt, atan2=math.atan2, asin=math.asin, acos=math.acos,
                         sin=math.sin, cos=math.cos, clip=_clip, where=_where)
ARRAY = SimpleNamespace(sqrt=np.sqrt, atan2=np.arctan2, asin=np.arcsin, acos=np.arccos,
                        sin=np.sin, cos=np.cos, clip=np.clip, where=np.where)
