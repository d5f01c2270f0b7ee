"""``com_ik_node`` (node ``com_ik``): COM commands in, NAO leg joint commands out.

Subscribes (names relative to the node's namespace, ``~`` = the node's own):
  ``~/target_com``        geometry_msgs/PointStamped       COM target, frame ``support`` (or
                                                           empty) or ``r_ankle_support``
  ``~/body_orientation``  geometry_msgs/QuaternionStamped  torso orientation in W
  ``~/ankle_distance``    std_msgs/Float64                 ankle distance d (m), ankles side by side
  ``~/support``           std_msgs/String                  which feet bear weight: double, left, right
  ``~/other_ankle``       geometry_msgs/PointStamped       the other (swing) ankle in ``support``
  ``~/com_path``          nav_msgs/Path                    timed COM + torso poses (stamps: s after
                                                           the path's header stamp), smooth motion
  ``joint_states``        sensor_msgs/JointState           measured joints (arms/head in the COM)
Publishes, once enabled:
  ``joint_commands``      sensor_msgs/JointState           the 12 leg joints every tick: positions
                                                           (and velocities along a smooth motion)
  ``~/com``               geometry_msgs/PointStamped       COM of the commanded posture (``support``)
  ``~/stance``            std_msgs/String (latched)        the stance in force, one JSON object
  ``~/markers``           visualization_msgs/MarkerArray   target, COM, support polygon (``support``)
  ``leg_position_controller/commands``  std_msgs/Float64MultiArray  with ``outputs`` forward_command
  ``~/com_reference``     geometry_msgs/PointStamped       smooth motion: the moving COM reference
  ``~/zmp``               geometry_msgs/PointStamped       smooth motion: its planned ZMP (on the floor)
  ``~/joint_trajectory``  trajectory_msgs/JointTrajectory  each planned motion's 12 leg joints
and always ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, status ``<node>: solver``).
Serves ``~/enable`` (std_srvs/SetBool): nothing is commanded until it is called with true
(or parameter ``autostart``); false stops commanding.

QoS: :mod:`nao_com_ik_ros.ros.qos`. Parameters: :class:`ComIkSettings` (``config/com_ik.yaml``),
declared with descriptors; the ones not read-only may be set while the node runs. Behaviour
on bad input, feedback and status levels: :mod:`nao_com_ik_ros.nodes.com_ik_controller`.

Run: ``ros2 run nao_com_ik_ros com_ik_node`` or ``python -m nao_com_ik_ros.com_ik_node``.
"""
from __future__ import annotations

import collections
import sys
import time

import rclpy
from geometry_msgs.msg import PointStamped, QuaternionStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool

from .exceptions import InvalidInputError
from .model import LEG_JOINT_NAMES
from .nodes.com_ik_controller import ERROR, OK, STALE, ComIkController, ComIkSettings, Rejection, TickOutput
from .nodes.node_support import LogThrottle, call_guarded
from .nodes.scene import controller_scene
from .motion.joint_trajectory import joint_trajectory
from .ros import conversions, motion_messages
from .ros.clock_watch import SimClockWatch
from .ros.diagnostics import DiagnosticsPublisher
from .ros.command_outputs import CommandOutputs
from .ros.markers import MarkerPublisher
from .ros.parameters import SettingsParameters
from .ros.qos import command_qos, latched_qos, measurement_qos

NODE_NAME = "com_ik"
SUPPORT_FRAME = "support"


class ComIkNode(Node):
    """The com_ik node; all logic lives in :class:`ComIkController`."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self.parameters = SettingsParameters(self, ComIkSettings, check=self._check_settings,
                                                 apply=self._apply_settings)
            self.controller = ComIkController(self.parameters.settings)
        except InvalidInputError as exc:
            self.get_logger().error(f"invalid parameter {exc}; not starting")
            raise
        s = self.parameters.settings
        self._throttle = LogThrottle(1.0)
        self._previous_solver_status = None
        self.enabled = False
        self._last_out: TickOutput | None = None
        self._published_stance = None
        #: Duration (s) of the last ticks' work (solve + publish), for the benchmark.
        self.tick_durations: collections.deque[float] = collections.deque(maxlen=10000)
        #: The solver's share of each of those ticks (0.0 when a final answer was held; a
        #: solve that goes on over several ticks counts its slice in each).
        self.solve_durations: collections.deque[float] = collections.deque(maxlen=10000)
        #: The CPU time (s) this thread spent on each of those ticks: beside the wall-clock
        #: duration it tells the node's own work from time the OS gave other processes.
        self.tick_cpu_durations: collections.deque[float] = collections.deque(maxlen=10000)
        #: s the motion's planning ran after each tick's command was out (smooth motion).
        self.planning_durations: collections.deque[float] = collections.deque(maxlen=10000)

        qos = command_qos()
        self._joints = conversions.JointStateWriter(LEG_JOINT_NAMES)
        self._joint_pub = self.create_publisher(JointState, "joint_commands", qos)
        self._com = conversions.PointStampedWriter(SUPPORT_FRAME)
        self._com_pub = self.create_publisher(PointStamped, "~/com", qos)
        self._stance_pub = self.create_publisher(String, "~/stance", latched_qos())
        self._reference = conversions.PointStampedWriter(SUPPORT_FRAME)
        self._reference_pub = self.create_publisher(PointStamped, "~/com_reference", qos)
        self._zmp = conversions.PointStampedWriter(SUPPORT_FRAME)
        self._zmp_pub = self.create_publisher(PointStamped, "~/zmp", qos)
        self._trajectory_pub = self.create_publisher(JointTrajectory, "~/joint_trajectory", qos)
        self._published_plan = 0
        self._clock_watch = SimClockWatch(self, "is a simulator publishing it? nao_sim does "
                                                "with publish_clock:=true")
        self.diagnostics = DiagnosticsPublisher(self, "solver", self.controller.hardware_id,
                                                self._report, s.status_rate)
        self.create_service(SetBool, "~/enable", self._on_enable)
        self.outputs = CommandOutputs(self, qos)  # parameters outputs, forward_command_joints
        self.markers = MarkerPublisher(self, lambda: controller_scene(self.controller))
        self.create_subscription(PointStamped, "~/target_com",
                                 lambda m: self._guarded("target_com", self._on_target, m), qos)
        self.create_subscription(QuaternionStamped, "~/body_orientation",
                                 lambda m: self._guarded("body_orientation", self._on_orientation, m), qos)
        self.create_subscription(Float64, "~/ankle_distance",
                                 lambda m: self._guarded("ankle_distance", self._on_ankle_distance, m), qos)
        self.create_subscription(String, "~/support",
                                 lambda m: self._guarded("support", self._on_support, m), qos)
        self.create_subscription(PointStamped, "~/other_ankle",
                                 lambda m: self._guarded("other_ankle", self._on_other_ankle, m), qos)
        self.create_subscription(Path, "~/com_path",
                                 lambda m: self._guarded("com_path", self._on_com_path, m), qos)
        self.create_subscription(JointState, "joint_states",
                                 lambda m: self._guarded("joint_states", self._on_joint_states, m),
                                 measurement_qos())
        self._timer = self.create_timer(1.0 / s.rate, lambda: self._guarded("tick", self._on_tick))
        t = self.controller.target
        self.get_logger().info(
            f"NAO {s.model}, {s.rate:g} Hz, <= {s.max_passes_per_tick} passes / "
            f"{1000 * s.time_budget_per_tick:g} ms per tick, tolerance {1000 * s.tolerance:g} mm; "
            f"initial target ({t[0]:.3f}, {t[1]:.3f}, {t[2]:.3f}) m in '{SUPPORT_FRAME}', "
            f"ankle distance {self.controller.ankle_distance:g} m, feet {s.feet}, support "
            f"{s.initial_support}, feedback {'on' if s.feedback else 'off'}")
        if s.autostart:
            self._enable(True)
        else:
            self.get_logger().info(f"commanding nothing until enabled: ros2 service call "
                                   f"{self.resolve_service_name('~/enable')} std_srvs/srv/SetBool "
                                   "'{data: true}'")

    def destroy_node(self) -> None:
        controller = getattr(self, "controller", None)
        if controller is not None:
            controller.close()  # a pending solve's thread ends with the node
        super().destroy_node()

    @property
    def settings(self) -> ComIkSettings:
        """The parameters in force (changed by ``ros2 param set`` at run time)."""
        return self.parameters.settings

    def _guarded(self, what: str, function, *args) -> None:
        call_guarded(self.get_logger(), self._throttle, what, function, *args)

    # --- parameters set at run time --------------------------------------------------------

    def _check_settings(self, settings: ComIkSettings) -> None:
        self.controller.check_settings(settings)

    def _apply_settings(self, settings: ComIkSettings) -> None:
        changed = self.controller.apply_settings(settings)
        if "status_rate" in changed:
            self.diagnostics.set_rate(settings.status_rate)
        if changed:
            self.get_logger().info("parameters now in force: " + ", ".join(
                f"{name}={getattr(settings, name)}" for name in changed))

    # --- enable ----------------------------------------------------------------------------

    def _on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        response.success, response.message = True, self._enable(bool(request.data))
        return response

    def _enable(self, on: bool) -> str:
        """Start (from the measured posture) or stop commanding; returns what was done."""
        if on == self.enabled:
            return "already " + ("enabled" if on else "disabled")
        if on:
            message = "enabled: commanding from " + self.controller.start()
        else:
            self.controller.stop()
            message = "disabled: joint_commands stopped (the robot holds the last command)"
        self.enabled, self._last_out = on, None
        self.get_logger().info(message)
        self.diagnostics.send()
        return message

    # --- inputs ----------------------------------------------------------------------------

    def _on_target(self, msg: PointStamped) -> None:
        self._rejected(self.controller.command_target(*conversions.read_point_stamped(msg)))

    def _on_orientation(self, msg: QuaternionStamped) -> None:
        self._rejected(self.controller.command_orientation(*conversions.read_quaternion_stamped(msg)))

    def _on_ankle_distance(self, msg: Float64) -> None:
        self._rejected(self.controller.command_ankle_distance(conversions.read_float64(msg)))

    def _on_support(self, msg: String) -> None:
        self._rejected(self.controller.command_support(conversions.read_string(msg)))

    def _on_other_ankle(self, msg: PointStamped) -> None:
        self._rejected(self.controller.command_other_ankle(*conversions.read_point_stamped(msg)))

    def _on_com_path(self, msg: Path) -> None:
        self._rejected(self.controller.command_path(motion_messages.read_path(msg)))

    def _on_joint_states(self, msg: JointState) -> None:
        rejection, unknown = self.controller.measured_joint_state(*conversions.read_joint_state(msg))
        if rejection is not None:
            self._rejected(rejection)
        elif unknown and self._throttle.ready("joint_states.unknown"):
            self.get_logger().warning(f"joint_states: ignoring unknown joints {list(unknown)}")

    def _rejected(self, rejection: Rejection | None) -> None:
        if rejection is None:
            return
        key = f"{rejection.topic}:{rejection.field}"
        if self._throttle.ready(key):
            dropped = self._throttle.take_suppressed(key)
            more = f" ({dropped} more since the last report)" if dropped else ""
            self.get_logger().warning(f"{rejection.text}; keeping the previous command{more}")
        self.diagnostics.notice(self.controller.status_level())

    # --- the tick --------------------------------------------------------------------------

    def _on_tick(self) -> None:
        if not self.enabled:
            return
        started, cpu_started = time.perf_counter(), time.thread_time()
        now = self.get_clock().now()
        # the reference is the motion's at this tick's time, and stamped with it
        out = self.controller.tick(now.nanoseconds * 1e-9, plan=False)
        stamp = now.to_msg()
        self._publish_command(out, stamp)
        self._last_out = out
        done = time.perf_counter()
        self.tick_durations.append(done - started)
        self.tick_cpu_durations.append(time.thread_time() - cpu_started)
        self.solve_durations.append(out.solve_time)
        self._log_solver_transitions(out)
        # the command is out: the motion's planning fills the tick's share of the period (on
        # sim time, which may run faster than the wall clock, a tick's own planning budget)
        self.controller.plan_motion(done - started, share_of_period=not self._clock_watch.on_sim_time)
        self.planning_durations.append(time.perf_counter() - done)
        self.diagnostics.notice(self.controller.status_level())

    def _publish_command(self, out: TickOutput, stamp) -> None:
        if out.joint_positions is None:
            return
        if self.outputs.joint_state:
            positions = [out.joint_positions[n] for n in LEG_JOINT_NAMES]
            velocities = ([] if out.joint_velocities is None  # direct: a posture, held
                          else [out.joint_velocities[n] for n in LEG_JOINT_NAMES])
            self._joint_pub.publish(self._joints.fill(stamp, positions, velocities))
        self.outputs.publish(out.joint_positions)
        if out.com is not None:
            self._com_pub.publish(self._com.fill(stamp, out.com))
        if out.reference is not None:
            self._reference_pub.publish(self._reference.fill(stamp, out.reference))
            self._zmp_pub.publish(self._zmp.fill(stamp, out.zmp))
            follower = self.controller.follower
            if (self.outputs.joint_trajectory and follower.plans != self._published_plan
                    and self._trajectory_pub.get_subscription_count()):
                # each planned motion, once, to whoever listens (it is built only then)
                self._published_plan = follower.plans
                plan = joint_trajectory(follower.motion)
                self._trajectory_pub.publish(motion_messages.joint_trajectory(
                    stamp, plan.names, plan.times, plan.positions, plan.velocities, SUPPORT_FRAME))
        stance = self.controller.accepted_stance
        if stance != self._published_stance:  # with the first posture in it, never before
            self._stance_pub.publish(conversions.string(stance.to_json()))
            self._published_stance = stance

    def _report(self) -> tuple[int, str, dict]:
        """The status on /diagnostics (built only when it goes out)."""
        clock = self._clock_watch.problem()
        if not self.enabled:
            message = f"disabled: nothing commanded until {self.resolve_service_name('~/enable')}"
            level, values = OK, {"enabled": "false"}
        else:
            status = self._last_out.status if self._last_out is not None else self.controller.status()
            level, message, values = status.level, status.message, {"enabled": "true", **dict(status.values)}
        if clock is not None:
            level, message = max(level, STALE) if self.enabled else max(level, 1), f"{clock}; {message}"
        return level, message, values

    def _log_solver_transitions(self, out: TickOutput) -> None:
        status = self.controller.solver_status
        if status == self._previous_solver_status:
            return
        self._previous_solver_status = status
        if status == "unreachable" and self._throttle.ready("solver.unreachable"):
            self.get_logger().warning(f"target {self.controller.target.round(4).tolist()} m: "
                                      f"{self.controller.solver_reason}")
        elif out.status.level >= ERROR and self.controller.last_solve_error \
                and self._throttle.ready("solver.error"):
            self.get_logger().error(self.controller.last_solve_error)


def main(args=None) -> int:
    """Entry point of ``com_ik_node`` (and ``python -m nao_com_ik_ros.com_ik_node``)."""
    rclpy.init(args=args)
    node = None
    try:
        node = ComIkNode()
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
