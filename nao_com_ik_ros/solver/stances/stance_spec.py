"""Stance modes: which feet bear weight, where the other ankle is, whether the feet may turn.

- ``feet``: ``"free"`` (the paper's formulation: torso roll, pitch and yaw prescribed, each
  foot's yaw about the vertical an output) or ``"planted"`` (each foot's yaw fixed: the
  support foot's at 0, along W's x, the other's at ``other_foot_yaw``; the torso's roll and
  pitch prescribed, its yaw and the shared ``HipYawPitch`` solved).
- ``support``: ``"double"`` (both soles bear weight; W's origin at the left ankle),
  ``"left"`` or ``"right"`` (only that foot bears weight; W's origin at its ankle).
- ``other_ankle``: where the other ankle is in W — the right ankle in double and left
  support, the left ankle in right support. In double support it must be on the ground
  (z = 0; a step stance when x ≠ 0); in single support it is the swing foot's ankle,
  its sole parallel to the ground, z ≥ 0. ``ankle_distance`` d is shorthand for
  (0, −d, 0) — (0, +d, 0) in right support.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

from ...exceptions import InvalidInputError
from .validation import finite_vector, positive

FEET_MODES = ("free", "planted")
SUPPORT_MODES = ("double", "left", "right")
BEARING = {"double": ("L", "R"), "left": ("L",), "right": ("R",)}  #: the sides whose soles bear weight


@dataclass(frozen=True)
class StanceSpec:
    """One validated stance."""

    feet: str
    support: str
    other_ankle: tuple[float, float, float]  #: in W (m)
    other_foot_yaw: float  #: planted mode: the other foot's yaw about W's z (rad)

    @property
    def is_paper(self) -> bool:
        """The paper's own stance: free feet, double support, right ankle at (0, −d, 0)."""
        return (self.feet == "free" and self.support == "double" and self.other_ankle[0] == 0.0
                and self.other_ankle[2] == 0.0 and self.other_ankle[1] < 0.0)

    @property
    def ankles(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(left, right) ankle positions in W."""
        origin = (0.0, 0.0, 0.0)
        return (self.other_ankle, origin) if self.support == "right" else (origin, self.other_ankle)

    @property
    def foot_yaw_targets(self) -> tuple[float, float]:
        """(left, right) foot yaws a planted solve holds."""
        return (self.other_foot_yaw, 0.0) if self.support == "right" else (0.0, self.other_foot_yaw)

    @property
    def bearing(self) -> tuple[str, ...]:
        """The sides whose soles bear weight."""
        return BEARING[self.support]

    @property
    def ankle_field(self) -> str:
        """The input a refusal for the feet's placement names: ``ankle_distance`` for feet side
        by side in double support, else ``other_ankle``."""
        return "ankle_distance" if self.support == "double" and self.other_ankle[0] == 0.0 else "other_ankle"

    @property
    def ankle_distance(self) -> float:
        return math.hypot(*self.other_ankle)

    def no_posture(self, rpy: tuple[float, ...], why: str) -> str:
        """The refusal's sentence for this stance under the torso orientation ``rpy`` (rad;
        planted feet: its roll and pitch, their yaws being the stance's), ``why`` in brackets."""
        planted = self.feet == "planted"
        torso = (f"roll/pitch {[round(v, 4) for v in rpy[:2]]}" if planted else
                 f"roll/pitch/yaw {[round(v, 4) for v in rpy]}")
        turned = f", the other foot's yaw {self.other_foot_yaw} rad" if planted else ""
        return (f"no {self.feet}-feet {self.support}-support posture exists with the torso at {torso} rad and "
                f"the other ankle at {list(self.other_ankle)}{turned} ({why})")


def one_of(field: str, value: Any, options: tuple[str, ...]) -> str:
    """``value`` if it is one of ``options``, else :class:`InvalidInputError` naming ``field``."""
    if not isinstance(value, str) or value not in options:
        raise InvalidInputError(field, f"must be one of {', '.join(repr(o) for o in options)}, got {value!r}")
    return value


def stance_spec(feet: str = "free", support: str = "double", ankle_distance: Optional[float] = 0.1,
                other_ankle: Any = None, other_foot_yaw: Optional[float] = None) -> StanceSpec:
    """Validate a stance's keywords (each error names its field)."""
    feet = one_of("feet", feet, FEET_MODES)
    support = one_of("support", support, SUPPORT_MODES)
    if other_ankle is None:
        d = positive("ankle_distance", 0.1 if ankle_distance is None else ankle_distance)
        other = (0.0, d if support == "right" else -d, 0.0)
    else:
        other = finite_vector("other_ankle", other_ankle, 3)
        if support == "double" and other[2] != 0.0:
            raise InvalidInputError("other_ankle", f"in double support both soles are on the ground: "
                                                   f"z must be 0, got {other[2]}")
        if other[2] < 0.0:
            raise InvalidInputError("other_ankle", f"the swing foot cannot go below the ground: z = {other[2]}")
        if math.hypot(other[0], other[1]) < 1e-3 and other[2] < 0.05:
            raise InvalidInputError("other_ankle", f"{list(other)} puts the two ankles on top of each other")
    yaw = 0.0
    if other_foot_yaw is not None:
        if feet != "planted":
            raise InvalidInputError("other_foot_yaw", "only a planted stance fixes the feet's yaw "
                                                      "(free feet turn as the solution needs)")
        if isinstance(other_foot_yaw, (str, bytes, bool)):
            raise InvalidInputError("other_foot_yaw", f"expected a number, got {other_foot_yaw!r}")
        try:
            yaw = float(other_foot_yaw)
        except (TypeError, ValueError):
            raise InvalidInputError("other_foot_yaw", f"expected a number, got {other_foot_yaw!r}") from None
        if not math.isfinite(yaw) or abs(yaw) > math.pi:
            raise InvalidInputError("other_foot_yaw", f"must be finite and within ±π rad, got {yaw}")
    return StanceSpec(feet, support, other, yaw)
