"""What the MuJoCo NAO's contacts mean: falls, slips, lifted feet, and its status from them.

:class:`PhysicsEvents` is the part of :class:`~.physics_nao.PhysicsNao` that watches the
feet after each step (:meth:`PhysicsEvents._check_events`):

* fallen — the torso tilts past ``fall_tilt`` or anything but a sole touches the floor;
  latched until the robot is reset (ERROR);
* a slip — a loaded foot's ankle moves ``slip_distance`` or turns ``slip_yaw`` on the floor
  since it was placed; shown for :data:`SLIP_HOLD` s (WARN);
* a lift — a foot that should bear weight carries less than ``lift_fraction`` of the
  weight for ``lift_time`` (WARN).

It reads the robot's contacts (:class:`FootContact` per sole), foot placements, torso tilt
and settings; :func:`polygon_margin` is the signed distance used for the COM and CoP margins.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..solver.support_polygon import signed_distance

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
SLIP_HOLD = 2.0  #: s a slip stays on the status after it happened


@dataclass(frozen=True)
class FootContact:
    """One sole's contact with the floor at the last step (world frame)."""

    normal_force: float  #: N, sum of the normal contact forces
    cop: Optional[np.ndarray]  #: (3,) m, the sole's centre of pressure, None without contact


@dataclass(frozen=True)
class SlipEvent:
    foot: str  #: "left" | "right"
    distance: float  #: m, ankle travel on the floor since the foot was placed
    yaw: float  #: rad, turn since the foot was placed
    time: float  #: s, sim time


def polygon_margin(polygon: np.ndarray, point) -> float:
    """Signed distance (m) from ``point`` (x, y) to the edge of a convex counter-clockwise
    ``polygon``: positive inside, negative outside; −inf for an empty polygon."""
    poly = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if len(poly) == 0:
        return -math.inf
    if len(poly) == 1:
        return -float(np.linalg.norm(np.asarray(point, dtype=float)[:2] - poly[0]))
    return signed_distance(point, poly)


def yaw_of(rot: np.ndarray) -> float:
    return math.atan2(rot[1, 0], rot[0, 0])


def wrap_angle(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class PhysicsEvents:
    """Falls, slips and lifts of :class:`~.physics_nao.PhysicsNao` (a base class: it uses the
    robot's ``settings``, ``sim_time``, ``_contacts``, ``_bumps``, ``_ankle``, ``weight``,
    ``support`` and its frames)."""

    def _foot_placement(self, side: str) -> tuple[np.ndarray, float]:
        body = self._ankle[side]
        return self.mj_data.xpos[body][:2].copy(), yaw_of(self.mj_data.xmat[body].reshape(3, 3))

    def _expected_feet(self) -> tuple[str, ...]:
        return ("left", "right") if self.support == "double" else (self.support,)

    def _check_events(self) -> None:
        s, now = self.settings, self.sim_time
        if self.fallen is None:
            tilt = self.torso_tilt()
            if tilt > s.fall_tilt:
                self.fallen = f"torso tilted {math.degrees(tilt):.0f}° from vertical"
            elif self._bumps:
                self.fallen = f"{', '.join(sorted(self._bumps))} touching the ground"
            if self.fallen is not None:
                self.fallen_time = now
        limit = s.lift_fraction * self.weight
        for side in ("left", "right"):
            loaded = self._contacts[side].normal_force > limit
            position, yaw = self._foot_placement(side)
            anchor_position, anchor_yaw = self._anchors[side]
            if loaded:
                self._low_since[side] = None
                moved = float(np.linalg.norm(position - anchor_position))
                turned = wrap_angle(yaw - anchor_yaw)
                if moved > s.slip_distance or abs(turned) > s.slip_yaw:
                    self.slips.append(SlipEvent(side, moved, turned, now))
                    self._slip_totals[side] += moved
                    self._anchors[side] = (position, yaw)
            else:
                self._anchors[side] = (position, yaw)  # in the air: placed where it lands
                if self._low_since[side] is None:
                    self._low_since[side] = now

    def lifted_feet(self) -> tuple[str, ...]:
        """Feet that should bear weight but have been off the ground for ``lift_time``."""
        now = self.sim_time
        return tuple(side for side in self._expected_feet()
                     if self._low_since[side] is not None
                     and now - self._low_since[side] >= self.settings.lift_time)

    def recent_slips(self) -> list[SlipEvent]:
        now = self.sim_time
        return [e for e in self.slips if now - e.time <= SLIP_HOLD]

    def status_level(self) -> int:
        """The level :meth:`status` would give now, cheaply."""
        if self.fallen:
            return ERROR
        return WARN if self.recent_slips() or self.lifted_feet() else OK

    def status(self) -> tuple[int, str, tuple[tuple[str, str], ...]]:
        """(level, message, key-values) of the physical robot (for the node's diagnostics)."""
        left, right = self.foot_forces()
        cop = self.cop()
        com = self.measured_com()
        rpy = self.torso_rpy()
        yaw = self.foot_yaw()
        values = [
            ("physics", "mujoco"),
            ("sim_time_s", f"{self.sim_time:.3f}"),
            ("support", self.support),
            ("left_normal_force_n", f"{left:.2f}"),
            ("right_normal_force_n", f"{right:.2f}"),
            ("cop_x_m", "nan" if cop is None else f"{cop[0]:.5f}"),
            ("cop_y_m", "nan" if cop is None else f"{cop[1]:.5f}"),
            ("com_x_m", f"{com[0]:.5f}"), ("com_y_m", f"{com[1]:.5f}"), ("com_z_m", f"{com[2]:.5f}"),
            ("com_margin_m", f"{self.com_margin():.4f}"),
            ("cop_margin_m", f"{self.cop_margin():.4f}"),
            ("torso_tilt_deg", f"{math.degrees(self.torso_tilt()):.2f}"),
            ("torso_yaw_deg", f"{math.degrees(rpy[2]):.2f}"),
            ("left_foot_yaw_deg", f"{math.degrees(yaw['left']):.2f}"),
            ("right_foot_yaw_deg", f"{math.degrees(yaw['right']):.2f}"),
            ("left_slip_m", f"{self._slip_totals['left']:.4f}"),
            ("right_slip_m", f"{self._slip_totals['right']:.4f}"),
            ("slips", str(len(self.slips))),
            ("fallen", "true" if self.fallen else "false"),
        ]
        values = tuple(values)
        if self.fallen:
            return ERROR, f"fallen: {self.fallen}", values
        problems = []
        recent = self.recent_slips()
        for side in ("left", "right"):
            events = [e for e in recent if e.foot == side]
            if events:
                last = events[-1]
                problems.append(f"{side} foot slipped ({last.distance * 1e3:.1f} mm, "
                                f"{math.degrees(last.yaw):.1f}°)")
        for side in self.lifted_feet():
            problems.append(f"{side} foot lifted unexpectedly")
        if problems:
            return WARN, "; ".join(problems), values
        return OK, "standing", values
