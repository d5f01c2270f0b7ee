"""The ROS layer: an rclpy-shaped facade with two backends.

Node code imports this module as if it were rclpy::

    from nao_com_ik_ros import ros as rclpy
    from nao_com_ik_ros.ros import Node, QoSProfile, qos_profile_sensor_data
    from nao_com_ik_ros.ros.messages import JointState
    from nao_com_ik_ros.ros import conversions

With rclpy importable (and ``NAO_COM_IK_BACKEND`` not ``dds``) every name below *is*
rclpy's; otherwise it is the Cyclone DDS backend (``nao_com_ik_ros.ros.dds``), which speaks
the ROS 2 wire protocol. ``BACKEND`` says which ("rclpy" or "dds").
"""

from .backend import BACKEND, BACKEND_ENV_VAR, DDS, RCLPY

if BACKEND == RCLPY:
    from ._rclpy_backend import *  # noqa: F401,F403
else:
    from .dds import *  # noqa: F401,F403

# The names both backends provide (checked by the tests for each backend module).
__all__ = [
    "BACKEND", "BACKEND_ENV_VAR",
    # rclpy top level
    "init", "shutdown", "try_shutdown", "ok", "spin", "spin_once", "spin_until_future_complete",
    "get_global_executor", "get_default_context", "remove_ros_args", "exceptions",
    # entities
    "Context", "Node", "Publisher", "Subscription", "Timer",
    "SingleThreadedExecutor", "ExternalShutdownException", "NotInitializedException",
    "ROSInterruptException",
    # QoS
    "QoSProfile", "ReliabilityPolicy", "DurabilityPolicy", "HistoryPolicy", "LivelinessPolicy",
    "QoSPresetProfiles", "qos_profile_sensor_data", "qos_profile_system_default",
    "qos_profile_services_default", "qos_profile_parameters", "qos_profile_parameter_events",
    "qos_profile_action_status_default",
    # parameters, time, logging
    "Parameter", "ParameterDescriptor", "ParameterValue", "SetParametersResult",
    "Clock", "ClockType", "ROSClock", "Duration",
    "get_logger", "RcutilsLogger", "LoggingSeverity",
]

del DDS, RCLPY
