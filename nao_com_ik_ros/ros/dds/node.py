"""``Node``, ``Publisher`` and ``Subscription`` with rclpy's names and signatures, on Cyclone DDS.

Names resolve as in rcl (``~/x`` -> ``<ns>/<node>/x``, relative -> ``<ns>/x``, then remaps);
a ROS topic ``/a/b`` is the DDS topic ``rt/a/b``; every reader and writer carries
``typehash=RIHS01_...;`` in its USER_DATA; all endpoints of all nodes of a context live in
the context's single participant and are announced on ``ros_discovery_info``.

Threading: DDS listener callbacks (Cyclone's threads) only flag a subscription as having
data and wake the executor; user callbacks run in the thread that spins.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

from cyclonedds.core import Listener
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader

from ..type_hash import user_data_for_type_hash
from . import logging as ros_logging
from .arguments import RosArguments, parse_ros_arguments
from .clock import S_TO_NS, Clock, ClockType, ROSClock
from .context import Context, get_default_context
from .discovery import NodeEntities
from .entities import delete_entity
from .exceptions import (
    InvalidParameterException, InvalidParameterTypeException, InvalidParameterValueException,
    NotInitializedException, ParameterAlreadyDeclaredException, ParameterImmutableException,
    ParameterNotDeclaredException, ParameterUninitializedException,
)
from .names import (
    dds_topic_name, expand_topic_name, normalize_namespace, remap_namespace, remap_node_name,
    remap_topic_name, validate_node_name,
)
from .parameters import (
    Parameter, ParameterDescriptor, SetParametersResult, coerce_to_declared_type,
)
from .qos import QoSProfile, as_qos_profile, to_cyclone_qos
from .timer import Timer
from .type_support import type_support_for


class Publisher:
    """A ROS publisher: ``publish(msg)``, ``topic_name``, ``get_subscription_count()``."""

    def __init__(self, node: "Node", msg_type: type, topic_name: str, qos_profile: QoSProfile,
                 writer: DataWriter) -> None:
        self.msg_type = msg_type
        self.qos_profile = qos_profile
        self._topic_name = topic_name
        self._node_ref = weakref.ref(node)
        self._writer: Optional[DataWriter] = writer
        self._guid = writer.guid

    @property
    def topic_name(self) -> str:
        """The fully resolved ROS topic name (after remapping), e.g. ``/nao_sim/com``."""
        return self._topic_name

    @property
    def topic(self) -> str:
        return self._topic_name

    @property
    def handle(self) -> Optional[DataWriter]:
        return self._writer

    @property
    def guid(self) -> Any:
        """The DDS GUID of the writer (uuid.UUID)."""
        return self._guid

    def publish(self, msg: Any) -> None:
        """Send ``msg`` (an instance of ``msg_type``, or its serialized CDR bytes).

        After the context has shut down (Ctrl-C / SIGTERM in the middle of a callback) the
        message is dropped silently; publishing on a destroyed publisher is an error.
        """
        node = self._node_ref()
        if node is not None and not node.context.ok():
            return
        writer = self._writer
        if writer is None:
            raise RuntimeError(f"publisher on {self._topic_name} has been destroyed")
        if isinstance(msg, (bytes, bytearray, memoryview)):
            msg = self.msg_type.deserialize(bytes(msg))
        elif not isinstance(msg, self.msg_type):
            raise TypeError(f"publisher on {self._topic_name} takes {self.msg_type.__name__}, "
                            f"got {type(msg).__name__}")
        writer.write(msg)

    def get_subscription_count(self) -> int:
        """Number of matched DDS readers (local and remote)."""
        writer = self._writer
        return 0 if writer is None else int(writer.get_publication_matched_status().current_count)

    def destroy(self) -> None:
        node = self._node_ref()
        if node is not None:
            node.destroy_publisher(self)
        else:
            self._release()

    def _release(self) -> None:
        writer, self._writer = self._writer, None
        delete_entity(writer)

    def __repr__(self) -> str:
        return f"Publisher({self.msg_type.__name__}, {self._topic_name!r})"


class Subscription:
    """A ROS subscription; its ``callback(msg)`` runs in the spinning thread."""

    def __init__(self, node: "Node", msg_type: type, topic_name: str,
                 callback: Callable[[Any], None], qos_profile: QoSProfile) -> None:
        self.msg_type = msg_type
        self.callback = callback
        self.qos_profile = qos_profile
        self._topic_name = topic_name
        self._node_ref = weakref.ref(node)
        self._reader: Optional[DataReader] = None
        self._guid: Any = None
        # Set from Cyclone's listener thread; cleared by the executor before each take.
        self._has_data = threading.Event()

    def _attach(self, reader: DataReader) -> None:
        self._reader = reader
        self._guid = reader.guid

    @property
    def topic_name(self) -> str:
        """The fully resolved ROS topic name (after remapping)."""
        return self._topic_name

    @property
    def handle(self) -> Optional[DataReader]:
        return self._reader

    @property
    def guid(self) -> Any:
        """The DDS GUID of the reader (uuid.UUID)."""
        return self._guid

    def get_publisher_count(self) -> int:
        """Number of matched DDS writers (local and remote)."""
        reader = self._reader
        return 0 if reader is None else int(reader.get_subscription_matched_status().current_count)

    def destroy(self) -> None:
        node = self._node_ref()
        if node is not None:
            node.destroy_subscription(self)
        else:
            self._release()

    # Called by Cyclone (a DDS thread, or the writer's thread for local delivery).
    def _on_data_available(self, _reader: Any) -> None:
        try:
            self._has_data.set()
            node = self._node_ref()
            if node is not None:
                node._wake_executor()
        except Exception:  # noqa: BLE001 - never let an exception escape into C
            pass

    def _is_ready(self) -> bool:
        return self._reader is not None and self._has_data.is_set()

    def _execute(self) -> None:
        """Take one sample and deliver it (rclpy's executors run one message per callback)."""
        reader = self._reader
        if reader is None:
            return
        # Clear before taking: data arriving during the take sets the flag again.
        self._has_data.clear()
        try:
            samples = reader.take(N=1)
        except Exception:  # noqa: BLE001 - reader deleted under us at shutdown
            return
        if not samples:
            return
        self._has_data.set()  # there may be more; the next take tells
        sample = samples[0]
        if not getattr(getattr(sample, "sample_info", None), "valid_data", True):
            return  # a dispose / no-writers notification, not a message
        if hasattr(sample, "sample_info"):
            try:
                del sample.sample_info  # keep received messages plain, like rclpy's
            except AttributeError:
                pass
        self.callback(sample)

    def _release(self) -> None:
        reader, self._reader = self._reader, None
        self._has_data.clear()
        delete_entity(reader)

    def __repr__(self) -> str:
        return f"Subscription({self.msg_type.__name__}, {self._topic_name!r})"


ParameterInput = Union[Tuple[str], Tuple[str, Any], Tuple[str, Any, ParameterDescriptor]]


class Node:
    """A ROS 2 node, constructed and used like ``rclpy.node.Node``."""

    PARAM_REL_TOL = 1e-6

    def __init__(
        self,
        node_name: str,
        *,
        context: Optional[Context] = None,
        cli_args: Optional[Sequence[str]] = None,
        namespace: Optional[str] = None,
        use_global_arguments: bool = True,
        enable_rosout: bool = True,
        start_parameter_services: bool = True,
        parameter_overrides: Optional[List[Parameter]] = None,
        allow_undeclared_parameters: bool = False,
        automatically_declare_parameters_from_overrides: bool = False,
        enable_logger_service: bool = False,
    ) -> None:
        self._context = get_default_context() if context is None else context
        if not self._context.ok():
            raise NotInitializedException("cannot create node")
        self._lock = threading.RLock()
        self._publishers: List[Publisher] = []
        self._subscriptions: List[Subscription] = []
        self._timers: List[Timer] = []
        self._executor_ref: Optional["weakref.ReferenceType[Any]"] = None
        self._destroyed = False

        # As in rcl, only what follows "--ros-args" in cli_args is for ROS.
        self._local_arguments: RosArguments = parse_ros_arguments(cli_args)
        argument_sets = [self._local_arguments]
        if use_global_arguments:
            argument_sets.append(self._context.arguments)
        self._remap_rules = [rule for args in argument_sets for rule in args.remap_rules]

        validate_node_name(node_name)
        namespace = normalize_namespace(namespace)
        self._name = remap_node_name(self._remap_rules, node_name)
        self._namespace = remap_namespace(self._remap_rules, node_name, namespace)

        self._logger = ros_logging.get_logger(self.get_fully_qualified_name().lstrip("/").replace("/", "."))
        self._clock = ROSClock()

        # Parameters: overrides from global then node-local args, then the constructor's.
        self._allow_undeclared_parameters = allow_undeclared_parameters
        self._parameters: Dict[str, Parameter] = {}
        self._descriptors: Dict[str, ParameterDescriptor] = {}
        self._uninitialized: set = set()
        self._on_set_callbacks: List[Callable[[List[Parameter]], SetParametersResult]] = []
        override_values: Dict[str, Any] = {}
        for args in reversed(argument_sets):  # global first, so local wins
            override_values.update(args.parameter_overrides.for_node(self.get_fully_qualified_name()))
        for parameter in parameter_overrides or []:
            override_values[parameter.name] = parameter.value
        self._parameter_overrides = override_values

        self._context.participant()  # the node's DDS presence starts now, as in rmw
        self.declare_parameter("use_sim_time", False)
        if self.get_parameter("use_sim_time").value:
            self._logger.warning("use_sim_time is not supported by the DDS backend; using system time")
        if automatically_declare_parameters_from_overrides:
            for name, value in override_values.items():
                if not self.has_parameter(name):
                    self.declare_parameter(name, value)
        self._context.add_node(self)

    # --- identity ---------------------------------------------------------------------------
    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace

    def get_fully_qualified_name(self) -> str:
        return ("" if self._namespace == "/" else self._namespace) + "/" + self._name

    def get_logger(self) -> ros_logging.RcutilsLogger:
        return self._logger

    def get_clock(self) -> Clock:
        """The node's ROS clock (system time here); ``now().to_msg()`` gives a header stamp."""
        return self._clock

    @property
    def context(self) -> Context:
        return self._context

    @property
    def handle(self) -> Any:
        return self._context.participant() if not self._destroyed else None

    @property
    def publishers(self) -> Iterator[Publisher]:
        return iter(list(self._publishers))

    @property
    def subscriptions(self) -> Iterator[Subscription]:
        return iter(list(self._subscriptions))

    @property
    def timers(self) -> Iterator[Timer]:
        return iter(list(self._timers))

    @property
    def executor(self) -> Optional[Any]:
        return None if self._executor_ref is None else self._executor_ref()

    @executor.setter
    def executor(self, new_executor: Optional[Any]) -> None:
        current = self.executor
        if current is new_executor:
            return
        if current is not None:
            current.remove_node(self)
        if new_executor is None:
            self._executor_ref = None
        else:
            self._executor_ref = weakref.ref(new_executor)
            new_executor.add_node(self)

    def _wake_executor(self) -> None:
        executor = self.executor
        if executor is not None:
            executor.wake()

    # --- names ------------------------------------------------------------------------------
    def resolve_topic_name(self, topic: str, *, only_expand: bool = False) -> str:
        """The absolute ROS name ``topic`` refers to for this node (remapped unless only_expand)."""
        expanded = expand_topic_name(topic, self._name, self._namespace)
        if only_expand:
            return expanded
        return remap_topic_name(self._remap_rules, expanded, self._name, self._namespace)

    # --- publishers / subscriptions / timers --------------------------------------------
    def create_publisher(self, msg_type: type, topic: str, qos_profile: Union[QoSProfile, int],
                         *, callback_group: Any = None, event_callbacks: Any = None,
                         qos_overriding_options: Any = None, publisher_class: Any = None) -> Publisher:
        """Create a publisher of ``msg_type`` on ``topic`` (relative, ``~/`` or absolute)."""
        self._check_alive()
        profile = as_qos_profile(qos_profile)
        support = type_support_for(msg_type)
        ros_name = self.resolve_topic_name(topic)
        dds_topic = self._context.topic(
            dds_topic_name(ros_name, avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions),
            msg_type)
        writer = DataWriter(
            self._context.participant(), dds_topic,
            qos=to_cyclone_qos(profile, is_writer=True,
                               user_data=user_data_for_type_hash(support.type_hash)))
        publisher = Publisher(self, msg_type, ros_name, profile, writer)
        with self._lock:
            self._publishers.append(publisher)
        self._context.graph_changed()
        return publisher

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: Union[QoSProfile, int], *, callback_group: Any = None,
                            event_callbacks: Any = None, qos_overriding_options: Any = None,
                            raw: bool = False) -> Subscription:
        """Subscribe ``callback(msg)`` to ``topic``; called from the executor's thread."""
        self._check_alive()
        if raw:
            raise NotImplementedError("raw subscriptions are not supported by the DDS backend")
        profile = as_qos_profile(qos_profile)
        support = type_support_for(msg_type)
        ros_name = self.resolve_topic_name(topic)
        dds_topic = self._context.topic(
            dds_topic_name(ros_name, avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions),
            msg_type)
        subscription = Subscription(self, msg_type, ros_name, callback, profile)
        reader = DataReader(
            self._context.participant(), dds_topic,
            qos=to_cyclone_qos(profile, is_writer=False,
                               user_data=user_data_for_type_hash(support.type_hash)),
            listener=Listener(on_data_available=subscription._on_data_available))
        subscription._attach(reader)
        with self._lock:
            self._subscriptions.append(subscription)
        self._context.graph_changed()
        # Transient-local history may already be waiting.
        subscription._on_data_available(reader)
        return subscription

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None],
                     callback_group: Any = None, clock: Any = None, autostart: bool = True) -> Timer:
        """Call ``callback()`` every ``timer_period_sec`` seconds (monotonic clock)."""
        self._check_alive()
        period_ns = int(float(timer_period_sec) * S_TO_NS)
        timer = Timer(callback, period_ns, autostart=autostart, on_change=self._wake_executor)
        with self._lock:
            self._timers.append(timer)
        self._wake_executor()
        return timer

    def destroy_publisher(self, publisher: Publisher) -> bool:
        return self._destroy_endpoint(publisher, self._publishers)

    def destroy_subscription(self, subscription: Subscription) -> bool:
        return self._destroy_endpoint(subscription, self._subscriptions)

    def _destroy_endpoint(self, endpoint: Any, endpoints: list) -> bool:
        """Remove a publisher or subscription of this node and tell the graph (False if not ours)."""
        with self._lock:
            if endpoint not in endpoints:
                return False
            endpoints.remove(endpoint)
        endpoint._release()
        self._context.graph_changed()
        return True

    def destroy_timer(self, timer: Timer) -> bool:
        with self._lock:
            if timer not in self._timers:
                return False
            self._timers.remove(timer)
        timer.destroy()
        return True

    def destroy_node(self) -> None:
        """Destroy all entities of the node and leave the graph (safe to call twice)."""
        if self._destroyed:
            return
        self._destroyed = True
        executor = self.executor
        if executor is not None:
            executor.remove_node(self)
        self._release_dds_entities()
        with self._lock:
            self._publishers.clear()
            self._subscriptions.clear()
            for timer in self._timers:
                timer.destroy()
            self._timers.clear()
        self._context.remove_node(self)

    def _release_dds_entities(self) -> None:
        with self._lock:
            publishers, subscriptions = list(self._publishers), list(self._subscriptions)
        for subscription in subscriptions:
            subscription._release()
        for publisher in publishers:
            publisher._release()

    def _check_alive(self) -> None:
        if self._destroyed:
            raise RuntimeError(f"node {self.get_fully_qualified_name()} has been destroyed")
        if not self._context.ok():
            raise NotInitializedException("the node's context has been shut down")

    def _graph_entities(self) -> NodeEntities:
        with self._lock:
            return NodeEntities(
                namespace=self._namespace, name=self._name,
                reader_guids=[s.guid for s in self._subscriptions if s.guid is not None],
                writer_guids=[p.guid for p in self._publishers if p.guid is not None])

    # --- parameters -------------------------------------------------------------------------
    def declare_parameter(self, name: str, value: Any = None,
                          descriptor: Optional[ParameterDescriptor] = None,
                          ignore_override: bool = False) -> Parameter:
        """Declare ``name`` with a default ``value`` (or a ``Parameter.Type`` to require an override).

        The type is the default's; an override of the same type replaces the default. An
        int override of a float parameter is accepted as a float (``-p rate:=50``).
        """
        return self.declare_parameters("", [(name, value, descriptor or ParameterDescriptor())],
                                       ignore_override)[0]

    def declare_parameters(self, namespace: str, parameters: List[ParameterInput],
                           ignore_override: bool = False) -> List[Parameter]:
        """Declare several parameters named ``namespace.name`` (``namespace`` may be '')."""
        declared: List[Parameter] = []
        for entry in parameters:
            if not isinstance(entry, tuple) or not 1 <= len(entry) <= 3:
                raise TypeError("each parameter must be a tuple (name[, value[, descriptor]])")
            short_name = entry[0]
            value = entry[1] if len(entry) > 1 else None
            descriptor = entry[2] if len(entry) > 2 and entry[2] is not None else ParameterDescriptor()
            if not isinstance(short_name, str) or not short_name:
                raise InvalidParameterException(short_name)
            name = f"{namespace}.{short_name}" if namespace else short_name
            declared.append(self._declare_one(name, value, descriptor, ignore_override))
        return declared

    def _declare_one(self, name: str, value: Any, descriptor: ParameterDescriptor,
                     ignore_override: bool) -> Parameter:
        if name in self._parameters:
            raise ParameterAlreadyDeclaredException(name)
        if isinstance(value, Parameter.Type):
            declared_type, default = value, None
        else:
            default = value.value if isinstance(value, Parameter) else value
            try:
                declared_type = Parameter.Type.from_parameter_value(default)
            except TypeError as error:
                raise InvalidParameterValueException(name, default, str(error)) from None
        has_override = not ignore_override and name in self._parameter_overrides
        uninitialized = False
        if has_override:
            raw = self._parameter_overrides[name]
            if descriptor.dynamic_typing or declared_type == Parameter.Type.NOT_SET:
                final = raw
            else:
                accepted, final = coerce_to_declared_type(declared_type, raw)
                if not accepted:
                    raise InvalidParameterTypeException(_loose_parameter(name, raw), declared_type.name)
        else:
            final = default
            uninitialized = isinstance(value, Parameter.Type) and value != Parameter.Type.NOT_SET
        try:
            parameter = Parameter(name, value=final) if not uninitialized else Parameter(name, declared_type)
        except (TypeError, ValueError) as error:
            raise InvalidParameterValueException(name, final, str(error)) from None
        if not uninitialized:
            result = self._run_on_set_callbacks([parameter])
            if not result.successful:
                raise InvalidParameterValueException(name, final, result.reason)
        descriptor.name = name
        descriptor.type = int(declared_type if declared_type != Parameter.Type.NOT_SET else parameter.type_)
        self._descriptors[name] = descriptor
        self._parameters[name] = parameter
        if uninitialized:
            self._uninitialized.add(name)
        return parameter

    def undeclare_parameter(self, name: str) -> None:
        if name not in self._parameters:
            raise ParameterNotDeclaredException(name)
        if self._descriptors[name].read_only:
            raise ParameterImmutableException(name)
        del self._parameters[name]
        del self._descriptors[name]
        self._uninitialized.discard(name)

    def has_parameter(self, name: str) -> bool:
        return name in self._parameters

    def get_parameter(self, name: str) -> Parameter:
        """The declared parameter ``name`` (``.value``, ``.type_``, ``.name``)."""
        if name in self._uninitialized:
            raise ParameterUninitializedException(name)
        if name in self._parameters:
            return self._parameters[name]
        if self._allow_undeclared_parameters:
            return Parameter(name, Parameter.Type.NOT_SET, None)
        raise ParameterNotDeclaredException(name)

    def get_parameter_or(self, name: str, alternative_value: Optional[Parameter] = None) -> Parameter:
        if name in self._parameters and name not in self._uninitialized:
            return self._parameters[name]
        return Parameter(name, Parameter.Type.NOT_SET, None) if alternative_value is None else alternative_value

    def get_parameters(self, names: List[str]) -> List[Parameter]:
        return [self.get_parameter(name) for name in names]

    def get_parameters_by_prefix(self, prefix: str) -> Dict[str, Parameter]:
        """Parameters named ``prefix.rest``, keyed by ``rest`` (all parameters for '')."""
        dotted = prefix + "." if prefix else ""
        return {name[len(dotted):]: p for name, p in self._parameters.items()
                if name.startswith(dotted) and name not in self._uninitialized}

    def get_parameter_overrides(self) -> Dict[str, Parameter]:
        return {name: _loose_parameter(name, value) for name, value in self._parameter_overrides.items()}

    def describe_parameter(self, name: str) -> ParameterDescriptor:
        if name not in self._descriptors:
            raise ParameterNotDeclaredException(name)
        return self._descriptors[name]

    def set_parameters(self, parameter_list: List[Parameter]) -> List[SetParametersResult]:
        """Set each parameter separately; undeclared ones raise unless undeclared are allowed."""
        return [self.set_parameters_atomically([parameter]) for parameter in parameter_list]

    def set_parameters_atomically(self, parameter_list: List[Parameter]) -> SetParametersResult:
        """Set all or none of the parameters (after the on-set callbacks accept them)."""
        checked: List[Parameter] = []
        for parameter in parameter_list:
            name = parameter.name
            if name not in self._parameters:
                if not self._allow_undeclared_parameters:
                    raise ParameterNotDeclaredException(name)
                checked.append(parameter)
                continue
            descriptor = self._descriptors[name]
            if descriptor.read_only:
                return SetParametersResult(successful=False,
                                           reason=f"Trying to set a read-only parameter: {name}.")
            if not descriptor.dynamic_typing and descriptor.type != Parameter.Type.NOT_SET:
                accepted, value = coerce_to_declared_type(Parameter.Type(descriptor.type), parameter.value)
                if not accepted:
                    return SetParametersResult(
                        successful=False,
                        reason=f"Wrong parameter type, expected '{Parameter.Type(descriptor.type).name}'"
                               f" got '{parameter.type_.name}'")
                parameter = Parameter(name, value=value)
            checked.append(parameter)
        result = self._run_on_set_callbacks(checked)
        if not result.successful:
            return result
        for parameter in checked:
            if parameter.name not in self._descriptors:
                self._descriptors[parameter.name] = ParameterDescriptor(
                    name=parameter.name, type=int(parameter.type_), dynamic_typing=True)
            self._parameters[parameter.name] = parameter
            self._uninitialized.discard(parameter.name)
        return SetParametersResult(successful=True)

    def add_on_set_parameters_callback(
            self, callback: Callable[[List[Parameter]], SetParametersResult]) -> Callable:
        """Validate parameter changes; the most recently added callback runs first."""
        self._on_set_callbacks.insert(0, callback)
        return callback

    def remove_on_set_parameters_callback(
            self, callback: Callable[[List[Parameter]], SetParametersResult]) -> None:
        self._on_set_callbacks.remove(callback)

    def _run_on_set_callbacks(self, parameters: List[Parameter]) -> SetParametersResult:
        for callback in self._on_set_callbacks:
            result = callback(parameters)
            if not result.successful:
                return result
        return SetParametersResult(successful=True)

    def __repr__(self) -> str:
        return f"Node({self.get_fully_qualified_name()!r})"


def _loose_parameter(name: str, value: Any) -> Parameter:
    """A Parameter for reporting a raw override value, whatever its type."""
    try:
        return Parameter(name, value=value)
    except (TypeError, ValueError):
        return Parameter(name, Parameter.Type.STRING, str(value))


__all__ = ["Node", "Publisher", "Subscription", "Timer", "ClockType"]
