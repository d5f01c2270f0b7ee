"""``SingleThreadedExecutor`` and the ``spin`` / ``spin_once`` helpers, as in rclpy.

The executor sleeps on a condition variable until the next timer is due, a subscription
gets data (Cyclone's listener wakes it), the node set or a timer changes, or the context
shuts down: no polling. ``spin_once`` runs at most one callback, like rclpy; due timers
are served before subscriptions. The wait is interruptible, so Ctrl-C raises
KeyboardInterrupt promptly in the main thread.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections import deque
from typing import Any, Callable, Deque, List, Optional

from .clock import S_TO_NS
from .context import Context, get_default_context
from .exceptions import ExternalShutdownException


class SingleThreadedExecutor:
    """Runs the callbacks of its nodes one at a time in the thread that calls ``spin*``."""

    def __init__(self, *, context: Optional[Context] = None) -> None:
        self._context = get_default_context() if context is None else context
        self._nodes: List[Any] = []
        self._nodes_lock = threading.RLock()
        # Reentrant: a signal handler in this thread may shut the context down (and so wake
        # this executor) while the thread holds the lock.
        self._wakeup = threading.Condition(threading.RLock())
        self._wake_pending = False
        self._ready: Deque[Callable[[], None]] = deque()
        self._is_shutdown = False
        self_ref = weakref.ref(self)

        def wake_on_shutdown() -> None:
            executor = self_ref()
            if executor is not None:
                executor.wake()

        self._context.on_shutdown(wake_on_shutdown)

    @property
    def context(self) -> Context:
        return self._context

    # --- nodes ------------------------------------------------------------------------------
    def add_node(self, node: Any) -> bool:
        """Add ``node``; False when it is already here."""
        with self._nodes_lock:
            if node in self._nodes:
                return False
            self._nodes.append(node)
        node.executor = self
        self.wake()
        return True

    def remove_node(self, node: Any) -> None:
        with self._nodes_lock:
            if node not in self._nodes:
                return
            self._nodes.remove(node)
            # Work already queued for this node must not run after it left.
            self._ready.clear()
        if node.executor is self:
            node.executor = None
        self.wake()

    def get_nodes(self) -> List[Any]:
        with self._nodes_lock:
            return list(self._nodes)

    # --- waking -------------------------------------------------------------------------------
    def wake(self) -> None:
        """Make a waiting ``spin_once`` re-examine timers and subscriptions (any thread)."""
        with self._wakeup:
            self._wake_pending = True
            self._wakeup.notify_all()

    # --- spinning ---------------------------------------------------------------------------
    def spin(self) -> None:
        """Execute callbacks until the context or this executor is shut down."""
        while self._context.ok() and not self._is_shutdown:
            self.spin_once()

    def spin_once(self, timeout_sec: Optional[float] = None) -> None:
        """Wait up to ``timeout_sec`` [s] (None: forever) for work, then run one callback."""
        handler = self._wait_for_ready_callback(timeout_sec)
        if handler is not None:
            handler()

    def spin_until_future_complete(self, future: Any, timeout_sec: Optional[float] = None) -> None:
        """Spin until ``future.done()`` (any object with ``done()``) or the timeout [s]."""
        deadline = None if timeout_sec is None else time.monotonic() + timeout_sec
        while self._context.ok() and not self._is_shutdown and not future.done():
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                return
            self.spin_once(timeout_sec=remaining)

    def spin_once_until_future_complete(self, future: Any, timeout_sec: Optional[float] = None) -> None:
        self.spin_once(timeout_sec)

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        """Stop spinning and drop all nodes; True (there are no worker threads to wait for)."""
        self._is_shutdown = True
        for node in self.get_nodes():
            self.remove_node(node)
        self.wake()
        return True

    def _collect_ready(self, now_ns: int) -> Optional[int]:
        """Queue due timers then subscriptions with data; return the next timer due time [ns]."""
        next_due: Optional[int] = None
        due_timers: List[Callable[[], None]] = []
        ready_subscriptions: List[Callable[[], None]] = []
        for node in self.get_nodes():
            for timer in node.timers:
                due = timer.next_call_ns
                if due is None:
                    continue
                if due <= now_ns:
                    due_timers.append(timer._execute)
                elif next_due is None or due < next_due:
                    next_due = due
            for subscription in node.subscriptions:
                if subscription._is_ready():
                    ready_subscriptions.append(subscription._execute)
        self._ready.extend(due_timers)
        self._ready.extend(ready_subscriptions)
        return next_due

    def _wait_for_ready_callback(self, timeout_sec: Optional[float]) -> Optional[Callable[[], None]]:
        deadline_ns = None
        if timeout_sec is not None:
            deadline_ns = time.monotonic_ns() + max(0, int(float(timeout_sec) * S_TO_NS))
        while True:
            if not self._context.ok():
                raise ExternalShutdownException()
            if self._is_shutdown:
                return None
            if self._ready:
                return self._ready.popleft()
            with self._wakeup:
                self._wake_pending = False
            now_ns = time.monotonic_ns()
            next_due = self._collect_ready(now_ns)
            if self._ready:
                return self._ready.popleft()
            wake_at = next_due
            if deadline_ns is not None:
                if now_ns >= deadline_ns:
                    return None
                wake_at = deadline_ns if wake_at is None else min(wake_at, deadline_ns)
            with self._wakeup:
                if self._wake_pending:
                    continue  # something changed while we looked: look again
                if wake_at is None:
                    self._wakeup.wait()
                else:
                    delay_s = (wake_at - time.monotonic_ns()) / S_TO_NS
                    if delay_s > 0:
                        self._wakeup.wait(delay_s)


_global_executor: Optional[SingleThreadedExecutor] = None
_global_executor_lock = threading.Lock()


def get_global_executor() -> SingleThreadedExecutor:
    """The executor ``spin(node)`` uses; replaced after its context shuts down (as rclpy)."""
    global _global_executor
    with _global_executor_lock:
        if _global_executor is None or not _global_executor.context.ok():
            executor = SingleThreadedExecutor()
            _global_executor = executor

            def forget() -> None:
                global _global_executor
                with _global_executor_lock:
                    if _global_executor is executor:
                        _global_executor = None

            executor.context.on_shutdown(forget)
        return _global_executor


def _executor_for(node: Any, executor: Optional[SingleThreadedExecutor]) -> SingleThreadedExecutor:
    if executor is not None:
        return executor
    if node.context is get_default_context():
        return get_global_executor()
    return SingleThreadedExecutor(context=node.context)


def spin(node: Any, executor: Optional[SingleThreadedExecutor] = None) -> None:
    """Run ``node``'s callbacks until its context shuts down (KeyboardInterrupt on Ctrl-C)."""
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        while executor.context.ok():
            executor.spin_once()
    finally:
        executor.remove_node(node)


def spin_once(node: Any, *, executor: Optional[SingleThreadedExecutor] = None,
              timeout_sec: Optional[float] = None) -> None:
    """Run at most one callback of ``node``, waiting up to ``timeout_sec`` [s] for it."""
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        executor.spin_once(timeout_sec=timeout_sec)
    finally:
        executor.remove_node(node)


def spin_until_future_complete(node: Any, future: Any, executor: Optional[SingleThreadedExecutor] = None,
                               timeout_sec: Optional[float] = None) -> None:
    executor = _executor_for(node, executor)
    try:
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec)
    finally:
        executor.remove_node(node)
