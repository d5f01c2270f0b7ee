"""The stance part of the com_ik command, without ROS: feet mode, support, the other ankle.

:class:`StanceCommand` holds what ``~/support``, ``~/other_ankle`` and ``~/ankle_distance``
command and gives the solver's stance keywords. W's origin is the
support ankle (the left one in double support), so switching to or from right support
moves W: :meth:`with_support` re-expresses the other ankle, and returns the shift a COM
target must take to stay where it is on the ground (the feet are taken parallel, as
planted feet with zero yaw stand).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..kinematics.sole_outline import soles_overlap
from .command_validation import canonical_frame, finite_float

FEET_MODES = ("free", "planted")
SUPPORT_MODES = ("double", "left", "right")


def choice(value: object, options: Sequence[str], field: str) -> str:
    """``value`` if it is one of ``options`` (case and surrounding space ignored)."""
    text = str(value).strip().lower() if isinstance(value, str) else value
    if text not in options:
        raise InvalidInputError(field, f"must be one of {', '.join(options)}, got {value!r}")
    return text


@dataclass(frozen=True)
class StanceCommand:
    """A stance: ``other_ankle`` in W (m): the right ankle, or the left one in right support."""

    feet: str = "planted"
    support: str = "double"
    other_ankle: tuple[float, float, float] = (0.0, -0.1, 0.0)
    other_foot_yaw: float = 0.0  #: rad, planted mode only

    @classmethod
    def from_distance(cls, feet: str, support: str, ankle_distance: float,
                      other_foot_yaw: float = 0.0) -> "StanceCommand":
        side = 1.0 if support == "right" else -1.0
        return cls(feet, support, (0.0, side * float(ankle_distance), 0.0), float(other_foot_yaw))

    @property
    def ankle_distance(self) -> float:
        """Distance (m) between the ankles on the ground plane."""
        return float(np.hypot(self.other_ankle[0], self.other_ankle[1]))

    @property
    def paper_stance(self) -> bool:
        """The paper's formulation exactly: free feet, double support, ankles side by side."""
        return (self.feet == "free" and self.support == "double" and self.other_ankle[0] == 0.0
                and self.other_ankle[2] == 0.0 and self.other_ankle[1] < 0.0)

    def solver_keywords(self) -> dict:
        """Keywords of ``ComIkSolver.solve`` for this stance (none for the paper's stance)."""
        if self.paper_stance:
            return {"ankle_distance": -self.other_ankle[1]}
        keywords = {"feet": self.feet, "support": self.support, "other_ankle": self.other_ankle}
        if self.feet == "planted" and self.other_foot_yaw != 0.0:
            keywords["other_foot_yaw"] = self.other_foot_yaw
        return keywords

    def with_distance(self, distance: float) -> "StanceCommand":
        """Ankles side by side, ``distance`` apart (``~/ankle_distance``)."""
        side = 1.0 if self.support == "right" else -1.0
        return replace(self, other_ankle=(0.0, side * float(distance), 0.0))

    def with_other_ankle(self, frame_id: str, point: Sequence[float],
                         field: str = "other_ankle") -> "StanceCommand":
        """The other ankle at ``point`` (m) in W (``~/other_ankle``; frame ``support``)."""
        canonical = canonical_frame(frame_id, field)
        if canonical != "support":
            raise InvalidInputError(f"{field}.header.frame_id",
                                    f"the other ankle is given in 'support' (W), got {frame_id!r}")
        xyz = tuple(finite_float(v, f"{field}.point.{axis}") for v, axis in zip(point, "xyz"))
        if self.support == "double" and xyz[2] != 0.0:
            raise InvalidInputError(f"{field}.point.z", "in double support both soles are on the "
                                                        f"ground: z must be 0, got {xyz[2]:g} m "
                                                        "(command ~/support left or right first)")
        if xyz[2] < 0.0:
            raise InvalidInputError(f"{field}.point.z", f"the foot cannot go below the ground: {xyz[2]:g} m")
        return replace(self, other_ankle=xyz)

    def with_support(self, support: str, field: str = "support.data"
                     ) -> tuple["StanceCommand", np.ndarray]:
        """The stance with another support foot, and the shift (m) that re-expresses a point
        of the old W in the new W. Going back to double support puts the swing foot down."""
        support = choice(support, SUPPORT_MODES, field)
        other = np.array(self.other_ankle, dtype=float)
        shift = np.zeros(3)
        if (support == "right") != (self.support == "right"):
            # W's origin moves to the other ankle: old points minus the new origin
            shift = -other
            other = -other
        if support == "double":
            if other[2] != 0.0:
                raise InvalidInputError(field, f"the swing foot is {1000 * abs(other[2]):.1f} mm above "
                                               "the ground: put it down (~/other_ankle z = 0) first")
        return replace(self, support=support, other_ankle=tuple(float(v) for v in other)), shift

    @property
    def left_ankle(self) -> tuple[float, float, float]:
        """The left ankle in W (m): W's origin, or the other ankle in right support."""
        return self.other_ankle if self.support == "right" else (0.0, 0.0, 0.0)

    @property
    def right_ankle(self) -> tuple[float, float, float]:
        """The right ankle in W (m): the other ankle, or W's origin in right support. The
        origin of frame ``r_ankle_support``."""
        return (0.0, 0.0, 0.0) if self.support == "right" else self.other_ankle

    def foot_yaws(self) -> tuple[float, float]:
        """(left, right) foot yaw in W (rad) as commanded: the support foot's is 0 (W is its
        frame), the other's ``other_foot_yaw`` with planted feet; with free feet both are
        solver outputs, taken as 0 here."""
        other = self.other_foot_yaw if self.feet == "planted" else 0.0
        return (other, 0.0) if self.support == "right" else (0.0, other)

    def soles_overlap(self, version: str = "v50") -> float | None:
        """How deep (m) the two sole rectangles overlap at their ankles and yaws, or None."""
        left_yaw, right_yaw = self.foot_yaws()
        return soles_overlap(self.left_ankle, left_yaw, self.right_ankle, right_yaw, version)

    def check_soles_apart(self, version: str, field: str) -> None:
        """Raise InvalidInputError(``field``) when the soles overlap: no robot can stand so."""
        depth = self.soles_overlap(version)
        if depth is not None:
            other = ", ".join(f"{v:.3f}" for v in self.other_ankle)
            raise InvalidInputError(field, f"the soles would overlap by {1000.0 * depth:.1f} mm "
                                           f"(other ankle at ({other}) m in W, other foot yaw "
                                           f"{self.foot_yaws()[0 if self.support == 'right' else 1]:.3f} rad)")

    def to_json(self) -> str:
        """The stance as one JSON object (what com_ik publishes on ``~/stance``)::

            {"support": "left", "feet": "planted", "frame_id": "support",
             "other_ankle": [0.0, -0.1, 0.02], "other_foot_yaw": 0.0,
             "left_ankle": [0.0, 0.0, 0.0], "right_ankle": [0.0, -0.1, 0.02],
             "foot_yaw": [0.0, 0.0]}

        m and rad in W (``frame_id``). ``foot_yaw`` (left, right) is null with free feet:
        their yaws are solved each tick then."""
        return json.dumps({
            "support": self.support, "feet": self.feet, "frame_id": "support",
            "other_ankle": list(self.other_ankle), "other_foot_yaw": self.other_foot_yaw,
            "left_ankle": list(self.left_ankle), "right_ankle": list(self.right_ankle),
            "foot_yaw": list(self.foot_yaws()) if self.feet == "planted" else None})

    @classmethod
    def from_json(cls, text: str, field: str = "stance.data") -> "StanceCommand":
        """The stance of a :meth:`to_json` text; InvalidInputError naming ``field`` if it is
        not one."""
        try:
            data = json.loads(text)
            other = tuple(float(v) for v in data["other_ankle"])
            stance = cls(choice(data["feet"], FEET_MODES, "feet"),
                         choice(data["support"], SUPPORT_MODES, "support"), other,
                         float(data.get("other_foot_yaw", 0.0)))
        except InvalidInputError as exc:
            raise InvalidInputError(field, f"not a stance: {exc}") from None
        except (ValueError, TypeError, KeyError) as exc:
            raise InvalidInputError(field, f"not a stance: {type(exc).__name__}: {exc}") from None
        if len(other) != 3 or not all(math.isfinite(v) for v in (*other, stance.other_foot_yaw)):
            raise InvalidInputError(field, "not a stance: other_ankle needs three finite coordinates")
        return stance

    def bearing(self) -> tuple[str, ...]:
        """The feet that bear weight: "L", "R" or both."""
        return {"double": ("L", "R"), "left": ("L",), "right": ("R",)}[self.support]
