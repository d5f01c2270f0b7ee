"""Stances whose soles overlap: no robot can stand so, and no solve is tried.

The soles are NAO's sole rectangles (``kinematics.sole_outline``) at their ankles, turned
by the feet's yaws. The yaws checked are those known before solving: planted feet's own
(the support foot's 0, the other's ``other_foot_yaw``); free feet's yaws are outputs of
the solve, so both are checked at the torso's yaw — the yaw a flat sole has under an
upright torso whatever the hip roll (a tilted torso turns each foot from it by
atan(tan(roll + hip roll)·sin pitch)). A swing sole lifted by the ankle's height over
the sole or more passes over the other foot and does not overlap.

Side by side and parallel, the soles overlap where the ankles are less than
:func:`min_parallel_distance` (0.0812 m) apart.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import Optional, Sequence

import numpy as np

from ...exceptions import InfeasibleStanceError
from ...kinematics.sole_outline import SOLE_BELOW_ANKLE, sole_outline, soles_overlap
from .stance_spec import StanceSpec

Point = Sequence[float]


@lru_cache(maxsize=None)
def _extents(version: str, side: str) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) of the ``side`` sole in its ankle frame (m)."""
    corners = sole_outline(side, version)
    return (float(corners[:, 0].min()), float(corners[:, 0].max()),
            float(corners[:, 1].min()), float(corners[:, 1].max()))


def min_parallel_distance(version: str = "v50") -> float:
    """The least ankle distance (m) at which parallel soles side by side do not overlap."""
    return _extents(version, "R")[3] - _extents(version, "L")[2]


def _apart_across(a: Point, a_yaw: float, a_ext: tuple, b: Point, b_yaw: float, b_ext: tuple) -> bool:
    """Whether sole a's own lateral axis separates the soles (one axis of the separating-
    axis test, in closed form: a proof that they are apart, not that they overlap)."""
    ux, uy = -math.sin(a_yaw), math.cos(a_yaw)
    delta = b_yaw - a_yaw
    cd, sd = math.cos(delta), math.sin(delta)
    offset = ux * (b[0] - a[0]) + uy * (b[1] - a[1])
    low = offset + min(b_ext[0] * sd, b_ext[1] * sd) + min(b_ext[2] * cd, b_ext[3] * cd)
    high = offset + max(b_ext[0] * sd, b_ext[1] * sd) + max(b_ext[2] * cd, b_ext[3] * cd)
    return low > a_ext[3] or high < a_ext[2]


def sole_overlap(ankles: tuple[Point, Point], yaws: tuple[float, float], version: str = "v50") -> Optional[float]:
    """How deep (m) the soles overlap for the (left, right) ankles in W and the feet's yaws,
    or None where they do not (``kinematics.sole_outline.soles_overlap``, which a quick
    test along each sole's lateral axis spares for feet plainly apart)."""
    left, right = ankles
    lx, rx = _extents(version, "L"), _extents(version, "R")
    if _apart_across(left, yaws[0], lx, right, yaws[1], rx) or _apart_across(right, yaws[1], rx, left, yaws[0], lx):
        return None
    return soles_overlap(left, yaws[0], right, yaws[1], version)


def known_yaws(spec: StanceSpec, torso_yaw: float) -> tuple[float, float]:
    """The (left, right) foot yaws known before solving (module doc): planted feet's own,
    free feet's both at ``torso_yaw``."""
    return spec.foot_yaw_targets if spec.feet == "planted" else (torso_yaw, torso_yaw)


def placement_refusal(spec: StanceSpec, torso_yaw: float, span: float,
                      version: str = "v50") -> Optional[InfeasibleStanceError]:
    """The refusal of a stance decided from the feet's placement alone, or None: ankles
    farther apart than the legs can ever ``span`` (m), or soles that overlap at the yaws
    known before solving (where only the other foot's turn makes them overlap, its yaw is
    to blame)."""
    apart = math.dist(*spec.ankles)
    if apart > span:  # no torso reaches both
        return InfeasibleStanceError(
            spec.ankle_field, f"the ankles are {apart:.4f} m apart, more than the legs can ever "
            f"span ({span:.4f} m: both straight out sideways)")
    yaws = known_yaws(spec, torso_yaw)
    depth = sole_overlap(spec.ankles, yaws, version)
    if depth is None:
        return None
    turned = (spec.feet == "planted" and spec.other_foot_yaw != 0.0
              and sole_overlap(spec.ankles, (0.0, 0.0), version) is None)
    return overlap_error("other_foot_yaw" if turned else spec.ankle_field, depth, spec.ankles, yaws, version)


def stance_overlap(spec: StanceSpec, torso_yaw: float, version: str = "v50") -> Optional[float]:
    """:func:`sole_overlap` of a stance at its :func:`known_yaws`."""
    return sole_overlap(spec.ankles, known_yaws(spec, torso_yaw), version)


def paper_stance_ankles(d: float) -> tuple[Point, Point]:
    """The paper's stance: the left ankle at W's origin, the right at (0, −d, 0)."""
    return (0.0, 0.0, 0.0), (0.0, -d, 0.0)


def paper_stance_apart(d: float, torso_yaw: float, version: str = "v50") -> bool:
    """Whether the paper's stance's soles (both at the torso's yaw) are proved apart by the
    quick test along their common lateral axis (a fraction of a µs: every solve asks)."""
    lx, rx = _extents(version, "L"), _extents(version, "R")
    across = -d * math.cos(torso_yaw)
    return across + rx[2] > lx[3] or across + rx[3] < lx[2]


def paper_stance_overlap(d: float, torso_yaw: float, version: str = "v50") -> Optional[float]:
    """:func:`sole_overlap` of the paper's stance, both feet at the torso's yaw."""
    return sole_overlap(paper_stance_ankles(d), (torso_yaw, torso_yaw), version)


def overlap_error(field: str, depth: float, ankles: tuple[Point, Point], yaws: tuple[float, float],
                  version: str = "v50") -> InfeasibleStanceError:
    """The refusal of a stance whose soles overlap by ``depth`` (m), naming ``field``."""
    apart = math.dist(ankles[0][:2], ankles[1][:2])
    return InfeasibleStanceError(
        field, f"the soles overlap by {depth * 1e3:.1f} mm: ankles {apart:.4f} m apart on the ground, feet "
        f"at yaws {yaws[0]:.3f} (left) and {yaws[1]:.3f} (right) rad; parallel feet side by side need the "
        f"ankles at least {min_parallel_distance(version):.4f} m apart")


def check_soles_apart(field: str, ankles: tuple[Point, Point], yaws: tuple[float, float],
                      version: str = "v50") -> None:
    """Raise :class:`InfeasibleStanceError` naming ``field`` where the soles overlap."""
    depth = sole_overlap(ankles, yaws, version)
    if depth is not None:
        raise overlap_error(field, depth, ankles, yaws, version)


def apart_rows(left: np.ndarray, left_yaw: np.ndarray, right: np.ndarray, right_yaw: np.ndarray,
               version: str = "v50") -> np.ndarray:
    """Per row (ankles (N, 3), yaws (N,)): whether the soles are proved apart by the quick
    tests of :func:`sole_overlap` (heights, each sole's lateral axis), on arrays. A row not
    proved apart may still be: :func:`sole_overlap` decides it."""
    lx, rx = _extents(version, "L"), _extents(version, "R")

    def across(a, a_yaw, a_ext, b, b_yaw, b_ext):
        ux, uy = -np.sin(a_yaw), np.cos(a_yaw)
        delta = b_yaw - a_yaw
        cd, sd = np.cos(delta), np.sin(delta)
        offset = ux * (b[:, 0] - a[:, 0]) + uy * (b[:, 1] - a[:, 1])
        low = offset + np.minimum(b_ext[0] * sd, b_ext[1] * sd) + np.minimum(b_ext[2] * cd, b_ext[3] * cd)
        high = offset + np.maximum(b_ext[0] * sd, b_ext[1] * sd) + np.maximum(b_ext[2] * cd, b_ext[3] * cd)
        return (low > a_ext[3]) | (high < a_ext[2])

    return (np.abs(left[:, 2] - right[:, 2]) >= SOLE_BELOW_ANKLE) | across(
        left, left_yaw, lx, right, right_yaw, rx) | across(right, right_yaw, rx, left, left_yaw, lx)


def paper_stance_overlaps(torso_yaw: np.ndarray, d: np.ndarray, version: str = "v50") -> dict[int, str]:
    """Rows of the paper's stance (left ankle at W's origin, right at (0, −d, 0), both feet
    at the torso's yaw) whose soles overlap: row → the refusal's message. The rows proved
    apart on arrays (:func:`apart_rows`) are not looked at again."""
    zeros = np.zeros(len(d))
    left, right = np.stack([zeros, zeros, zeros], -1), np.stack([zeros, -d, zeros], -1)
    out = {}
    for i in np.flatnonzero(~apart_rows(left, torso_yaw, right, torso_yaw, version)):
        ankles = paper_stance_ankles(float(d[i]))
        yaws = (float(torso_yaw[i]), float(torso_yaw[i]))
        depth = sole_overlap(ankles, yaws, version)
        if depth is not None:
            out[int(i)] = str(overlap_error("ankle_distance", depth, ankles, yaws, version))
    return out
