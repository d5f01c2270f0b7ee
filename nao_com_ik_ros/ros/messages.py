"""The ROS message classes of the selected backend, under their ROS names.

rclpy backend: the real ``sensor_msgs.msg.JointState`` etc. DDS backend: the equivalent
XCDR1 IDL structs of ``nao_com_ik_ros.ros.dds.msg_types``. Both construct the same way
(``JointState()``, ``JointState(name=[...])``, ``msg.header.stamp.sec``); field *values*
differ slightly (rclpy: ``array.array('d')`` for float64[], 1-byte ``bytes`` for ``byte``),
which ``nao_com_ik_ros.ros.conversions`` hides.
"""

from .backend import BACKEND, RCLPY

if BACKEND == RCLPY:
    from builtin_interfaces.msg import Duration, Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point, PointStamped, Quaternion, QuaternionStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Header
else:
    from .dds.msg_types import (  # noqa: F401
        DiagnosticArray, DiagnosticStatus, Duration, Float64, Header, JointState, KeyValue,
        Point, PointStamped, Quaternion, QuaternionStamped, Time,
    )

__all__ = [
    "Time", "Duration", "Header", "Float64", "Point", "Quaternion", "PointStamped",
    "QuaternionStamped", "JointState", "KeyValue", "DiagnosticStatus", "DiagnosticArray",
]
