"""A node's status on ``/diagnostics``, as the diagnostic aggregator and rqt_robot_monitor read it.

:class:`DiagnosticsPublisher` publishes one diagnostic_msgs/DiagnosticStatus per message
(name ``"<node name>: <task>"``, the node's ``hardware_id``, level OK / WARN / ERROR /
STALE) in a DiagnosticArray on the absolute topic ``/diagnostics`` (reliable, volatile,
keep last 10):

* at ``rate`` Hz from a wall-clock (steady) timer, so the status keeps coming when the
  node's own work stalls (a node on sim time without ``/clock``);
* at once when the level rises (gets worse); when it falls, at once unless the last
  message went out less than :data:`MIN_GAP` s ago, then as soon as that has passed (a
  level flapping under a flood of commands is not sent at the command rate).

The node says what its level is now with :meth:`notice` (cheap, every tick or input); the
full status is built by its ``report`` callable only when a message goes out.
"""
from __future__ import annotations

import time
from typing import Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from . import conversions
from .qos import command_qos

DIAGNOSTICS_TOPIC = "/diagnostics"
MIN_GAP = 0.1  #: s between a message and an immediate one for a level that got better

Report = Callable[[], tuple[int, str, Mapping[str, str]]]


class DiagnosticsPublisher:
    """The ``task`` status of ``node`` on ``/diagnostics``."""

    def __init__(self, node: Node, task: str, hardware_id: str, report: Report, rate: float) -> None:
        self._node = node
        self.name = f"{node.get_name()}: {task}"
        self.hardware_id = hardware_id
        self._report = report
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, command_qos())
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = None
        self._last_level: int | None = None
        self._last_time = -float("inf")
        self._due: float | None = None  #: when a held-back better level is to go out
        self.sent = 0  #: messages published so far
        self.set_rate(rate)

    def set_rate(self, rate: float) -> None:
        """Send at ``rate`` Hz from now on (``status_rate`` set at run time)."""
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        self._timer = self._node.create_timer(1.0 / float(rate), self.send, clock=self._steady)

    def notice(self, level: int) -> None:
        """The level now: sent at once if it rose, soon if it fell (see the module doc)."""
        now = time.monotonic()
        if self._due is not None and now >= self._due:
            self.send()
            return
        if level == self._last_level:
            return
        if self._last_level is None or level > self._last_level or now - self._last_time >= MIN_GAP:
            self.send()
        elif self._due is None:
            self._due = self._last_time + MIN_GAP

    def send(self) -> None:
        """Build the status with ``report()`` and publish it."""
        level, message, values = self._report()
        status = conversions.diagnostic_status(level, self.name, message, self.hardware_id, dict(values))
        self._publisher.publish(conversions.diagnostic_array(self._node.get_clock().now().to_msg(),
                                                             [status]))
        self._last_level, self._last_time, self._due = level, time.monotonic(), None
        self.sent += 1
