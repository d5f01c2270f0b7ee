"""The bounds a planned motion keeps (SI units) and their defaults."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..exceptions import InvalidInputError

GRAVITY = 9.81  #: m/s², the cart-table model's g


@dataclass(frozen=True)
class MotionLimits:
    """What a motion's duration is chosen against.

    * ``zmp_margin`` (m): the cart-table ZMP stays this far inside the support polygon;
    * ``velocity_fraction``: every leg joint's speed, on the IK solutions of the path,
      stays under this fraction of its velocity limit;
    * ``max_com_speed`` (m/s, 0 = no bound): the COM's speed bound;
    * ``min_support_margin`` (m): the static margin a target (and a weight-shift point)
      must keep from the support polygon's edge (negative: targets are not checked);
    * ``vertical_load`` (fraction of g): |c̈_z| ≤ vertical_load·g, so the floor's normal
      force stays within (1 ± vertical_load) of the weight — a pure rise or crouch does not
      move the ZMP, but unloading the feet is what lifts them;
    * ``zmp_excursion_factor``: the ZMP bound is checked on the COM projection plus this
      multiple of the cart-table ZMP's excursion from it — allowance for what the point
      mass leaves out (the legs' and torso's own inertia, the servos' lag);
    * ``swing_height`` (m): the swing foot's clearance above the ground on a step;
    * ``max_swing_speed`` (m/s): the swing foot's peak speed;
    * ``min_duration`` (s): no segment is shorter (a tiny move is not a jerk either).
    """

    zmp_margin: float = 0.01
    velocity_fraction: float = 0.5
    max_com_speed: float = 0.0
    min_support_margin: float = 0.005
    vertical_load: float = 0.25
    zmp_excursion_factor: float = 2.0
    swing_height: float = 0.02
    max_swing_speed: float = 0.1
    min_duration: float = 0.1

    def validate(self) -> "MotionLimits":
        checks = (("zmp_margin", 0.0, 0.05), ("velocity_fraction", 1e-3, 1.0), ("max_com_speed", 0.0, 10.0),
                  ("min_support_margin", -10.0, 0.05), ("vertical_load", 1e-3, 0.9),
                  ("zmp_excursion_factor", 1.0, 5.0),
                  ("swing_height", 0.0, 0.1), ("max_swing_speed", 1e-3, 2.0), ("min_duration", 0.0, 5.0))
        for name, low, high in checks:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
                    and low <= value <= high):
                raise InvalidInputError(name, f"must be a number in [{low:g}, {high:g}], got {value!r}")
        return self
