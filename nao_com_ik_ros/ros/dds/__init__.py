"""The DDS backend: the rclpy subset this package uses, on the PyPI ``cyclonedds`` package.

One module per concept: ``msg_types`` (IDL structs), ``type_support`` (names, REP 2011
hashes), ``qos``, ``names`` (expansion, remapping), ``arguments`` (``--ros-args``),
``parameters``, ``logging``, ``clock``, ``timer``, ``context`` (participant, init/shutdown),
``discovery`` (``ros_discovery_info``), ``node``, ``executors``.
"""

from __future__ import annotations

from typing import Optional, Sequence

from . import exceptions
from .arguments import remove_ros_args
from .clock import Clock, ClockType, Duration, ROSClock, Time
from .context import Context, get_default_context
from .exceptions import ExternalShutdownException, NotInitializedException, ROSInterruptException
from .executors import (
    SingleThreadedExecutor, get_global_executor, spin, spin_once, spin_until_future_complete,
)
from .logging import LoggingSeverity, RcutilsLogger, get_logger
from .node import Node, Publisher, Subscription
from .parameters import Parameter, ParameterDescriptor, ParameterValue, SetParametersResult
from .qos import (
    DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSPresetProfiles, QoSProfile,
    ReliabilityPolicy, qos_profile_action_status_default, qos_profile_best_available,
    qos_profile_parameter_events, qos_profile_parameters, qos_profile_sensor_data,
    qos_profile_services_default, qos_profile_system_default,
)
from .signals import SignalHandlerOptions, install_signal_handlers
from .timer import Timer


def init(*, args: Optional[Sequence[str]] = None, context: Optional[Context] = None,
         domain_id: Optional[int] = None, signal_handler_options: object = None) -> None:
    """Initialise ``context`` (default: the global one) from ``args`` (default: ``sys.argv``).

    ``domain_id`` overrides ``ROS_DOMAIN_ID``. As rclpy, SIGINT and SIGTERM handlers are
    installed (``signal_handler_options``: None = all) that shut the contexts down.
    """
    (get_default_context() if context is None else context).init(args, domain_id=domain_id)
    install_signal_handlers(signal_handler_options)


def shutdown(*, context: Optional[Context] = None, uninstall_handlers: Optional[bool] = None) -> None:
    """Shut ``context`` (default: the global one) down; RuntimeError if it is not running."""
    (get_default_context(shutting_down=True) if context is None else context).shutdown()


def try_shutdown(*, context: Optional[Context] = None, uninstall_handlers: Optional[bool] = None) -> None:
    """Shut down unless already shut down."""
    (get_default_context(shutting_down=True) if context is None else context).try_shutdown()


def ok(*, context: Optional[Context] = None) -> bool:
    """Whether ``context`` (default: the global one) is initialised and not shut down."""
    return (get_default_context() if context is None else context).ok()


__all__ = [
    "init", "shutdown", "try_shutdown", "ok", "spin", "spin_once", "spin_until_future_complete",
    "get_default_context", "get_global_executor", "Context",
    "Node", "Publisher", "Subscription", "Timer",
    "SingleThreadedExecutor", "ExternalShutdownException", "NotInitializedException",
    "ROSInterruptException", "exceptions",
    "QoSProfile", "ReliabilityPolicy", "DurabilityPolicy", "HistoryPolicy", "LivelinessPolicy",
    "QoSPresetProfiles", "qos_profile_sensor_data", "qos_profile_system_default",
    "qos_profile_services_default", "qos_profile_parameters", "qos_profile_parameter_events",
    "qos_profile_action_status_default", "qos_profile_best_available",
    "Parameter", "ParameterDescriptor", "ParameterValue", "SetParametersResult",
    "Clock", "ClockType", "ROSClock", "Duration", "Time",
    "get_logger", "RcutilsLogger", "LoggingSeverity", "remove_ros_args", "SignalHandlerOptions",
]
