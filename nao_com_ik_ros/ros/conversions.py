"""The one place that converts between ROS messages and plain Python.

Builders make rclpy messages (``sensor_msgs``, ``geometry_msgs``, ``std_msgs``,
``diagnostic_msgs``) from plain values; readers turn received messages into plain tuples
and lists. Units are SI as in ROS: metres, radians, seconds. A ``stamp`` is a
``builtin_interfaces/Time`` (``node.get_clock().now().to_msg()``), or None for zero.

For the 100 Hz publishers, :class:`JointStateWriter` and :class:`PointStampedWriter`
refill one preallocated message instead of building a new one per tick (rclpy checks every element of a float64[] it is
given as a list; a numpy float64 array is taken as it is).
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Quaternion, QuaternionStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Header, String

# diagnostic_msgs/DiagnosticStatus levels as plain ints.
OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}


def header(stamp: Optional[Time] = None, frame_id: str = "") -> Header:
    """A std_msgs/Header."""
    return Header(stamp=stamp if stamp is not None else Time(), frame_id=str(frame_id))


def stamp_seconds(msg: Any) -> float:
    """Seconds of a Time message, or of the header stamp of a stamped message."""
    stamp = msg.header.stamp if hasattr(msg, "header") else msg
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


# --- sensor_msgs/JointState -----------------------------------------------------------------
def _float_array(values: Optional[Sequence[float]]) -> np.ndarray:
    return np.asarray([] if values is None else values, dtype=np.float64)


def joint_state(stamp: Optional[Time], names: Sequence[str], positions: Sequence[float],
                velocities: Optional[Sequence[float]] = None,
                efforts: Optional[Sequence[float]] = None) -> JointState:
    """A sensor_msgs/JointState: positions [rad], velocities [rad/s], efforts [N m].

    ``velocities`` / ``efforts`` may be None (sent empty, as ROS allows); lengths must match.
    """
    names = [str(n) for n in names]
    arrays = {"position": _float_array(positions), "velocity": _float_array(velocities),
              "effort": _float_array(efforts)}
    for label, values in arrays.items():
        if (values.size or label == "position") and values.size != len(names):
            raise ValueError(f"{len(names)} joint names but {values.size} {label} values")
    return JointState(header=header(stamp), name=names, **arrays)


class JointStateWriter:
    """One JointState with fixed joint names, refilled and published every tick."""

    def __init__(self, names: Sequence[str]) -> None:
        self.message = JointState(name=[str(n) for n in names])
        self._size = len(self.message.name)

    def fill(self, stamp: Time, positions: Sequence[float],
             velocities: Optional[Sequence[float]] = None) -> JointState:
        position = _float_array(positions)
        if position.size != self._size:
            raise ValueError(f"{self._size} joint names but {position.size} position values")
        self.message.header.stamp = stamp
        self.message.position = position
        if velocities is not None:
            self.message.velocity = _float_array(velocities)
        return self.message


def read_joint_state(msg: JointState) -> Tuple[List[str], List[float], List[float], List[float]]:
    """(names, positions [rad], velocities [rad/s], efforts [N m]) as plain lists.

    No validation: the lists have the lengths the sender used.
    """
    return (list(msg.name), list(msg.position), list(msg.velocity), list(msg.effort))


# --- geometry_msgs --------------------------------------------------------------------------
def point_stamped(stamp: Optional[Time], frame_id: str, xyz: Sequence[float]) -> PointStamped:
    """A geometry_msgs/PointStamped at ``xyz`` [m] in ``frame_id``."""
    x, y, z = (float(v) for v in xyz)
    return PointStamped(header=header(stamp, frame_id), point=Point(x=x, y=y, z=z))


class PointStampedWriter:
    """One PointStamped in a fixed frame, refilled and published every tick."""

    def __init__(self, frame_id: str) -> None:
        self.message = PointStamped(header=header(None, frame_id))

    def fill(self, stamp: Time, xyz: Sequence[float]) -> PointStamped:
        point = self.message.point
        point.x, point.y, point.z = (float(v) for v in xyz)
        self.message.header.stamp = stamp
        return self.message


def read_point_stamped(msg: PointStamped) -> Tuple[str, Tuple[float, float, float]]:
    """(frame_id, (x, y, z) [m])."""
    p = msg.point
    return msg.header.frame_id, (p.x, p.y, p.z)


def quaternion_stamped(stamp: Optional[Time], frame_id: str,
                       xyzw: Sequence[float]) -> QuaternionStamped:
    """A geometry_msgs/QuaternionStamped from ``(x, y, z, w)`` (sent as given, not normalised)."""
    x, y, z, w = (float(v) for v in xyzw)
    return QuaternionStamped(header=header(stamp, frame_id),
                             quaternion=Quaternion(x=x, y=y, z=z, w=w))


def read_quaternion_stamped(msg: QuaternionStamped) -> Tuple[str, Tuple[float, float, float, float]]:
    """(frame_id, (x, y, z, w))."""
    q = msg.quaternion
    return msg.header.frame_id, (q.x, q.y, q.z, q.w)


# --- std_msgs -------------------------------------------------------------------------------
def float64(value: float) -> Float64:
    """A std_msgs/Float64."""
    return Float64(data=float(value))


def read_float64(msg: Float64) -> float:
    return msg.data


def string(text: str) -> String:
    """A std_msgs/String."""
    return String(data=str(text))


def read_string(msg: String) -> str:
    return msg.data


# --- diagnostic_msgs ------------------------------------------------------------------------
def status_level(status: Any) -> int:
    """The level of a DiagnosticStatus (a 1-byte ``bytes`` in rclpy) as an int."""
    level = getattr(status, "level", status)
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


def diagnostic_status(level: int, name: str, message: str, hardware_id: str = "",
                      values: Optional[Mapping[str, Any]] = None) -> DiagnosticStatus:
    """A diagnostic_msgs/DiagnosticStatus; ``level`` is ``OK``/``WARN``/``ERROR``/``STALE``.

    Values that are not strings are formatted with ``str()`` (floats with ``repr()``).
    """
    if not 0 <= int(level) <= 255:
        raise ValueError(f"diagnostic level must be 0..255, got {level}")
    items = [KeyValue(key=str(k), value=repr(v) if isinstance(v, float) else str(v))
             for k, v in (values or {}).items()]
    return DiagnosticStatus(level=bytes([int(level)]), name=str(name), message=str(message),
                            hardware_id=str(hardware_id), values=items)


def diagnostic_array(stamp: Optional[Time], statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """A diagnostic_msgs/DiagnosticArray of already built statuses."""
    return DiagnosticArray(header=header(stamp), status=list(statuses))


def read_diagnostic_status(status: DiagnosticStatus) -> Tuple[int, str, str, str, Dict[str, str]]:
    """(level int, name, message, hardware_id, {key: value})."""
    return (status_level(status), status.name, status.message, status.hardware_id,
            {kv.key: kv.value for kv in status.values})


def read_diagnostic_array(msg: DiagnosticArray) -> List[Tuple[int, str, str, str, Dict[str, str]]]:
    """Every status of a DiagnosticArray as ``read_diagnostic_status`` tuples."""
    return [read_diagnostic_status(s) for s in msg.status]
