"""``nao_sim_driver`` (node ``nao_sim``): a simulated NAO that follows ``joint_commands``.

Subscribes ``joint_commands`` (sensor_msgs/JointState; reliable, keep last 10): position
targets for any of the 26 joints, clamped to the limits; unknown names are ignored with a
throttled warning, malformed messages (mismatched arrays, duplicates, NaN/inf) rejected
whole. LHipYawPitch/RHipYawPitch are one motor: commanding either moves both
(LHipYawPitch wins a conflict). A command with velocities (com_ik's in smooth motion) is a
point of a trajectory due at its header stamp: until the next one arrives, each tick follows
it on along its velocities for up to ``command_extrapolation`` s. Subscribes ``stance`` (std_msgs/String, reliable,
transient local: com_ik's ``~/stance``; the launch file remaps it to ``com_ik/stance``):
the stance com_ik accepted, whose support frame W the measured COM is expressed in.
Each tick advances the simulation by a fixed 1/``rate`` s of simulation time; ticks run at
``real_time_factor`` × real time (0: as fast as possible). On the wall clock a late tick
takes the steps it missed (up to ``CATCH_UP_STEPS``), so simulated time keeps pace. Publishes each tick:
``joint_states`` (all 26 joints, position + velocity), ``~/com`` (geometry_msgs/PointStamped,
frame ``support``: the measured whole-body COM), with physics ``~/cop`` (the centre of
pressure of the sole contact forces, on the floor), with ``publish_clock`` ``/clock``
(rosgraph_msgs/Clock, simulation time, which then stamps every message); and its status
``<node>: servos`` on ``/diagnostics`` (with physics also the normal force under each
sole, slips, lifts and falls); ``robot_description`` (std_msgs/String, transient local: the
model's URDF with simple visuals; ``publish_robot_description``), ``~/markers``
(visualization_msgs/MarkerArray in ``support``: measured COM, CoP, stick figure, soles; at
``marker_rate``) and, where ``tf2_msgs`` imports, ``support`` -> ``torso`` on ``/tf``.
Serves ``~/reset`` (std_srvs/Trigger): the robot stands again in its initial posture.
With ``physics`` (the default) the robot is simulated by MuJoCo
(:mod:`nao_com_ik_ros.sim.physics_nao`) and ``~/com`` is the true COM in the support foot's
frame; without it, or without the ``mujoco`` module (said once at start-up), by the
kinematic servo model (:mod:`nao_com_ik_ros.sim.servo_model`) with W recovered from the
posture. Parameters: :class:`nao_com_ik_ros.nodes.simulated_nao.SimSettings`
(``config/nao_sim.yaml``).

Run: ``ros2 run nao_com_ik_ros nao_sim_driver`` or ``python -m nao_com_ik_ros.nao_sim_driver``.
"""
from __future__ import annotations

import sys
import time

import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMessage
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from .exceptions import InvalidInputError
from .nodes.node_support import LogThrottle, call_guarded
from .nodes.simulated_nao import CommandProblem, SimSettings
from .nodes.scene import sim_scene, sim_torso_pose
from .nodes.simulated_nao_physics import make_simulated_nao
from .nodes.stance_command import StanceCommand
from .ros import conversions
from .ros.clock_watch import SimClockWatch
from .ros.diagnostics import DiagnosticsPublisher
from .ros.floating_base import floating_base_broadcaster
from .ros.markers import MarkerPublisher
from .ros.robot_description import publish_robot_description
from .ros.parameters import SettingsParameters
from .ros.qos import clock_qos, command_qos, latched_qos

NODE_NAME = "nao_sim"
SUPPORT_FRAME = "support"
STANCE_WAIT = 2.0  #: s of joint_commands without a stance before the log says so
#: s: a command stamped further than this from the simulator's clock was stamped on another
#: clock (or not at all): it is due when it arrives
FOREIGN_STAMP = 1.0
#: simulation steps one tick may take on the wall clock to catch up with real time (a busy
#: executor delays ticks; beyond this the lag is dropped rather than chased)
CATCH_UP_STEPS = 5


class NaoSimDriver(Node):
    """The nao_sim node; the simulation itself is :class:`SimulatedNao`."""

    def __init__(self, node_name: str = NODE_NAME, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self.parameters = SettingsParameters(self, SimSettings, apply=self._apply_settings)
            self.sim, note = make_simulated_nao(self.parameters.settings,
                                                self.parameters.settings.physics)
        except InvalidInputError as exc:
            self.get_logger().error(f"invalid parameter {exc}; not starting")
            raise
        if note:
            self.get_logger().warning(note)
        s = self.parameters.settings
        self._throttle = LogThrottle(1.0)
        self._dt = 1.0 / s.rate  #: s of simulation time per tick
        self.sim_time = 0.0  #: s of simulation time since start-up
        self._first_command: float | None = None
        self._joints = conversions.JointStateWriter(self.sim.joint_names())

        qos = command_qos()
        self._state_pub = self.create_publisher(JointState, "joint_states", qos)
        self._com = conversions.PointStampedWriter(SUPPORT_FRAME)
        self._com_pub = self.create_publisher(PointStamped, "~/com", qos)
        self._clock_pub = self.create_publisher(ClockMessage, "/clock", clock_qos()) \
            if s.publish_clock else None
        self._cop, self._cop_pub = None, None
        if hasattr(self.sim, "cop"):
            self._cop = conversions.PointStampedWriter(SUPPORT_FRAME)
            self._cop_pub = self.create_publisher(PointStamped, "~/cop", qos)
        self.create_subscription(JointState, "joint_commands",
                                 lambda m: self._guarded("joint_commands", self._on_command, m), qos)
        self.create_subscription(String, "stance",
                                 lambda m: self._guarded("stance", self._on_stance, m), latched_qos())
        self.create_service(Trigger, "~/reset", self._on_reset)
        self._clock_watch = SimClockWatch(
            self, "nao_sim stamps with /clock only when it publishes it: publish_clock:=true")
        self.diagnostics = DiagnosticsPublisher(self, "servos", self.sim.hardware_id, self._report,
                                                s.status_rate)
        self.robot_description = publish_robot_description(self, self.sim.model)
        self.markers = MarkerPublisher(self, lambda: sim_scene(self.sim))
        self.floating_base, tf_note = floating_base_broadcaster(self)
        if tf_note:
            self.get_logger().info(tf_note)
        self._timer = None
        self._start_ticking(s.real_time_factor)
        pace = "as fast as possible" if s.real_time_factor == 0 else f"{s.real_time_factor:g}x real time"
        self.get_logger().info(
            f"simulated NAO {s.model} ({'MuJoCo physics' if self.physics else 'kinematic servos'}): "
            f"{len(self.sim.joint_names())} joints, {s.rate:g} Hz of simulation time, {pace}"
            f"{', publishing /clock' if s.publish_clock else ''}; servo time constant "
            f"{s.time_constant:g} s, velocity limits x{s.velocity_scale:g}, initial posture "
            f"'{s.initial_posture}'; following the stance on "
            f"{self.resolve_topic_name('stance')}")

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

    def _start_ticking(self, real_time_factor: float) -> None:
        """Tick on the wall clock (steady: never on the ROS clock this node may publish)."""
        if self._timer is not None:
            self.destroy_timer(self._timer)
        period = self._dt / real_time_factor if real_time_factor > 0 else 1e-6
        self._paced = (time.monotonic(), 0)  # (when ticking started, steps taken since)
        self._timer = self.create_timer(period, lambda: self._guarded("tick", self._on_tick),
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _apply_settings(self, settings: SimSettings) -> None:
        old = self.sim.settings
        self.sim.apply_settings(settings)
        if settings.real_time_factor != old.real_time_factor:
            self._start_ticking(settings.real_time_factor)
        if settings.status_rate != old.status_rate:
            self.diagnostics.set_rate(settings.status_rate)

    def _on_command(self, msg: JointState) -> None:
        if self._first_command is None:
            self._first_command = time.monotonic()
        now = self._now()
        stamp = conversions.stamp_seconds(msg.header.stamp)
        # a stamp on another clock (or none) counts as the arrival time
        due = stamp if abs(stamp - now) < FOREIGN_STAMP else now
        problem = self.sim.command(*conversions.read_joint_state(msg), due=due)
        if problem is not None:
            self._report_problem(problem)

    def _on_stance(self, msg: String) -> None:
        try:
            stance = StanceCommand.from_json(conversions.read_string(msg))
        except InvalidInputError as exc:
            if self._throttle.ready("stance"):
                self.get_logger().warning(f"ignoring the stance message: {exc}")
            return
        if stance != self.sim.stance:
            previous, logger = self.sim.stance, self.get_logger()
            self.sim.follow_stance(stance)
            # a swing or a step moves the other ankle every tick: info for a new support only
            log = logger.info if previous is None or previous.support != stance.support else logger.debug
            log(f"following com_ik's stance: support {stance.support}, other ankle "
                f"{tuple(round(v, 4) for v in stance.other_ankle)} m")

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            self.sim.reset()
        except Exception as exc:  # noqa: BLE001  a failed reset must not stop the node
            response.success, response.message = False, f"reset failed: {type(exc).__name__}: {exc}"
            return response
        self.get_logger().info("reset: standing in the initial posture")
        self.diagnostics.send()
        response.success, response.message = True, "standing in the initial posture"
        return response

    def _report_problem(self, problem: CommandProblem) -> None:
        key = f"{problem.rejected}:{problem.field}"
        if self._throttle.ready(key):
            dropped = self._throttle.take_suppressed(key)
            more = f" ({dropped} more since the last report)" if dropped else ""
            self.get_logger().warning(problem.text + more)
        self.diagnostics.notice(self.sim.status_level())

    def _time(self) -> Time:
        """Now on the clock the messages are stamped with (simulation time with /clock)."""
        if self._clock_pub is not None:
            return Time(nanoseconds=round(self.sim_time * 1e9))
        return self.get_clock().now()

    def _now(self) -> float:
        return self._time().nanoseconds * 1e-9

    def _step_times(self) -> list[float]:
        """When (node clock, s) each simulation step due at this tick is: one; on the wall
        clock at ``real_time_factor`` > 0, as many as keep simulated time at pace with real
        time (up to :data:`CATCH_UP_STEPS`), so that commands timed on the wall clock do not
        play faster in simulated time when ticks come late."""
        now = self._now()
        rtf = self.sim.settings.real_time_factor
        if rtf <= 0.0 or self._clock_pub is not None:  # on simulated time commands follow /clock
            return [now]
        started, taken = self._paced
        behind = int((time.monotonic() - started) * rtf / self._dt) - taken
        steps = min(max(behind, 1), CATCH_UP_STEPS)
        if behind > CATCH_UP_STEPS:  # far behind: drop the rest of the lag
            started += (behind - CATCH_UP_STEPS) * self._dt / rtf
        self._paced = (started, taken + steps)
        return [now - (steps - 1 - k) * self._dt / rtf for k in range(steps)]

    def _on_tick(self) -> None:
        for now in self._step_times():
            self.sim.step(self._dt, now)
            self.sim_time += self._dt
        stamp = self._time().to_msg()
        if self._clock_pub is not None:
            self._clock_pub.publish(ClockMessage(clock=stamp))
        servos = self.sim.servos
        self._state_pub.publish(self._joints.fill(stamp, servos.positions, servos.velocities))
        if self.floating_base is not None:
            self.floating_base.publish(stamp, lambda: sim_torso_pose(self.sim))
        self._com_pub.publish(self._com.fill(stamp, self.sim.measured_com()))
        if self._cop_pub is not None:
            cop = self.sim.cop()
            if cop is not None:  # no sole on the floor: no centre of pressure
                self._cop_pub.publish(self._cop.fill(stamp, cop))
        self.diagnostics.notice(self.sim.status_level())
        if (self.sim.stance is None and self._first_command is not None
                and time.monotonic() - self._first_command > STANCE_WAIT):
            self.get_logger().warning(
                f"joint_commands arrive but no stance on {self.resolve_topic_name('stance')}: "
                "measuring in double support (remap stance to com_ik's ~/stance)", once=True)

    def _report(self) -> tuple[int, str, dict]:
        """The status on /diagnostics (built only when it goes out)."""
        level, message, values = self.sim.status()
        values = {**dict(values), "sim_time_s": f"{self.sim_time:.3f}"}
        clock = self._clock_watch.problem()
        if clock is not None:
            level, message = max(level, 1), f"{clock}; {message}"
        return level, message, values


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
