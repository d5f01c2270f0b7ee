"""Messages of com_ik's motion: trajectory_msgs/JointTrajectory out, nav_msgs/Path in.

Kept apart from :mod:`.conversions` so that only the motion's topics need trajectory_msgs
and nav_msgs. Units SI; times in s.
"""
from __future__ import annotations

from typing import List, Sequence, Tuple

from builtin_interfaces.msg import Duration, Time
from nav_msgs.msg import Path
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .conversions import header


def _duration(seconds: float) -> Duration:
    whole = int(seconds)
    return Duration(sec=whole, nanosec=int(round((seconds - whole) * 1e9)) % 1_000_000_000)


def joint_trajectory(stamp: Time, names: Sequence[str], times: Sequence[float], positions, velocities,
                     frame_id: str = "") -> JointTrajectory:
    """A trajectory_msgs/JointTrajectory (``header.stamp`` the motion's start; each point's
    ``time_from_start`` from it) of positions (rad) and velocities (rad/s), one row per time."""
    msg = JointTrajectory(header=header(stamp, frame_id), joint_names=list(names))
    msg.points = [JointTrajectoryPoint(positions=[float(v) for v in q], velocities=[float(v) for v in qd],
                                       time_from_start=_duration(float(t)))
                  for t, q, qd in zip(times, positions, velocities)]
    return msg


def _seconds(stamp) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def read_path(msg: Path) -> List[Tuple[float, str, Tuple[float, float, float], Tuple[float, float, float, float]]]:
    """Each pose of a nav_msgs/Path as (time in s after the path's own ``header.stamp``,
    frame_id (the pose's, else the path's), COM position, torso orientation (x, y, z, w))."""
    origin = _seconds(msg.header.stamp)
    out = []
    for pose in msg.poses:
        p, q = pose.pose.position, pose.pose.orientation
        out.append((_seconds(pose.header.stamp) - origin, pose.header.frame_id or msg.header.frame_id,
                    (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)))
    return out
