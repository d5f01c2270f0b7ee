"""Results that say which stance they are for, and how statically stable the COM is.

:class:`ComIkResult` (``results``) is the paper's result. Two thin subclasses add the
stance fields every result carries:

- ``feet`` ("free" | "planted"), ``support`` ("double" | "left" | "right"),
  ``other_ankle`` (the other ankle in W, m), ``other_foot_yaw`` (rad, planted);
- ``support_polygon``: the convex hull (K×2, m, counter-clockwise) in W's ground plane of
  the soles that bear weight (``support_polygon``, ``kinematics/sole_outline``);
- ``support_margin``: the signed distance (m) from the COM's ground projection to that
  polygon's boundary, positive inside (statically stable), negative outside.

:class:`StanceResult` is what a solve of any stance but the paper's own returns (a dataclass with these as
fields; ``torso_rpy`` holds the solved torso yaw in planted mode). :class:`PaperResult`
adds nothing to the paper's result's memory: :func:`as_paper_result` re-labels a
:class:`ComIkResult` of the paper's stance in place (same slots, so the class can be
switched), and the properties derive the stance fields from the result itself. Polygon
and margin are worked out when first read.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .result_types import ComIkResult
from ..stances.support_polygon import stability_margin, support_polygon


class _Support:
    """The support polygon and margin, from ``_feet_on_ground()`` and ``com``."""

    __slots__ = ()

    def _feet_on_ground(self) -> list:
        raise NotImplementedError

    def _support_of(self) -> tuple[np.ndarray, float]:
        polygon = support_polygon(self._feet_on_ground(), self.model)
        return polygon, stability_margin(self.com, polygon)

    @property
    def statically_stable(self) -> bool:
        """The COM's ground projection is inside the support polygon."""
        return self.support_margin > 0.0


class PaperResult(_Support, ComIkResult):
    """A :class:`ComIkResult` of the paper's stance (free feet, double support, right ankle
    at (0, −d, 0)) with the stance fields derived from it."""

    __slots__ = ()

    feet = "free"
    support = "double"
    other_foot_yaw = None

    @property
    def other_ankle(self) -> tuple[float, float, float]:
        return (0.0, -float(self.ankle_distance), 0.0)

    def _feet_on_ground(self) -> list:
        yaw_l, yaw_r = self.foot_yaw
        return [("L", (0.0, 0.0), yaw_l), ("R", (0.0, -float(self.ankle_distance)), yaw_r)]

    @property
    def support_polygon(self) -> np.ndarray:
        return self._support_of()[0]

    @property
    def support_margin(self) -> float:
        return self._support_of()[1]


def as_paper_result(result: ComIkResult) -> PaperResult:
    """The same object, labelled a :class:`PaperResult` (no copy)."""
    if type(result) is ComIkResult:
        result.__class__ = PaperResult
    return result


@dataclass(slots=True)
class StanceResult(_Support, ComIkResult):
    """A solve of any stance but the paper's own. ``torso_rpy`` is the torso orientation of
    the returned posture — in planted mode with the solved yaw; ``joint_positions`` holds
    the solved ``HipYawPitch`` (both names)."""

    feet: str = "free"
    support: str = "double"
    other_ankle: tuple[float, float, float] = (0.0, -0.1, 0.0)
    other_foot_yaw: Optional[float] = None
    ankles: tuple = field(default=((0.0, 0.0, 0.0), (0.0, -0.1, 0.0)), repr=False)
    bearing: tuple = field(default=("L", "R"), repr=False)
    _support_cache: Optional[tuple] = field(default=None, repr=False, compare=False)

    def _feet_on_ground(self) -> list:
        yaws = dict(zip("LR", self.foot_yaw))
        ankles = dict(zip("LR", self.ankles))
        return [(side, ankles[side][:2], yaws[side]) for side in self.bearing]

    def _cached(self) -> tuple[np.ndarray, float]:
        if self._support_cache is None:
            self._support_cache = self._support_of()
        return self._support_cache

    @property
    def support_polygon(self) -> np.ndarray:
        return self._cached()[0]

    @property
    def support_margin(self) -> float:
        return self._cached()[1]
