"""``nao_sim_driver`` (node ``nao_sim``): a simulated NAO that follows ``joint_commands``.

Subscribes ``joint_commands`` (sensor_msgs/JointState; reliable, keep last 10): position
targets for any of the 26 joints, clamped to the limits; unknown names are ignored with a
throttled warning, malformed messages (mismatched arrays, duplicates, NaN/inf) rejected
whole. LHipYawPitch/RHipYawPitch are one motor: commanding either moves both
(LHipYawPitch wins a conflict).
Publishes at ``rate``: ``joint_states`` (all 26 joints, position + velocity), ``~/com``
(geometry_msgs/PointStamped, frame ``support``: the measured whole-body COM), with physics
``~/cop`` (geometry_msgs/PointStamped, frame ``support``: the centre of pressure of the
sole contact forces, on the floor), and, at ``status_rate`` or on change, ``~/status``
(diagnostic_msgs/DiagnosticArray, ``<node>: servos``; with physics also the normal force
under each sole, slips, lifts and falls); ``robot_description`` (std_msgs/String, transient
local: the model's URDF with simple visuals; ``publish_robot_description``), ``~/markers``
(visualization_msgs/MarkerArray in ``support``: measured COM, CoP, stick figure, soles; at
``marker_rate``) and, where ``tf2_msgs`` imports, ``support`` -> ``torso`` on ``/tf``.
Serves ``~/reset`` (std_srvs/Trigger): the robot stands again in its initial posture.
Subscribes ``com_ik/support`` (std_msgs/String, the command com_ik takes: which foot bears
weight, so one command switches both nodes) and
``com_ik/other_ankle`` / ``com_ik/ankle_distance`` (where the other ankle is meant to be:
W's heading in a step stance for the kinematic model).
With ``physics`` (the default) the robot is simulated by MuJoCo
(:mod:`nao_com_ik_ros.sim.physics_nao`) and ``~/com`` is the true COM in the support foot's
frame; without it, or without the ``mujoco`` module (said once at start-up), by the
kinematic servo model (:mod:`nao_com_ik_ros.sim.servo_model`) with W recovered from the
posture. Parameters: :class:`nao_com_ik_ros.nodes.simulated_nao.SimSettings`
(``config/nao_sim.yaml``).

Run: ``ros2 run nao_com_ik_ros nao_sim_driver`` or ``python -m nao_com_ik_ros.nao_sim_driver``.
"""
from __future__ import annotations

import math
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import Trigger

from .exceptions import InvalidInputError
from .nodes.node_support import LogThrottle, call_guarded
from .nodes.simulated_nao import CommandProblem, SimSettings
from .nodes.scene import sim_scene, sim_torso_pose
from .nodes.simulated_nao_physics import make_simulated_nao
from .ros import conversions
from .ros.floating_base import floating_base_broadcaster
from .ros.markers import MarkerPublisher
from .ros.robot_description import publish_robot_description
from .ros.parameters import SettingsParameters
from .ros.qos import command_qos

NODE_NAME = "nao_sim"
SUPPORT_FRAME = "support"


class NaoSimDriver(Node):
    """The nao_sim node; the simulation itself is :class:`SimulatedNao`."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self.parameters = SettingsParameters(self, SimSettings,
                                                 apply=lambda s: self.sim.apply_settings(s))
            self.sim, note = make_simulated_nao(self.parameters.settings,
                                                self.parameters.settings.physics)
        except InvalidInputError as exc:
            self.get_logger().error(f"invalid parameter {exc}; not starting")
            raise
        if note:
            self.get_logger().warning(note)
        s = self.parameters.settings
        self._throttle = LogThrottle(1.0)
        self._period = 1.0 / s.rate
        self._last_step = None
        self._status_name = f"{self.get_name()}: servos"
        self._last_status = None
        self._last_status_time = -float("inf")
        self._joints = conversions.JointStateWriter(self.sim.joint_names())

        qos = command_qos()
        self._state_pub = self.create_publisher(JointState, "joint_states", qos)
        self._com = conversions.PointStampedWriter(SUPPORT_FRAME)
        self._com_pub = self.create_publisher(PointStamped, "~/com", qos)
        self._status_pub = self.create_publisher(DiagnosticArray, "~/status", qos)
        self._cop, self._cop_pub = None, None
        if hasattr(self.sim, "cop"):
            self._cop = conversions.PointStampedWriter(SUPPORT_FRAME)
            self._cop_pub = self.create_publisher(PointStamped, "~/cop", qos)
        self.create_subscription(JointState, "joint_commands",
                                 lambda m: self._guarded("joint_commands", self._on_command, m), qos)
        # The weight-bearing foot follows com_ik's support command: one command for both nodes.
        self.create_subscription(String, "com_ik/support",
                                 lambda m: self._guarded("support", self._on_support, m), qos)
        # ... and where the other ankle is meant to be, which fixes W's heading in a step stance
        self.create_subscription(PointStamped, "com_ik/other_ankle",
                                 lambda m: self._guarded("other_ankle", self._on_other_ankle, m), qos)
        self.create_subscription(Float64, "com_ik/ankle_distance",
                                 lambda m: self._guarded("ankle_distance", self._on_ankle_distance, m), qos)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.robot_description = publish_robot_description(self, self.sim.model)
        self.markers = MarkerPublisher(self, lambda: sim_scene(self.sim))
        self.floating_base, tf_note = floating_base_broadcaster(self)
        if tf_note:
            self.get_logger().info(tf_note)
        self._timer = self.create_timer(self._period, lambda: self._guarded("tick", self._on_tick))
        self.get_logger().info(
            f"simulated NAO {s.model} ({'MuJoCo physics' if self.physics else 'kinematic servos'}): "
            f"{len(self.sim.joint_names())} joints, {s.rate:g} Hz, servo "
            f"time constant {s.time_constant:g} s, velocity limits x{s.velocity_scale:g}, initial "
            f"posture '{s.initial_posture}'")

    @property
    def settings(self) -> SimSettings:
        """The parameters in force (changed by ``ros2 param set`` at run time)."""
        return self.parameters.settings

    @property
    def physics(self) -> bool:
        """True when the robot is simulated with physics (MuJoCo)."""
        return self._cop_pub is not None

    def _guarded(self, what: str, function, *args) -> None:
        call_guarded(self.get_logger(), self._throttle, what, function, *args)

    def _on_command(self, msg: JointState) -> None:
        problem = self.sim.command(*conversions.read_joint_state(msg))
        if problem is not None:
            self._report(problem)

    def _on_support(self, msg: String) -> None:
        problem = self.sim.set_support(conversions.read_string(msg))
        if problem is not None:
            self._report(problem)

    def _on_other_ankle(self, msg: PointStamped) -> None:
        xyz = conversions.read_point_stamped(msg)[1]
        if all(math.isfinite(v) for v in xyz):
            self.sim.set_other_ankle(xyz)

    def _on_ankle_distance(self, msg: Float64) -> None:
        d = conversions.read_float64(msg)
        if math.isfinite(d) and d > 0.0:
            self.sim.set_other_ankle((0.0, d if self.sim.support == "right" else -d, 0.0))

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            self.sim.reset()
        except Exception as exc:  # noqa: BLE001  a failed reset must not stop the node
            response.success, response.message = False, f"reset failed: {type(exc).__name__}: {exc}"
            return response
        self._last_step = None
        self.get_logger().info("reset: standing in the initial posture")
        self._publish_status(force=True)
        response.success, response.message = True, "standing in the initial posture"
        return response

    def _report(self, problem: CommandProblem) -> None:
        key = f"{problem.rejected}:{problem.field}"
        if self._throttle.ready(key):
            dropped = self._throttle.take_suppressed(key)
            more = f" ({dropped} more since the last report)" if dropped else ""
            self.get_logger().warning(problem.text + more)
        self._publish_status(force=True)

    def _on_tick(self) -> None:
        now = time.monotonic()
        # Real elapsed time (the servos keep wall-clock pace under timer jitter), capped so a
        # stalled process does not teleport the joints.
        dt = self._period if self._last_step is None else min(now - self._last_step, 5 * self._period)
        self._last_step = now
        self.sim.step(dt)
        stamp = self.get_clock().now().to_msg()
        servos = self.sim.servos
        self._state_pub.publish(self._joints.fill(stamp, servos.positions, servos.velocities))
        if self.floating_base is not None:
            self.floating_base.publish(stamp, lambda: sim_torso_pose(self.sim))
        self._com_pub.publish(self._com.fill(stamp, self.sim.measured_com()))
        if self._cop_pub is not None:
            cop = self.sim.cop()
            if cop is not None:  # no sole on the floor: no centre of pressure
                self._cop_pub.publish(self._cop.fill(stamp, cop))
        self._publish_status()

    def _publish_status(self, force: bool = False) -> None:
        level, message, values = self.sim.status()
        now = time.monotonic()
        period = 1.0 / self.sim.settings.status_rate
        if not force and (level, message) == self._last_status and now - self._last_status_time < period:
            return
        self._last_status, self._last_status_time = (level, message), now
        status = conversions.diagnostic_status(level, self._status_name, message,
                                               self.sim.hardware_id, dict(values))
        self._status_pub.publish(conversions.diagnostic_array(self.get_clock().now().to_msg(), [status]))


def main(args=None) -> int:
    """Entry point of ``nao_sim_driver`` (and ``python -m nao_com_ik_ros.nao_sim_driver``)."""
    rclpy.init(args=args)
    node = None
    try:
        node = NaoSimDriver()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except InvalidInputError as exc:
        print(f"[{NODE_NAME}] invalid parameter {exc}", file=sys.stderr)
        return 2
    except RuntimeError:  # rclpy's RCLError
        if rclpy.ok():
            raise
        # a stop signal shut rclpy down while the executor was building its wait set: a stop
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
