"""A planned motion as leg joint positions and velocities over time (for a
trajectory_msgs/JointTrajectory: the 12 leg joints, ``time_from_start``).

The points are the IK solutions the planner solved to check the joint speeds (so they cost
nothing more): at uniform steps along each segment's path, their velocities from dq/ds and
the segment's clock. Joint names in LEG_JOINT_NAMES order.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import LEG_JOINT_NAMES
from .sequence import MotionSequence


@dataclass(frozen=True)
class JointTrajectory:
    """``times`` (n,) s from the motion's start; ``positions`` and ``velocities`` (n, 12)."""

    names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray


def joint_trajectory(motion: MotionSequence) -> JointTrajectory:
    """The motion's joint trajectory, strictly increasing in time (a sample shared by two
    segments, the end of one and the start of the next, is kept once)."""
    times, positions, velocities = [], [], []
    for start, segment in zip(motion.starts, motion.segments):
        report = segment.report
        if "ik_times" not in report:
            continue
        for t, q, qd in zip(report["ik_times"], report["ik_q"], report["ik_qdot"]):
            t = float(start + t)
            if times and t <= times[-1] + 1e-6:
                continue
            times.append(t)
            positions.append(q)
            velocities.append(qd)
    if not times:
        return JointTrajectory(LEG_JOINT_NAMES, np.zeros(0), np.zeros((0, 12)), np.zeros((0, 12)))
    return JointTrajectory(LEG_JOINT_NAMES, np.array(times), np.array(positions), np.array(velocities))
