"""QoS profiles with rclpy's names and values, and their exact mapping to Cyclone DDS QoS.

The enum values are rmw's; the profile presets are rclpy's (``qos_profile_sensor_data`` =
best effort, volatile, keep last 5; a ``QoSProfile(depth=N)`` = reliable, volatile, keep
last N). ``to_cyclone_qos`` follows rmw_cyclonedds_cpp: unset ("system default") policies
are left to Cyclone, durations of zero mean "unspecified" (infinite), and the data
representation is pinned to XCDR1 as ROS 2 uses it.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any, Optional, Union

from cyclonedds.core import Policy, Qos
from cyclonedds.util import duration

from .clock import Duration
from .exceptions import InvalidQoSProfileException


class HistoryPolicy(IntEnum):
    """rmw_qos_history_policy_e."""

    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3

    @property
    def short_key(self) -> str:
        return self.name.lower()


class ReliabilityPolicy(IntEnum):
    """rmw_qos_reliability_policy_e."""

    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4

    @property
    def short_key(self) -> str:
        return self.name.lower()


class DurabilityPolicy(IntEnum):
    """rmw_qos_durability_policy_e."""

    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4

    @property
    def short_key(self) -> str:
        return self.name.lower()


class LivelinessPolicy(IntEnum):
    """rmw_qos_liveliness_policy_e."""

    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_NODE = 2  # deprecated in ROS 2, treated like MANUAL_BY_TOPIC by no one: rejected
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5

    @property
    def short_key(self) -> str:
        return self.name.lower()


def _as_duration(value: Any) -> Duration:
    if isinstance(value, Duration):
        return value
    if hasattr(value, "nanoseconds"):
        return Duration(nanoseconds=int(value.nanoseconds))
    if hasattr(value, "sec") and hasattr(value, "nanosec"):
        return Duration(seconds=int(value.sec), nanoseconds=int(value.nanosec))
    raise TypeError(f"expected a Duration, got {value!r}")


class QoSProfile:
    """A ROS QoS profile, constructed like rclpy's ``QoSProfile(**kwargs)``.

    ``history`` or ``depth`` is required (``depth`` alone implies KEEP_LAST). Unspecified
    policies take rclpy's defaults: reliable, volatile, automatic liveliness, durations
    of zero = unspecified.
    """

    __slots__ = (
        "_history", "_depth", "_reliability", "_durability", "_lifespan", "_deadline",
        "_liveliness", "_liveliness_lease_duration", "_avoid_ros_namespace_conventions",
    )

    def __init__(self, **kwargs: Any) -> None:
        unknown = set(kwargs) - {s[1:] for s in self.__slots__}
        if unknown:
            raise TypeError(f"QoSProfile got unknown arguments: {', '.join(sorted(unknown))}")
        if "history" not in kwargs:
            if "depth" not in kwargs:
                raise InvalidQoSProfileException("History and/or depth settings are required.")
            kwargs["history"] = HistoryPolicy.KEEP_LAST
        self.history = kwargs["history"]
        if self.history == HistoryPolicy.KEEP_LAST and "depth" not in kwargs:
            raise InvalidQoSProfileException("History set to KEEP_LAST without a depth setting.")
        self.depth = kwargs.get("depth", 0)
        self.reliability = kwargs.get("reliability", ReliabilityPolicy.RELIABLE)
        self.durability = kwargs.get("durability", DurabilityPolicy.VOLATILE)
        self.lifespan = kwargs.get("lifespan", Duration())
        self.deadline = kwargs.get("deadline", Duration())
        self.liveliness = kwargs.get("liveliness", LivelinessPolicy.SYSTEM_DEFAULT)
        self.liveliness_lease_duration = kwargs.get("liveliness_lease_duration", Duration())
        self.avoid_ros_namespace_conventions = kwargs.get("avoid_ros_namespace_conventions", False)

    # Policies accept the enums or their int values, like rclpy.
    @property
    def history(self) -> HistoryPolicy:
        return self._history

    @history.setter
    def history(self, value: Union[HistoryPolicy, int]) -> None:
        self._history = HistoryPolicy(value)

    @property
    def depth(self) -> int:
        """History depth [samples]; meaningful with KEEP_LAST."""
        return self._depth

    @depth.setter
    def depth(self, value: int) -> None:
        if int(value) != value or value < 0:
            raise ValueError(f"depth must be a non-negative integer, got {value!r}")
        self._depth = int(value)

    @property
    def reliability(self) -> ReliabilityPolicy:
        return self._reliability

    @reliability.setter
    def reliability(self, value: Union[ReliabilityPolicy, int]) -> None:
        self._reliability = ReliabilityPolicy(value)

    @property
    def durability(self) -> DurabilityPolicy:
        return self._durability

    @durability.setter
    def durability(self, value: Union[DurabilityPolicy, int]) -> None:
        self._durability = DurabilityPolicy(value)

    @property
    def liveliness(self) -> LivelinessPolicy:
        return self._liveliness

    @liveliness.setter
    def liveliness(self, value: Union[LivelinessPolicy, int]) -> None:
        self._liveliness = LivelinessPolicy(value)

    @property
    def lifespan(self) -> Duration:
        return self._lifespan

    @lifespan.setter
    def lifespan(self, value: Any) -> None:
        self._lifespan = _as_duration(value)

    @property
    def deadline(self) -> Duration:
        return self._deadline

    @deadline.setter
    def deadline(self, value: Any) -> None:
        self._deadline = _as_duration(value)

    @property
    def liveliness_lease_duration(self) -> Duration:
        return self._liveliness_lease_duration

    @liveliness_lease_duration.setter
    def liveliness_lease_duration(self, value: Any) -> None:
        self._liveliness_lease_duration = _as_duration(value)

    @property
    def avoid_ros_namespace_conventions(self) -> bool:
        return self._avoid_ros_namespace_conventions

    @avoid_ros_namespace_conventions.setter
    def avoid_ros_namespace_conventions(self, value: bool) -> None:
        self._avoid_ros_namespace_conventions = bool(value)

    def _key(self) -> tuple:
        return (self.history, self.depth, self.reliability, self.durability,
                self.lifespan.nanoseconds, self.deadline.nanoseconds, self.liveliness,
                self.liveliness_lease_duration.nanoseconds, self.avoid_ros_namespace_conventions)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, QoSProfile) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        return (f"QoSProfile(history={self.history!s}, depth={self.depth}, "
                f"reliability={self.reliability!s}, durability={self.durability!s})")


def _profile(**kwargs: Any) -> QoSProfile:
    return QoSProfile(**kwargs)


# rclpy's presets (rmw/qos_profiles.h).
qos_profile_system_default = _profile(
    history=HistoryPolicy.SYSTEM_DEFAULT, depth=0, reliability=ReliabilityPolicy.SYSTEM_DEFAULT,
    durability=DurabilityPolicy.SYSTEM_DEFAULT)
qos_profile_sensor_data = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_services_default = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_parameters = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_parameter_events = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
qos_profile_action_status_default = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL)
qos_profile_best_available = _profile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_AVAILABLE,
    durability=DurabilityPolicy.BEST_AVAILABLE, liveliness=LivelinessPolicy.BEST_AVAILABLE)


class QoSPresetProfiles:
    """The named presets, as ``rclpy.qos.QoSPresetProfiles`` (attribute ``.value`` is the profile)."""

    class _Preset:
        def __init__(self, name: str, profile: QoSProfile) -> None:
            self.name, self.value = name, profile

    SYSTEM_DEFAULT = _Preset("SYSTEM_DEFAULT", qos_profile_system_default)
    SENSOR_DATA = _Preset("SENSOR_DATA", qos_profile_sensor_data)
    SERVICES_DEFAULT = _Preset("SERVICES_DEFAULT", qos_profile_services_default)
    PARAMETERS = _Preset("PARAMETERS", qos_profile_parameters)
    PARAMETER_EVENTS = _Preset("PARAMETER_EVENTS", qos_profile_parameter_events)
    ACTION_STATUS_DEFAULT = _Preset("ACTION_STATUS_DEFAULT", qos_profile_action_status_default)
    BEST_AVAILABLE = _Preset("BEST_AVAILABLE", qos_profile_best_available)

    @classmethod
    def get_from_short_key(cls, name: str) -> QoSProfile:
        preset = getattr(cls, name.upper(), None)
        if not isinstance(preset, cls._Preset):
            raise KeyError(name)
        return preset.value


def as_qos_profile(qos_profile: Union[QoSProfile, int]) -> QoSProfile:
    """rclpy accepts a bare int as "keep last N" with the other defaults."""
    if isinstance(qos_profile, QoSProfile):
        return qos_profile
    if isinstance(qos_profile, int) and not isinstance(qos_profile, bool):
        if qos_profile < 0:
            raise ValueError("history depth must be >= 0")
        return QoSProfile(depth=qos_profile)
    raise TypeError(
        f"qos_profile must be a QoSProfile or an int history depth, got {qos_profile!r}")


def _duration_ns_or_infinite(value: Duration) -> int:
    # rmw: a zero duration means "unspecified", i.e. the DDS default of infinity.
    return duration(infinite=True) if value.nanoseconds <= 0 else value.nanoseconds


def to_cyclone_qos(profile: QoSProfile, *, is_writer: bool, user_data: Optional[bytes] = None) -> Qos:
    """Cyclone DDS QoS for a reader (``is_writer=False``) or writer with this ROS profile.

    BEST_AVAILABLE resolves, without looking at the graph, to the choice compatible with
    every peer: readers best effort + volatile, writers reliable + transient local.
    """
    policies = [Policy.DataRepresentation(use_cdrv0_representation=True)]

    if profile.history == HistoryPolicy.KEEP_LAST:
        policies.append(Policy.History.KeepLast(depth=max(profile.depth, 1)))
    elif profile.history == HistoryPolicy.KEEP_ALL:
        policies.append(Policy.History.KeepAll)
    elif profile.history == HistoryPolicy.UNKNOWN:
        raise InvalidQoSProfileException("history policy UNKNOWN cannot be used")

    reliability = profile.reliability
    if reliability == ReliabilityPolicy.BEST_AVAILABLE:
        reliability = ReliabilityPolicy.RELIABLE if is_writer else ReliabilityPolicy.BEST_EFFORT
    if reliability == ReliabilityPolicy.RELIABLE:
        # rmw_cyclonedds blocks a reliable writer indefinitely when its history is full.
        policies.append(Policy.Reliability.Reliable(max_blocking_time=duration(infinite=True)))
    elif reliability == ReliabilityPolicy.BEST_EFFORT:
        policies.append(Policy.Reliability.BestEffort)
    elif reliability == ReliabilityPolicy.UNKNOWN:
        raise InvalidQoSProfileException("reliability policy UNKNOWN cannot be used")

    durability = profile.durability
    if durability == DurabilityPolicy.BEST_AVAILABLE:
        durability = DurabilityPolicy.TRANSIENT_LOCAL if is_writer else DurabilityPolicy.VOLATILE
    if durability == DurabilityPolicy.VOLATILE:
        policies.append(Policy.Durability.Volatile)
    elif durability == DurabilityPolicy.TRANSIENT_LOCAL:
        policies.append(Policy.Durability.TransientLocal)
    elif durability == DurabilityPolicy.UNKNOWN:
        raise InvalidQoSProfileException("durability policy UNKNOWN cannot be used")

    if profile.lifespan.nanoseconds > 0 and is_writer:
        policies.append(Policy.Lifespan(lifespan=profile.lifespan.nanoseconds))
    if profile.deadline.nanoseconds > 0:
        policies.append(Policy.Deadline(deadline=profile.deadline.nanoseconds))

    lease = _duration_ns_or_infinite(profile.liveliness_lease_duration)
    liveliness = profile.liveliness
    if liveliness == LivelinessPolicy.BEST_AVAILABLE:
        liveliness = LivelinessPolicy.AUTOMATIC
    if liveliness == LivelinessPolicy.AUTOMATIC:
        policies.append(Policy.Liveliness.Automatic(lease_duration=lease))
    elif liveliness == LivelinessPolicy.MANUAL_BY_TOPIC:
        policies.append(Policy.Liveliness.ManualByTopic(lease_duration=lease))
    elif liveliness in (LivelinessPolicy.MANUAL_BY_NODE, LivelinessPolicy.UNKNOWN):
        raise InvalidQoSProfileException(f"liveliness policy {liveliness.name} is not supported")
    elif profile.liveliness_lease_duration.nanoseconds > 0:
        policies.append(Policy.Liveliness.Automatic(lease_duration=lease))

    if user_data is not None:
        policies.append(Policy.Userdata(data=bytes(user_data)))
    return Qos(*policies)
