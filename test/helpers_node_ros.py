"""Shared helpers of the node tests on rclpy: domains, a recording test node, spinning.

Every test (or module fixture) gets its own ROS domain id (<= 101) and discovery limited to
this host (conftest.py sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), so runs in parallel
never hear each other and nothing goes on the network.
"""
from __future__ import annotations

import itertools
import json
import math
import os
import pathlib
import random
import time
from typing import Any, Callable, Optional

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, QuaternionStamped
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool

from nao_com_ik_ros.model import LEG_JOINT_NAMES, load_model
from nao_com_ik_ros.ros import conversions
from nao_com_ik_ros.ros.local_network import keep_traffic_local
from nao_com_ik_ros.ros.qos import latched_qos

ROOT = pathlib.Path(__file__).resolve().parents[1]

# Domain ids 1..101, starting at a random offset per test process, never reused in a process.
_domains = itertools.count(random.randrange(101))


def next_domain_id() -> int:
    return next(_domains) % 101 + 1


def node_env(domain_id: int) -> dict:
    """Environment for a subprocess node on ``domain_id``, discovery on this host only."""
    env = keep_traffic_local(domain_id, dict(os.environ))
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH", "")]))
    return env


def new_context(args=(), domain_id: Optional[int] = None) -> Context:
    """An initialised context of its own (own domain unless given)."""
    context = Context()
    rclpy.init(args=["test", *args], context=context,
               domain_id=next_domain_id() if domain_id is None else domain_id)
    return context


def qos() -> QoSProfile:
    return QoSProfile(depth=10)


def sim_follows(ik: str = "com_ik") -> list[str]:
    """nao_sim's node arguments that make it follow com_ik ``ik``'s stance, as the launch file does."""
    return ["--ros-args", "-r", f"stance:={ik}/stance"]


class Status:
    """One received DiagnosticStatus, decoded."""

    def __init__(self, status) -> None:
        self.level, self.name, self.message, self.hardware_id, self.values = \
            conversions.read_diagnostic_status(status)

    def __repr__(self) -> str:
        return f"Status({self.level}, {self.name!r}, {self.message!r})"


class Probe:
    """A test node recording com_ik/nao_sim outputs and publishing commands.

    ``ns`` is the namespace the nodes run in, ``ik`` the com_ik node's name. Their statuses
    come from ``/diagnostics``, told apart by name (``"<node>: ..."``).
    """

    def __init__(self, executor, ns: str = "", ik: str = "com_ik", sim: str = "nao_sim",
                 commands_topic: str = "joint_commands", states_topic: str = "joint_states",
                 context=None) -> None:
        prefix = ns.rstrip("/") + "/" if ns else "/"
        self.node = Node("test_probe", context=context)
        self.executor = executor
        self.commands: list[tuple[list[str], list[float]]] = []
        self.states: list[Any] = []
        self.ik_status: list[Status] = []
        self.sim_status: list[Status] = []
        self.ik_com: list[tuple[float, float, float]] = []
        self.ik_com_frames: set[str] = set()
        self.measured: list[tuple[float, float, float]] = []
        self.measured_frames: set[str] = set()
        self.stances: list[dict] = []
        self.diagnostics_times: dict[str, list[float]] = {}
        self.ik, self.sim = ik, sim
        n = self.node
        n.create_subscription(JointState, prefix + commands_topic, self._on_command, qos())
        n.create_subscription(JointState, prefix + states_topic, self.states.append, qos())
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, qos())
        n.create_subscription(String, f"{prefix}{ik}/stance",
                              lambda m: self.stances.append(json.loads(m.data)), latched_qos())
        self.enable_client = n.create_client(SetBool, f"{prefix}{ik}/enable")
        n.create_subscription(PointStamped, f"{prefix}{ik}/com", self._on_ik_com, qos())
        n.create_subscription(PointStamped, f"{prefix}{sim}/com", self._on_measured, qos())
        self.pub_target = n.create_publisher(PointStamped, f"{prefix}{ik}/target_com", qos())
        self.pub_orientation = n.create_publisher(QuaternionStamped, f"{prefix}{ik}/body_orientation", qos())
        self.pub_distance = n.create_publisher(Float64, f"{prefix}{ik}/ankle_distance", qos())
        self.pub_commands = n.create_publisher(JointState, prefix + commands_topic, qos())
        self.pub_states = n.create_publisher(JointState, prefix + states_topic, qos())
        executor.add_node(self.node)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            st = Status(status)
            node = st.name.split(":")[0]
            self.diagnostics_times.setdefault(node, []).append(time.monotonic())
            if node == self.ik:
                self.ik_status.append(st)
            elif node == self.sim:
                self.sim_status.append(st)

    def enable(self, on: bool = True, timeout: float = 10.0) -> str:
        """Call com_ik's ``~/enable`` (std_srvs/SetBool); returns its message."""
        assert self.spin_until(self.enable_client.service_is_ready, timeout), "no ~/enable service"
        request = SetBool.Request()
        request.data = on
        future = self.enable_client.call_async(request)
        assert self.spin_until(future.done, timeout), "~/enable did not answer"
        assert future.result().success, future.result().message
        return future.result().message

    def _on_command(self, msg) -> None:
        self.commands.append((list(msg.name), list(msg.position)))

    def _on_ik_com(self, msg) -> None:
        self.ik_com.append((msg.point.x, msg.point.y, msg.point.z))
        self.ik_com_frames.add(msg.header.frame_id)

    def _on_measured(self, msg) -> None:
        self.measured.append((msg.point.x, msg.point.y, msg.point.z))
        self.measured_frames.add(msg.header.frame_id)

    # --- spinning
    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 5.0,
                   repeat: Optional[Callable[[], None]] = None, every: float = 0.2) -> bool:
        """Spin until ``predicate()``; call ``repeat()`` first and then every ``every`` s."""
        end = time.monotonic() + timeout
        last = -math.inf
        while time.monotonic() < end:
            if repeat is not None and time.monotonic() - last >= every:
                repeat()
                last = time.monotonic()
            self.executor.spin_once(timeout_sec=0.005)
            if predicate():
                return True
        return predicate()

    # --- commands
    def ramp_target(self, start, end, seconds: float = 1.5) -> None:
        """Publish COM targets from ``start`` to ``end`` along a minimum-jerk ramp (50 Hz), as
        make run does: a step would jerk the physically simulated robot."""
        from nao_com_ik_ros.demo_commander import minimum_jerk

        a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        steps = max(1, int(seconds / 0.02))
        for k in range(1, steps + 1):
            self.pub_target.publish(self.target(a + minimum_jerk(k / steps) * (b - a)))
            self.spin(0.02)
        self.pub_target.publish(self.target(b))

    def target(self, xyz, frame: str = "support") -> PointStamped:
        msg = PointStamped()
        msg.header.frame_id = frame
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
        return msg

    def orientation(self, xyzw, frame: str = "support") -> QuaternionStamped:
        msg = QuaternionStamped()
        msg.header.frame_id = frame
        msg.quaternion.x, msg.quaternion.y, msg.quaternion.z, msg.quaternion.w = (float(v) for v in xyzw)
        return msg

    @staticmethod
    def distance(d: float) -> Float64:
        msg = Float64()
        msg.data = float(d)
        return msg

    @staticmethod
    def joint_state(names, positions, velocities=(), efforts=()) -> JointState:
        msg = JointState()
        msg.name = list(names)
        msg.position = [float(v) for v in positions]
        msg.velocity = [float(v) for v in velocities]
        msg.effort = [float(v) for v in efforts]
        return msg

    # --- checks
    def measured_error(self, target) -> float:
        if not self.measured:
            return math.inf
        return float(np.linalg.norm(np.subtract(self.measured[-1], target)))

    def last_ik_status(self) -> Optional[Status]:
        return self.ik_status[-1] if self.ik_status else None

    def check_commands_valid(self, model: str = "v50") -> None:
        """Every joint_commands seen: the 12 leg joints, finite, inside the limits."""
        lower, upper = load_model(model).limits(LEG_JOINT_NAMES)
        assert self.commands, "no joint_commands received"
        for names, positions in self.commands:
            assert names == list(LEG_JOINT_NAMES)
            q = np.array(positions)
            assert q.shape == (12,) and np.all(np.isfinite(q))
            assert np.all(q >= lower) and np.all(q <= upper)

    def destroy(self) -> None:
        self.node.destroy_node()


def shutdown_nodes(*nodes, context=None) -> None:
    for n in nodes:
        try:
            n.destroy_node()
        except Exception:  # noqa: BLE001
            pass
    rclpy.try_shutdown(context=context)
