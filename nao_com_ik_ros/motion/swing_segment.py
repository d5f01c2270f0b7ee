"""The swing foot's motion in single support, the COM and torso held.

A :class:`SwingSegment` moves the other (swing) ankle along a straight line from rest to
rest on a minimum-jerk clock; :func:`plan_swing` chains such lines so that a foot on the
ground first rises (to ``swing_height``), moves over, and comes straight down — it never
scrapes along the floor. Each line's duration is the shortest that keeps the leg joints
under ``velocity_fraction`` of their limits on the IK solutions of the path (which holds
the whole-body COM where it is, the torso moving to compensate the swinging leg) and the
foot under ``max_swing_speed``.
"""
from __future__ import annotations

import math
from typing import Mapping, Optional

import numpy as np

from ..solver.stance_spec import StanceSpec
from .com_segment import SegmentSamples
from .limits import MotionLimits
from .orientation import matrix_to_rpy
from .path_ik import duration_for_speeds, leg_vector, sample_times_and_rates, solve_samples, velocity_limits
from .quintic import PEAK_SPEED_FACTOR, Quintic
from .state import ReferenceState

FOOT_STEP = 0.01  #: m of swing path per IK sample
GROUND = 1e-4  #: m: an ankle this close to z = 0 is on the ground


class SwingSegment:
    """The swing ankle from ``start_ankle`` to ``end_ankle`` (m, W) in ``duration`` (s); the
    COM at ``hold.com`` and the torso at ``hold.rotation``; ``stance`` single support (its
    other ankle is the end's)."""

    kind = "swing"

    def __init__(self, hold: ReferenceState, start_ankle, end_ankle, duration: float, stance: StanceSpec,
                 floor_depth: float) -> None:
        self.start = ReferenceState(hold.com.copy(), rotation=hold.rotation)
        self.stance, self.floor_depth, self.duration = stance, float(floor_depth), float(duration)
        self.start_ankle = np.asarray(start_ankle, dtype=float)
        self.end_other_ankle = np.asarray(end_ankle, dtype=float)
        self.profile = Quintic(self.start_ankle, np.zeros(3), np.zeros(3), self.end_other_ankle, self.duration)
        self.report: dict = {}

    @property
    def target(self) -> np.ndarray:
        return self.start.com

    def state_at(self, t: float) -> ReferenceState:
        return self.start

    def end_state(self) -> ReferenceState:
        return self.start

    def sample(self, times) -> SegmentSamples:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        n = len(times)
        ankles = self.profile.evaluate(times)[0]
        ankles[:, 2] = np.maximum(ankles[:, 2], 0.0)  # rounding must not put the foot below the floor
        com = np.tile(self.start.com, (n, 1))
        rpy = np.tile(matrix_to_rpy(self.start.rotation), (n, 1))
        zero = np.zeros((n, 3))
        return SegmentSamples(times, com, zero, zero.copy(), com[:, :2].copy(), rpy, ankles)


def swing_waypoints(start_ankle, end_ankle, swing_height: float) -> list[np.ndarray]:
    """The corners of the swing path: up first from the ground, down last onto it."""
    a, b = np.asarray(start_ankle, dtype=float), np.asarray(end_ankle, dtype=float)
    points = [a]
    horizontal = float(np.linalg.norm(b[:2] - a[:2]))
    if horizontal > 1e-3 and (a[2] < swing_height - GROUND or b[2] < swing_height - GROUND):
        height = max(swing_height, a[2], b[2])
        for corner in (np.array([a[0], a[1], height]), np.array([b[0], b[1], height])):
            if np.linalg.norm(corner - points[-1]) > 1e-6:
                points.append(corner)
    if np.linalg.norm(b - points[-1]) > 1e-6:
        points.append(b)
    return points


def plan_swing(solver, hold: ReferenceState, start_ankle, end_ankle, stance: StanceSpec,
               limits: MotionLimits = MotionLimits(), initial=None,
               upper_body: Optional[Mapping[str, float]] = None, checkpoint=None) -> list[SwingSegment]:
    """The swing segments from ``start_ankle`` to ``end_ankle`` in single-support ``stance``,
    each as short as the joint-speed and foot-speed bounds allow."""
    floor_depth = solver.model.legs.foot_height
    vlimits = velocity_limits(solver.model)
    rpy = matrix_to_rpy(hold.rotation)
    points = swing_waypoints(start_ankle, end_ankle, limits.swing_height)
    segments = []
    for a, b in zip(points[:-1], points[1:]):
        length = float(np.linalg.norm(b - a))
        intervals = int(np.clip(math.ceil(length / FOOT_STEP), 2, 8))
        s = np.linspace(0.0, 1.0, intervals + 1)
        ankles = a + s[:, None] * (b - a)
        coms = np.tile(hold.com, (len(s), 1))
        rpys = np.tile(rpy, (len(s), 1))
        results = solve_samples(solver, coms, rpys, ankles, stance, initial, upper_body, checkpoint)
        q = np.array([leg_vector(r) for r in results])
        t_speed = duration_for_speeds(q, vlimits, limits.velocity_fraction, along_path=True)
        t_foot = PEAK_SPEED_FACTOR * length / limits.max_swing_speed
        duration = max(limits.min_duration, t_speed, t_foot)
        segment = SwingSegment(hold, a, b, duration,
                               StanceSpec(stance.feet, stance.support, tuple(float(v) for v in b),
                                          stance.other_foot_yaw), floor_depth)
        ik_times, ik_rates = sample_times_and_rates(q, duration, along_path=True)
        segment.report = {"ik_times": ik_times, "ik_q": q, "ik_qdot": ik_rates, "duration": duration, "binding": "joint_speed" if t_speed >= max(t_foot, limits.min_duration)
                          else "swing_speed" if t_foot >= limits.min_duration else "min_duration",
                          "t_speed": t_speed, "end_result": results[-1], "ik_samples": len(q),
                          "end_status": str(results[-1].status)}
        initial = results[-1]
        segments.append(segment)
    return segments
