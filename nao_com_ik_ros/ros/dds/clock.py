"""``rclpy.time.Time``, ``rclpy.duration.Duration`` and ``rclpy.clock.Clock`` work-alikes.

Times are integer nanoseconds; ROS time in this backend is the system (wall) clock, since
there is no ``/clock`` subscription (``use_sim_time`` is declared but must stay false).
"""

from __future__ import annotations

import time as _time
from enum import IntEnum
from typing import Any, Tuple, Union

from .msg_types import Duration as DurationMsg
from .msg_types import Time as TimeMsg

S_TO_NS = 1_000_000_000


class ClockType(IntEnum):
    """rcl_clock_type_t."""

    UNINITIALIZED = 0
    ROS_TIME = 1
    SYSTEM_TIME = 2
    STEADY_TIME = 3


class Duration:
    """A signed span of time: ``Duration(seconds=..., nanoseconds=...)``, stored in [ns]."""

    __slots__ = ("_nanoseconds",)

    def __init__(self, *, seconds: Union[int, float] = 0, nanoseconds: int = 0) -> None:
        self._nanoseconds = int(seconds * S_TO_NS) + int(nanoseconds)

    @property
    def nanoseconds(self) -> int:
        """The span [ns]."""
        return self._nanoseconds

    def to_msg(self) -> DurationMsg:
        sec, nanosec = divmod(self._nanoseconds, S_TO_NS)
        return DurationMsg(sec=int(sec), nanosec=int(nanosec))

    @classmethod
    def from_msg(cls, msg: Any) -> "Duration":
        return cls(seconds=int(msg.sec), nanoseconds=int(msg.nanosec))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Duration) and self._nanoseconds == other._nanoseconds

    def __lt__(self, other: "Duration") -> bool:
        return self._nanoseconds < other._nanoseconds

    def __le__(self, other: "Duration") -> bool:
        return self._nanoseconds <= other._nanoseconds

    def __gt__(self, other: "Duration") -> bool:
        return self._nanoseconds > other._nanoseconds

    def __ge__(self, other: "Duration") -> bool:
        return self._nanoseconds >= other._nanoseconds

    def __hash__(self) -> int:
        return hash(self._nanoseconds)

    def __repr__(self) -> str:
        return f"Duration(nanoseconds={self._nanoseconds})"


class Time:
    """A point in time on a clock: ``Time(seconds=..., nanoseconds=..., clock_type=...)`` [ns]."""

    __slots__ = ("_nanoseconds", "_clock_type")

    def __init__(self, *, seconds: Union[int, float] = 0, nanoseconds: int = 0,
                 clock_type: ClockType = ClockType.SYSTEM_TIME) -> None:
        total = int(seconds * S_TO_NS) + int(nanoseconds)
        if total < 0:
            raise ValueError("Time must not be negative")
        self._nanoseconds = total
        self._clock_type = ClockType(clock_type)

    @property
    def nanoseconds(self) -> int:
        """Nanoseconds since the clock's epoch (the Unix epoch for ROS and system time)."""
        return self._nanoseconds

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    def seconds_nanoseconds(self) -> Tuple[int, int]:
        """(whole seconds, remaining nanoseconds)."""
        sec, nanosec = divmod(self._nanoseconds, S_TO_NS)
        return int(sec), int(nanosec)

    def to_msg(self) -> TimeMsg:
        """builtin_interfaces/Time of this instant."""
        sec, nanosec = self.seconds_nanoseconds()
        return TimeMsg(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg: Any, clock_type: ClockType = ClockType.ROS_TIME) -> "Time":
        return cls(seconds=int(msg.sec), nanoseconds=int(msg.nanosec), clock_type=clock_type)

    def _check_same_clock(self, other: "Time") -> None:
        if self._clock_type != other._clock_type:
            raise TypeError("Can't compare or subtract times with different clock types")

    def __sub__(self, other: Union["Time", Duration]) -> Union["Time", Duration]:
        if isinstance(other, Time):
            self._check_same_clock(other)
            return Duration(nanoseconds=self._nanoseconds - other._nanoseconds)
        if isinstance(other, Duration):
            return Time(nanoseconds=self._nanoseconds - other.nanoseconds, clock_type=self._clock_type)
        return NotImplemented

    def __add__(self, other: Duration) -> "Time":
        if isinstance(other, Duration):
            return Time(nanoseconds=self._nanoseconds + other.nanoseconds, clock_type=self._clock_type)
        return NotImplemented

    __radd__ = __add__

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Time) and self._clock_type == other._clock_type
                and self._nanoseconds == other._nanoseconds)

    def __lt__(self, other: "Time") -> bool:
        self._check_same_clock(other)
        return self._nanoseconds < other._nanoseconds

    def __le__(self, other: "Time") -> bool:
        self._check_same_clock(other)
        return self._nanoseconds <= other._nanoseconds

    def __gt__(self, other: "Time") -> bool:
        self._check_same_clock(other)
        return self._nanoseconds > other._nanoseconds

    def __ge__(self, other: "Time") -> bool:
        self._check_same_clock(other)
        return self._nanoseconds >= other._nanoseconds

    def __hash__(self) -> int:
        return hash((self._nanoseconds, self._clock_type))

    def __repr__(self) -> str:
        return f"Time(nanoseconds={self._nanoseconds}, clock_type={self._clock_type.name})"


class Clock:
    """A clock of a given type; ``now()`` returns a ``Time`` on it."""

    def __init__(self, *, clock_type: ClockType = ClockType.SYSTEM_TIME) -> None:
        self._clock_type = ClockType(clock_type)

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    def now(self) -> Time:
        if self._clock_type == ClockType.STEADY_TIME:
            return Time(nanoseconds=_time.monotonic_ns(), clock_type=self._clock_type)
        return Time(nanoseconds=_time.time_ns(), clock_type=self._clock_type)

    def __repr__(self) -> str:
        return f"Clock(clock_type={self._clock_type.name})"


class ROSClock(Clock):
    """The node clock: ROS time, which is system time here (no simulated time source)."""

    def __init__(self) -> None:
        super().__init__(clock_type=ClockType.ROS_TIME)

    @property
    def ros_time_is_active(self) -> bool:
        return False
