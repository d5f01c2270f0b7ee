"""The ROS context: global arguments, domain id, and the one DDS participant of the process.

As rmw_cyclonedds does, a context owns one DDS DomainParticipant shared by all its nodes
(user data ``enclave=/;``), created with the first node, and the ``ros_discovery_info``
writer listing those nodes. ``ROS_DOMAIN_ID`` (default 0) picks the domain unless
``init(domain_id=...)`` does; Cyclone itself reads ``CYCLONEDDS_URI``.
"""

from __future__ import annotations

import atexit
import os
import sys
import threading
import weakref
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from cyclonedds.core import DDSException, Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.topic import Topic

from . import logging as ros_logging
from .arguments import RosArguments, parse_ros_arguments
from .discovery import GraphPresence, NodeEntities
from .entities import delete_entity

DOMAIN_ID_ENV_VAR = "ROS_DOMAIN_ID"
MAX_DOMAIN_ID = 232  # higher ids give UDP ports above 65535 with the default port mapping


def domain_id_from_environment() -> int:
    """``ROS_DOMAIN_ID`` as an int (0 when unset or empty)."""
    text = os.environ.get(DOMAIN_ID_ENV_VAR, "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{DOMAIN_ID_ENV_VAR}={text!r} is not an integer") from None
    return value


class Context:
    """Like ``rclpy.context.Context``: ``init()`` once, ``ok()`` until ``shutdown()``."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._initialized = False
        self._shut_down = False
        self._arguments = RosArguments()
        self._domain_id = 0
        self._participant: Optional[DomainParticipant] = None
        self._graph: Optional[GraphPresence] = None
        self._topics: Dict[Tuple[str, type], Topic] = {}
        self._nodes: List[Any] = []
        self._shutdown_callbacks: List[Callable[[], None]] = []
        _live_contexts.add(self)

    # --- rclpy API ---------------------------------------------------------------------------
    def init(self, args: Optional[Sequence[str]] = None, *, initialize_logging: bool = True,
             domain_id: Optional[int] = None) -> None:
        """Parse the global ROS arguments (``sys.argv`` when ``args`` is None) and pick the domain."""
        with self._lock:
            if self._initialized:
                raise RuntimeError("Context.init() must only be called once")
            arguments = parse_ros_arguments(sys.argv if args is None else args)
            chosen = domain_id_from_environment() if domain_id is None else int(domain_id)
            if not 0 <= chosen <= MAX_DOMAIN_ID:
                raise ValueError(f"domain id {chosen} is outside 0..{MAX_DOMAIN_ID}")
            self._arguments = arguments
            self._domain_id = chosen
            self._initialized = True
        if initialize_logging:
            ros_logging.apply_log_levels(arguments.log_levels)

    def ok(self) -> bool:
        with self._lock:
            return self._initialized and not self._shut_down

    def shutdown(self) -> None:
        """Shut the context down: wake executors, delete the participant and everything in it."""
        self._shutdown(close_dds=True)

    def _shutdown(self, *, close_dds: bool) -> None:
        with self._lock:
            if not self.ok():
                raise RuntimeError("Context must be initialized and not yet shut down to shut down")
            self._shut_down = True
            callbacks = list(self._shutdown_callbacks)
            self._shutdown_callbacks.clear()
        for callback in callbacks:
            callback()
        if close_dds:
            self._close_dds()

    def _shutdown_from_signal_handler(self) -> None:
        """Stop the context without deleting DDS entities.

        A signal handler runs between two bytecodes of the main thread, possibly while that
        thread holds a lock a Cyclone listener thread waits for; deleting a reader then would
        wait for that listener forever. The entities go when the last node is destroyed, or
        at exit.
        """
        with self._lock:
            if not self.ok():
                return
        self._shutdown(close_dds=False)

    def try_shutdown(self) -> None:
        """Shut down unless already shut down (or never initialised)."""
        with self._lock:
            if not self.ok():
                return
        self.shutdown()

    def on_shutdown(self, callback: Callable[[], None]) -> None:
        """Call ``callback`` (no arguments) when the context shuts down."""
        with self._lock:
            if self._shut_down:
                run_now = True
            else:
                self._shutdown_callbacks.append(callback)
                run_now = False
        if run_now:
            callback()

    def get_domain_id(self) -> int:
        return self._domain_id

    # --- for nodes ----------------------------------------------------------------------------
    @property
    def arguments(self) -> RosArguments:
        """The global ROS arguments given to ``init``."""
        return self._arguments

    def participant(self) -> DomainParticipant:
        """The context's DDS participant, created on first use."""
        with self._lock:
            if not self.ok():
                raise RuntimeError("the context is not initialised or has been shut down")
            if self._participant is None:
                enclave = self._arguments.enclave or "/"
                qos = Qos(Policy.Userdata(data=f"enclave={enclave};".encode("utf-8")))
                try:
                    participant = DomainParticipant(self._domain_id, qos=qos)
                except DDSException as error:
                    uri = os.environ.get("CYCLONEDDS_URI", "")
                    raise RuntimeError(
                        f"cannot create a DDS participant on domain {self._domain_id} ({error}); "
                        f"check CYCLONEDDS_URI={uri!r}" if uri else
                        f"cannot create a DDS participant on domain {self._domain_id} ({error})"
                    ) from error
                self._participant = participant
                self._graph = GraphPresence(participant)
            return self._participant

    def topic(self, dds_topic_name: str, msg_type: type) -> Topic:
        """One Topic entity per (name, type) in the participant, shared by readers and writers."""
        with self._lock:
            key = (dds_topic_name, msg_type)
            topic = self._topics.get(key)
            if topic is None:
                topic = self._topics[key] = Topic(self.participant(), dds_topic_name, msg_type)
            return topic

    def add_node(self, node: Any) -> None:
        with self._lock:
            self._nodes.append(node)
        self.graph_changed()

    def remove_node(self, node: Any) -> None:
        with self._lock:
            if node in self._nodes:
                self._nodes.remove(node)
            close_now = self._shut_down and not self._nodes
        if close_now:
            self._close_dds()  # shut down by a signal: the last node is gone
        else:
            self.graph_changed()

    def graph_changed(self) -> None:
        """Republish ``ros_discovery_info`` with the current nodes and endpoints."""
        with self._lock:
            if self._graph is None or self._shut_down:
                return
            entries: List[NodeEntities] = [node._graph_entities() for node in self._nodes]
            self._graph.publish(entries)

    @property
    def graph_presence(self) -> Optional[GraphPresence]:
        return self._graph

    def _close_dds(self) -> None:
        """Delete the participant and every entity in it (idempotent)."""
        with self._lock:
            if self._participant is None:
                return
            nodes = list(self._nodes)
        for node in nodes:
            node._release_dds_entities()
        with self._lock:
            if self._graph is not None:
                self._graph.close()
                self._graph = None
            for topic in self._topics.values():
                delete_entity(topic)
            self._topics.clear()
            delete_entity(self._participant)
            self._participant = None


_live_contexts: "weakref.WeakSet[Context]" = weakref.WeakSet()
_default_context: Optional[Context] = None
_default_context_lock = threading.Lock()


def get_default_context(*, shutting_down: bool = False) -> Context:
    """The process-wide default context; a new one after the previous was shut down (as rclpy)."""
    global _default_context
    with _default_context_lock:
        if _default_context is None:
            _default_context = Context()
        context = _default_context
        if shutting_down:
            _default_context = None
        return context


def _delete_participants_at_exit() -> None:
    # Delete DDS entities while Python still runs: Cyclone's own exit handler would run after
    # the interpreter is gone and its receive threads must not call Python listeners then.
    for context in list(_live_contexts):
        try:
            context.try_shutdown()
            context._close_dds()
        except Exception:  # noqa: BLE001 - best effort at exit
            pass


atexit.register(_delete_participants_at_exit)
