"""Saying so when a node runs on sim time and ``/clock`` does not advance.

With ``use_sim_time`` true a node's ROS clock stands still until something publishes
``/clock`` (rosgraph_msgs/Clock); its ROS-time timers then never fire, and without a word
the node looks dead. :class:`SimClockWatch` looks once a second on a wall-clock (steady)
timer: when the node is on sim time and its ROS time has not moved for
:data:`STALL_AFTER` s, :meth:`problem` describes it (for the node's diagnostics) and a
warning is logged, at most once every :data:`WARN_EVERY` s.
"""
from __future__ import annotations

import time
from typing import Optional

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

STALL_AFTER = 2.0  #: s of wall-clock time without /clock before it is reported
WARN_EVERY = 10.0  #: s between two warnings in the log


class SimClockWatch:
    """Watches ``node``'s ROS clock while ``use_sim_time`` is true."""

    def __init__(self, node: Node, hint: str) -> None:
        self._node = node
        self._hint = hint
        self._last_ros = None
        self._moved_at = time.monotonic()
        self._warned_at = -float("inf")
        self._problem: Optional[str] = None
        node.create_timer(1.0, self._check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    @property
    def on_sim_time(self) -> bool:
        return bool(self._node.get_parameter("use_sim_time").value)

    def problem(self) -> Optional[str]:
        """What is wrong with the clock, or None."""
        return self._problem

    def _check(self) -> None:
        now = time.monotonic()
        ros_now = self._node.get_clock().now().nanoseconds
        if not self.on_sim_time or ros_now != self._last_ros:
            self._last_ros, self._moved_at, self._problem = ros_now, now, None
            return
        stalled = now - self._moved_at
        if stalled < STALL_AFTER:
            return
        what = "no /clock received" if ros_now == 0 else "/clock has not advanced"
        self._problem = f"use_sim_time is true but {what} for {stalled:.0f} s ({self._hint})"
        if now - self._warned_at >= WARN_EVERY:
            self._warned_at = now
            self._node.get_logger().warning(self._problem)
