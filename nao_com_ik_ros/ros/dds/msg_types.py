"""ROS 2 Jazzy message types as Cyclone DDS IDL structs, wire-compatible with rmw implementations.

Every struct:
  * has the DDS type name ROS uses, ``pkg::msg::dds_::Name_``;
  * lists its fields in exactly the order of the Jazzy ``.msg`` file (CDR has no field names);
  * is ``@final`` and ``@cdrv0``: plain XCDR1 (encapsulation 0x0001 little endian) like
    rmw_cyclonedds / rmw_fastrtps. Appendable/mutable types or optional fields would switch
    to XCDR2, which ROS nodes reject.
Constructible like rclpy messages: ``JointState()`` has all defaults, keywords set fields.
Units are those of the ROS messages (SI: metres, radians, seconds).

No ``from __future__ import annotations`` here: cyclonedds reads the annotations as objects.
"""

from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import cdrv0, final
from cyclonedds.idl.types import array, bounded_str, byte, float64, int32, sequence, uint8, uint32


# --- builtin_interfaces ---------------------------------------------------------------------

@final
@cdrv0
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """builtin_interfaces/msg/Time: ``sec`` [s] (int32) + ``nanosec`` [ns] (uint32, < 1e9)."""

    sec: int32 = 0
    nanosec: uint32 = 0


@final
@cdrv0
@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    """builtin_interfaces/msg/Duration: ``sec`` [s] (int32) + ``nanosec`` [ns] (uint32)."""

    sec: int32 = 0
    nanosec: uint32 = 0


# --- std_msgs -------------------------------------------------------------------------------

@final
@cdrv0
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """std_msgs/msg/Header: acquisition time ``stamp`` and coordinate frame ``frame_id``."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@cdrv0
@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    """std_msgs/msg/Float64: one double ``data``."""

    data: float64 = 0.0


# --- geometry_msgs --------------------------------------------------------------------------

@final
@cdrv0
@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    """geometry_msgs/msg/Point: position ``x, y, z`` [m]."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@cdrv0
@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """geometry_msgs/msg/Quaternion: ``x, y, z, w`` (w defaults to 1, the identity, as in ROS)."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@final
@cdrv0
@dataclass
class PointStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PointStamped_"):
    """geometry_msgs/msg/PointStamped: ``header`` + ``point`` [m]."""

    header: Header = field(default_factory=Header)
    point: Point = field(default_factory=Point)


@final
@cdrv0
@dataclass
class QuaternionStamped(IdlStruct, typename="geometry_msgs::msg::dds_::QuaternionStamped_"):
    """geometry_msgs/msg/QuaternionStamped: ``header`` + ``quaternion``."""

    header: Header = field(default_factory=Header)
    quaternion: Quaternion = field(default_factory=Quaternion)


# --- sensor_msgs ----------------------------------------------------------------------------

@final
@cdrv0
@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    """sensor_msgs/msg/JointState: ``name[]``, ``position[]`` [rad], ``velocity[]`` [rad/s],
    ``effort[]`` [N m]; the arrays are parallel (or empty)."""

    header: Header = field(default_factory=Header)
    name: sequence[str] = field(default_factory=list)
    position: sequence[float64] = field(default_factory=list)
    velocity: sequence[float64] = field(default_factory=list)
    effort: sequence[float64] = field(default_factory=list)


# --- diagnostic_msgs ------------------------------------------------------------------------

@final
@cdrv0
@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    """diagnostic_msgs/msg/KeyValue: string ``key`` and string ``value``."""

    key: str = ""
    value: str = ""


@final
@cdrv0
@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    """diagnostic_msgs/msg/DiagnosticStatus. ``level`` is a ``byte``: an int here, 1-byte
    ``bytes`` in rclpy (use ``conversions.status_level`` to read either)."""

    # Level constants as the .msg defines them (ints: this backend's representation of byte).
    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3

    level: byte = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


@final
@cdrv0
@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    """diagnostic_msgs/msg/DiagnosticArray: ``header`` + ``status[]``."""

    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


# --- rmw_dds_common: the graph-discovery messages (topic ros_discovery_info) ---------------

@final
@cdrv0
@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    """rmw_dds_common/msg/Gid (Jazzy): the 16-byte DDS GUID of an entity (``char[16]`` = uint8)."""

    data: array[uint8, 16] = field(default_factory=lambda: bytes(16))


@final
@cdrv0
@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    """rmw_dds_common/msg/NodeEntitiesInfo: one ROS node and the GUIDs of its readers/writers."""

    node_namespace: bounded_str[256] = ""
    node_name: bounded_str[256] = ""
    reader_gid_seq: sequence[Gid] = field(default_factory=list)
    writer_gid_seq: sequence[Gid] = field(default_factory=list)


@final
@cdrv0
@dataclass
class ParticipantEntitiesInfo(
    IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"
):
    """rmw_dds_common/msg/ParticipantEntitiesInfo: a DDS participant and the ROS nodes in it."""

    gid: Gid = field(default_factory=Gid)
    node_entities_info_seq: sequence[NodeEntitiesInfo] = field(default_factory=list)


ALL_MESSAGE_TYPES = (
    Time, Duration, Header, Float64, Point, Quaternion, PointStamped, QuaternionStamped,
    JointState, KeyValue, DiagnosticStatus, DiagnosticArray,
    Gid, NodeEntitiesInfo, ParticipantEntitiesInfo,
)
