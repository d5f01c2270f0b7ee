"""Input checks shared by the single and the batch solve: each names the bad field.

Every check raises :class:`~nao_com_ik_ros.exceptions.InvalidInputError` (a ValueError
whose ``field`` is the argument's name) and returns the value in plain floats.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ...exceptions import InvalidInputError
from ...model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES

_NO_UPPER_BODY = (0.0,) * len(UPPER_BODY_JOINT_NAMES)


def finite_vector(field_name: str, value: Any, size: int) -> tuple[float, ...]:
    """``size`` finite numbers (a tuple, list or float array) as a tuple of floats."""
    kind = type(value)
    if kind is np.ndarray and value.shape == (size,) and value.dtype == np.float64:
        value, kind = value.tolist(), list  # a float array is as good as a list of floats
    if (kind is tuple or kind is list) and len(value) == 3 == size:
        x, y, z = value  # the common case, checked without numpy or generators
        if (type(x) is float or type(x) is int) and (type(y) is float or type(y) is int) \
                and (type(z) is float or type(z) is int) and math.isfinite(x + y + z):
            return (float(x), float(y), float(z))
    if isinstance(value, (str, bytes)) or any(isinstance(v, (str, bytes, bool)) for v in np.ravel(
            np.asarray(value, dtype=object))):
        raise InvalidInputError(field_name, f"expected {size} numbers, got {value!r}")
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(field_name, f"expected {size} numbers, got {value!r}") from None
    if v.shape != (size,):
        raise InvalidInputError(field_name, f"expected {size} numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidInputError(field_name, f"must be finite, got {v.tolist()}")
    return tuple(v.tolist())


def positive(field_name: str, value: Any) -> float:
    """A finite number > 0."""
    if isinstance(value, (str, bytes, bool)):
        raise InvalidInputError(field_name, f"expected a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(field_name, f"expected a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidInputError(field_name, f"must be a finite number > 0, got {v}")
    return v


def pass_budget(field_name: str, value: Any) -> int:
    """An integer ≥ 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInputError(field_name, f"must be an integer ≥ 1, got {value!r}")
    return int(value)


def finite_array(field_name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A float array of ``shape`` (−1: any length), every entry finite."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(field_name, "expected an array of numbers") from None
    if a.ndim != len(shape) or any(s not in (-1, n) for s, n in zip(shape, a.shape)):
        raise InvalidInputError(field_name, f"expected shape {tuple('N' if s < 0 else s for s in shape)}, "
                                            f"got {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        raise InvalidInputError(field_name, f"must be finite (first bad row {int(np.argwhere(bad)[0][0])})")
    return a


def leg_joint_angles(value: Any) -> dict[str, float]:
    """``initial=`` given as a mapping of leg joint angles (rad): known names, finite values."""
    if not isinstance(value, Mapping):
        raise InvalidInputError("initial", "expected None, a ComIkResult or a mapping of joint angles")
    angles = {}
    for name, angle in value.items():
        if name not in LEG_JOINT_NAMES:
            raise InvalidInputError("initial", f"unknown leg joint {name!r}")
        if not math.isfinite(float(angle)):
            raise InvalidInputError("initial", f"{name} must be finite")
        angles[name] = float(angle)
    return angles


def upper_body_angles(value: Any) -> tuple[float, ...]:
    """``upper_body=``: a mapping of head and arm angles (rad; leg names are allowed and
    ignored), as one angle per ``UPPER_BODY_JOINT_NAMES`` entry (0 where missing)."""
    if not value:
        return _NO_UPPER_BODY
    if not isinstance(value, Mapping):
        raise InvalidInputError("upper_body", "expected a mapping of joint names to angles (rad)")
    unknown = set(value) - set(UPPER_BODY_JOINT_NAMES) - set(LEG_JOINT_NAMES)
    if unknown:
        raise InvalidInputError("upper_body", f"unknown joint names {sorted(unknown)}")
    try:
        angles = tuple(float(value.get(name, 0.0)) for name in UPPER_BODY_JOINT_NAMES)
        finite = all(math.isfinite(float(v)) for v in value.values())
    except (TypeError, ValueError):
        finite = False
    if not finite:
        raise InvalidInputError("upper_body", "joint angles must be finite numbers")
    return angles
