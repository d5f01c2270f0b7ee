"""The one place that converts between ROS messages and plain Python, for both backends.

Builders make messages of the selected backend (``nao_com_ik_ros.ros.messages``) from plain
values; readers accept a message of either backend shape: float64[] as list, tuple or
``array.array('d')``, ``byte`` as int or 1-byte ``bytes``. Units are SI as in ROS:
metres, radians, seconds; stamps are ``builtin_interfaces/Time``.

A ``stamp`` argument may be a Time message (``node.get_clock().now().to_msg()``), a clock
time with ``to_msg()`` (``node.get_clock().now()``), seconds since the epoch as a number,
or None for zero.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

from . import messages as _m

# diagnostic_msgs/DiagnosticStatus levels as plain ints.
OK = 0
WARN = 1
ERROR = 2
STALE = 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}

_NS_PER_S = 1_000_000_000


# --- time -----------------------------------------------------------------------------------
def time_msg(stamp: Any = None) -> Any:
    """A builtin_interfaces/Time from a stamp (see the module doc for the accepted forms)."""
    if stamp is None:
        return _m.Time()
    if isinstance(stamp, _m.Time):
        return stamp
    if hasattr(stamp, "sec") and hasattr(stamp, "nanosec"):
        return _m.Time(sec=int(stamp.sec), nanosec=int(stamp.nanosec))
    if hasattr(stamp, "to_msg"):
        converted = stamp.to_msg()
        return converted if isinstance(converted, _m.Time) else time_msg(converted)
    if isinstance(stamp, (int, float)) and not isinstance(stamp, bool):
        if not math.isfinite(stamp) or stamp < 0:
            raise ValueError(f"stamp must be a finite, non-negative number of seconds, got {stamp!r}")
        total_ns = int(round(float(stamp) * _NS_PER_S)) if isinstance(stamp, float) else int(stamp) * _NS_PER_S
        sec, nanosec = divmod(total_ns, _NS_PER_S)
        return _m.Time(sec=int(sec), nanosec=int(nanosec))
    raise TypeError(f"cannot make a Time message from {stamp!r}")


def time_from_nanoseconds(nanoseconds: int) -> Any:
    """A builtin_interfaces/Time for ``nanoseconds`` since the epoch."""
    sec, nanosec = divmod(int(nanoseconds), _NS_PER_S)
    return _m.Time(sec=int(sec), nanosec=int(nanosec))


def stamp_seconds(msg_or_stamp: Any) -> float:
    """Seconds since the epoch of a Time message, a Header, or a message with a header."""
    stamp = msg_or_stamp
    if hasattr(stamp, "header"):
        stamp = stamp.header
    if hasattr(stamp, "stamp"):
        stamp = stamp.stamp
    return int(stamp.sec) + int(stamp.nanosec) * 1e-9


def stamp_nanoseconds(msg_or_stamp: Any) -> int:
    """Like ``stamp_seconds`` but exact, in integer nanoseconds."""
    stamp = msg_or_stamp
    if hasattr(stamp, "header"):
        stamp = stamp.header
    if hasattr(stamp, "stamp"):
        stamp = stamp.stamp
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def header(stamp: Any = None, frame_id: str = "") -> Any:
    """A std_msgs/Header."""
    return _m.Header(stamp=time_msg(stamp), frame_id=str(frame_id))


# --- sequences ------------------------------------------------------------------------------
def _floats(values: Optional[Iterable[Any]]) -> List[float]:
    # rclpy's float64[] setters insist on float elements; numpy arrays are not sequences there.
    return [] if values is None else [float(v) for v in values]


def _strings(values: Optional[Iterable[Any]]) -> List[str]:
    return [] if values is None else [str(v) for v in values]


# --- sensor_msgs/JointState -----------------------------------------------------------------
def joint_state(stamp: Any, names: Sequence[str], positions: Sequence[float],
                velocities: Optional[Sequence[float]] = None,
                efforts: Optional[Sequence[float]] = None, frame_id: str = "") -> Any:
    """A sensor_msgs/JointState: positions [rad], velocities [rad/s], efforts [N m].

    ``velocities`` / ``efforts`` may be None (sent empty, as ROS allows). Lengths must match.
    """
    names_list = _strings(names)
    positions_list = _floats(positions)
    velocities_list = _floats(velocities)
    efforts_list = _floats(efforts)
    if len(positions_list) != len(names_list):
        raise ValueError(f"{len(names_list)} joint names but {len(positions_list)} positions")
    for label, values in (("velocities", velocities_list), ("efforts", efforts_list)):
        if values and len(values) != len(names_list):
            raise ValueError(f"{len(names_list)} joint names but {len(values)} {label}")
    return _m.JointState(header=header(stamp, frame_id), name=names_list,
                         position=positions_list, velocity=velocities_list, effort=efforts_list)


def read_joint_state(msg: Any) -> Tuple[List[str], List[float], List[float], List[float]]:
    """(names, positions [rad], velocities [rad/s], efforts [N m]) as plain lists.

    No validation: the lists are returned with the lengths the sender used.
    """
    return (_strings(msg.name), _floats(msg.position), _floats(msg.velocity), _floats(msg.effort))


# --- geometry_msgs --------------------------------------------------------------------------
def point_stamped(stamp: Any, frame_id: str, xyz: Sequence[float]) -> Any:
    """A geometry_msgs/PointStamped at ``xyz`` [m] in ``frame_id``."""
    x, y, z = _floats(xyz)
    return _m.PointStamped(header=header(stamp, frame_id), point=_m.Point(x=x, y=y, z=z))


def read_point_stamped(msg: Any) -> Tuple[str, Tuple[float, float, float]]:
    """(frame_id, (x, y, z) [m])."""
    point = msg.point
    return str(msg.header.frame_id), (float(point.x), float(point.y), float(point.z))


def quaternion_stamped(stamp: Any, frame_id: str, xyzw: Sequence[float]) -> Any:
    """A geometry_msgs/QuaternionStamped from ``(x, y, z, w)`` (sent as given, not normalised)."""
    x, y, z, w = _floats(xyzw)
    return _m.QuaternionStamped(header=header(stamp, frame_id),
                                quaternion=_m.Quaternion(x=x, y=y, z=z, w=w))


def read_quaternion_stamped(msg: Any) -> Tuple[str, Tuple[float, float, float, float]]:
    """(frame_id, (x, y, z, w))."""
    q = msg.quaternion
    return str(msg.header.frame_id), (float(q.x), float(q.y), float(q.z), float(q.w))


# --- std_msgs/Float64 -----------------------------------------------------------------------
def float64(value: float) -> Any:
    """A std_msgs/Float64."""
    return _m.Float64(data=float(value))


def read_float64(msg: Any) -> float:
    return float(msg.data)


# --- diagnostic_msgs ------------------------------------------------------------------------
def _level_is_bytes() -> bool:
    # rclpy represents the byte field as 1-byte bytes, the DDS backend as an int.
    return isinstance(_m.DiagnosticStatus().level, (bytes, bytearray))


def _level_field(level: int) -> Any:
    if not 0 <= level <= 255:
        raise ValueError(f"diagnostic level must be 0..255, got {level}")
    return bytes([level]) if _level_is_bytes() else level


def status_level(status: Any) -> int:
    """The level of a DiagnosticStatus (or a bare level value) as an int (OK=0 ... STALE=3)."""
    level = getattr(status, "level", status)
    if isinstance(level, (bytes, bytearray)):
        if len(level) != 1:
            raise ValueError(f"a byte level has exactly one byte, got {level!r}")
        return level[0]
    if isinstance(level, str) and len(level) == 1:
        return ord(level)
    return int(level)


def _value_text(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)  # full precision, 'nan' / 'inf' spelled as Python does
    return str(value)


def key_value(key: str, value: Any) -> Any:
    """A diagnostic_msgs/KeyValue; non-strings are formatted with str() (floats with repr())."""
    return _m.KeyValue(key=str(key), value=_value_text(value))


def diagnostic_status(level: int, name: str, message: str, hardware_id: str = "",
                      values: Optional[Mapping[str, Any]] = None) -> Any:
    """A diagnostic_msgs/DiagnosticStatus; ``level`` is an int (``OK``/``WARN``/``ERROR``/``STALE``)."""
    return _m.DiagnosticStatus(
        level=_level_field(status_level(level)), name=str(name), message=str(message),
        hardware_id=str(hardware_id),
        values=[key_value(k, v) for k, v in (values or {}).items()])


def diagnostic_array(stamp: Any, statuses: Iterable[Any]) -> Any:
    """A diagnostic_msgs/DiagnosticArray of already built statuses."""
    return _m.DiagnosticArray(header=header(stamp), status=list(statuses))


def read_diagnostic_status(status: Any) -> Tuple[int, str, str, str, Dict[str, str]]:
    """(level int, name, message, hardware_id, {key: value})."""
    return (status_level(status), str(status.name), str(status.message), str(status.hardware_id),
            {str(kv.key): str(kv.value) for kv in status.values})


def read_diagnostic_array(msg: Any) -> List[Tuple[int, str, str, str, Dict[str, str]]]:
    """Every status of a DiagnosticArray as ``read_diagnostic_status`` tuples."""
    return [read_diagnostic_status(s) for s in msg.status]


__all__ = [
    "OK", "WARN", "ERROR", "STALE", "LEVEL_NAMES",
    "time_msg", "time_from_nanoseconds", "stamp_seconds", "stamp_nanoseconds", "header",
    "joint_state", "read_joint_state", "point_stamped", "read_point_stamped",
    "quaternion_stamped", "read_quaternion_stamped", "float64", "read_float64",
    "key_value", "diagnostic_status", "diagnostic_array", "status_level",
    "read_diagnostic_status", "read_diagnostic_array",
]
