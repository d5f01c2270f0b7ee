"""The facade's names taken from a real ROS 2 (Jazzy) rclpy installation, nothing more.

Only documented rclpy / rcl_interfaces imports live here; the facade re-exports them.
"""

from rcl_interfaces.msg import ParameterDescriptor, ParameterValue, SetParametersResult
from rclpy import (
    exceptions, get_global_executor, init, ok, shutdown, spin, spin_once,
    spin_until_future_complete, try_shutdown,
)
from rclpy.clock import Clock, ClockType, ROSClock
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.exceptions import NotInitializedException, ROSInterruptException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.logging import LoggingSeverity, get_logger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSPresetProfiles, QoSProfile,
    ReliabilityPolicy, qos_profile_action_status_default, qos_profile_parameter_events,
    qos_profile_parameters, qos_profile_sensor_data, qos_profile_services_default,
    qos_profile_system_default,
)
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rclpy.utilities import get_default_context, remove_ros_args
