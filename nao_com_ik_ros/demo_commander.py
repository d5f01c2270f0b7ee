"""The closed-loop demo behind ``make run``: COM targets in, the simulated NAO follows.

Starts ``com_ik`` and ``nao_sim`` in this process (one SingleThreadedExecutor; or, with
``--external``, talks to nodes already running, e.g. from ``ros2 launch``), then steps
through a list of COM targets, the paper's cases A-E mapped into W among them (paper
input (x, y, z, alpha, beta, gamma, d) mm -> W target (y, -(x + d), z) mm, yaw = alpha,
pitch = -beta, roll = gamma). For each target it prints one line: the target, the simulated robot's
measured COM error (``nao_sim/com``) over time, and the solver status (com_ik's on
``/diagnostics``). It enables com_ik first (``com_ik/enable``), which then starts from the
robot's measured posture.

    python -m nao_com_ik_ros.demo_commander            # loop until Ctrl-C
    python -m nao_com_ik_ros.demo_commander --once     # one pass; exit 0 when every reachable
                                                       # target was reached within 0.5 mm and
                                                       # every unreachable one reported so
    python -m nao_com_ik_ros.demo_commander --once --plot run.png

The nodes run on rclpy (Fast DDS by default). Started nodes keep their discovery on this
host: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the domain ``--domain-id``, else a
random one in 1..101, both printed so ``ros2 topic echo`` from another shell can watch.
With ``--external`` the environment is used as it is (the nodes' own domain and range).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Optional, Sequence

from .demo_options import REACHED_MM, parse_args
from .demo_targets import (STAND, DemoTarget, demo_targets, interpolate, minimum_jerk,  # noqa: F401
                           stance_steps, transition_time)
from .visualization.recording import ClosedLoopRecording

DIRECT_RAMP = 1.5  #: s, the shortest ramp the commander streams for a step with motion direct


@dataclass
class StepOutcome:
    target: DemoTarget
    ok: bool
    line: str


def _fmt_mm(xyz: Sequence[float]) -> str:
    return "(" + ", ".join(f"{1000 * v:.1f}" for v in xyz) + ")"


class Demo:
    """Runs the sequence against com_ik / nao_sim."""

    SAMPLE_TIMES = (0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0)  #: s after a step starts: errors printed

    def __init__(self, args: argparse.Namespace, executor, recording: ClosedLoopRecording) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PointStamped, QuaternionStamped
        from rclpy.node import Node
        from std_msgs.msg import Float64

        from .ros import conversions
        from .ros.qos import command_qos

        self.args, self.executor, self.rec = args, executor, recording
        self._conversions = conversions
        self.node = Node("demo_commander")
        qos = command_qos()
        self.pub_target = self.node.create_publisher(PointStamped, "com_ik/target_com", qos)
        self.pub_orientation = self.node.create_publisher(QuaternionStamped, "com_ik/body_orientation", qos)
        self.pub_distance = self.node.create_publisher(Float64, "com_ik/ankle_distance", qos)
        self.node.create_subscription(PointStamped, "nao_sim/com", self._on_measured, qos)
        self.node.create_subscription(PointStamped, "com_ik/com", self._on_commanded, qos)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, qos)
        self.node.create_subscription(PointStamped, "nao_sim/cop", self._on_cop, qos)
        from rclpy.parameter_client import AsyncParameterClient
        from std_msgs.msg import String
        from std_srvs.srv import SetBool, Trigger

        self.reset_client = self.node.create_client(Trigger, "nao_sim/reset")
        self.enable_client = self.node.create_client(SetBool, "com_ik/enable")
        self.pub_support = self.node.create_publisher(String, "com_ik/support", qos)
        self.pub_other_ankle = self.node.create_publisher(PointStamped, "com_ik/other_ankle", qos)
        self.parameters = AsyncParameterClient(self.node, "com_ik")
        self.support_sent: Optional[str] = None
        self.feet_in_force: Optional[str] = None
        self.motion_in_force: Optional[str] = None
        executor.add_node(self.node)
        self.t0 = time.monotonic()
        self.measured: Optional[tuple[float, float, float]] = None
        self.measured_time = -math.inf
        self.commanded: Optional[tuple[float, float, float]] = None
        self.status: Optional[dict[str, str]] = None
        self.status_level = 0
        self.status_message = ""
        self.status_time = -math.inf
        self.current: Optional[DemoTarget] = None
        self.commanded_target: Optional[DemoTarget] = None  #: the last one sent in full
        self.fell = False
        self.physics = False  #: the simulator has physics (it publishes nao_sim/cop)
        self.sim_level, self.sim_message = 0, ""

    # --- subscriptions
    def _on_measured(self, msg) -> None:
        self.measured = self._conversions.read_point_stamped(msg)[1]
        self.measured_time = time.monotonic()
        if self.current is not None:
            self.rec.t.append(self.measured_time - self.t0)
            self.rec.target.append(self.current.com)
            self.rec.measured.append(self.measured)
            self.rec.support.append(self.current.support)
            self.rec.other_ankle.append(self.current.other)

    def _on_commanded(self, msg) -> None:
        self.commanded = self._conversions.read_point_stamped(msg)[1]

    def _on_diagnostics(self, msg) -> None:
        """com_ik's and nao_sim's statuses, told apart by name ("<node>: <task>")."""
        for status in self._conversions.read_diagnostic_array(msg):
            node = status[1].split(":")[0]
            if node == "com_ik":
                self._on_status(status)
            elif node == "nao_sim":
                self._on_sim_status(status)

    def _on_status(self, status) -> None:
        self.status_level, _name, self.status_message, _hw, self.status = status
        self.status_time = time.monotonic()
        self.rec.status_t.append(self.status_time - self.t0)
        self.rec.status_level.append(self.status_level)
        self.rec.status_text.append(self.status.get("status", ""))

    # --- helpers
    def spin(self, duration: float, until=None) -> bool:
        end = time.monotonic() + duration
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)
            if until is not None and until():
                return True
        return False

    def wait_for_nodes(self, timeout: float) -> bool:
        """Until both nodes are heard from (measured COM and com_ik's status)."""
        return self.spin(timeout, lambda: self.measured is not None and self.status_time > -math.inf)

    def enable(self, timeout: float) -> bool:
        """Enable com_ik (``com_ik/enable``, std_srvs/SetBool): it starts commanding from the
        measured posture."""
        from std_srvs.srv import SetBool

        if not self.spin(timeout, self.enable_client.service_is_ready):
            return False
        future = self.enable_client.call_async(SetBool.Request(data=True))
        self.spin(timeout, future.done)
        if not (future.done() and future.result().success):
            return False
        print(f"com_ik: {future.result().message}", flush=True)
        # com_ik's first status with a posture, so the first step starts from where it holds
        return self.spin(timeout, lambda: self.status is not None and self.commanded is not None
                         and self.status.get("status", "none") != "none")

    def send(self, target: DemoTarget, settle: bool = True) -> None:
        """Publish ``target``'s stance, orientation and COM, in that order (com_ik checks an
        orientation against the stance, and a lifted foot against the support)."""
        from .kinematics.rotations import rpy_to_quaternion

        conv = self._conversions
        stamp = self.node.get_clock().now().to_msg()
        if target.support != self.support_sent:
            self.pub_support.publish(conv.string(target.support))
            self.support_sent = target.support
            self.spin(0.03)
        self.pub_support.publish(conv.string(target.support))  # repeated: volatile topics
        if target.other_ankle is None and target.support == "double":
            self.pub_distance.publish(conv.float64(target.ankle_distance))
        else:
            self.pub_other_ankle.publish(conv.point_stamped(stamp, "support", target.other))
        if settle:
            self.spin(0.02)
        self.pub_orientation.publish(conv.quaternion_stamped(stamp, "support", rpy_to_quaternion(*target.rpy)))
        if settle:
            self.spin(0.02)
        self.pub_target.publish(conv.point_stamped(stamp, "support", target.com))

    def use_feet(self, feet: str) -> None:
        """Set com_ik's ``feet`` parameter (planted / free) when it differs."""
        if feet != self.feet_in_force and self._set_parameter("feet", feet):
            self.feet_in_force = feet

    def use_motion(self, motion: str) -> None:
        """Set com_ik's ``motion`` parameter (smooth / direct) when it differs."""
        if motion != self.motion_in_force and self._set_parameter("motion", motion):
            self.motion_in_force = motion

    def _set_parameter(self, name: str, value) -> bool:
        from rclpy.parameter import Parameter

        if not self.parameters.wait_for_services(timeout_sec=5.0):
            print(f"com_ik's parameter services did not answer; {name} stays as it is", file=sys.stderr)
            return False
        future = self.parameters.set_parameters([Parameter(name, value=value)])
        self.spin(5.0, future.done)
        return bool(future.done() and future.result().results[0].successful)

    def _on_sim_status(self, status) -> None:
        self.sim_level, _name, self.sim_message, _hw, _values = status
        if status[0] >= 2 and "fallen" in self.sim_message:
            self.fell = True

    def _on_cop(self, msg) -> None:
        self.physics = True  # only a physics simulator publishes a centre of pressure
        if self.current is not None:
            self.rec.cop_t.append(time.monotonic() - self.t0)
            self.rec.cop.append(self._conversions.read_point_stamped(msg)[1])

    def reset_robot(self) -> None:
        """After a fall: command the stand, then ``nao_sim/reset`` (std_srvs/Trigger) puts the
        robot back on its feet in the initial stand."""
        from std_srvs.srv import Trigger

        stand = demo_targets()[0]
        self.send(stand)
        self.commanded_target = stand
        self.spin(0.5)
        if not self.reset_client.wait_for_service(timeout_sec=1.0):
            return
        future = self.reset_client.call_async(Trigger.Request())
        self.spin(5.0, future.done)
        self.spin(1.0)

    def _status_matches(self, target: DemoTarget) -> bool:
        """The status describes this target (not the previous one still in flight)."""
        if self.status is None or self.status_level >= 2:
            return False
        try:
            seen = [float(v) for v in self.status["target"].split(",")]
            rpy = [float(v) for v in self.status["torso_rpy"].split(",")]
            other = [float(v) for v in self.status["other_ankle"].split(",")]
        except (KeyError, ValueError):
            return False
        return (max(abs(a - b) for a, b in zip(seen, target.com)) < 1e-4
                and max(abs(a - b) for a, b in zip(other, target.other)) < 1e-4
                and self.status.get("support") == target.support
                and self.status.get("feet") == target.feet
                and max(abs(a - b) for a, b in zip(rpy, target.rpy)) < 1e-4)

    def error_mm(self, reference: Optional[Sequence[float]]) -> float:
        if self.measured is None or reference is None:
            return math.inf
        return 1000.0 * math.dist(self.measured, reference)

    def run_step(self, index: int, total: int, target: DemoTarget) -> StepOutcome:
        self.use_motion(target.motion)
        self.use_feet(target.feet)
        self.current = target
        start = time.monotonic()
        self.rec.steps.append((start - self.t0, target.name))
        self.fell = False
        # With motion direct, a smooth transition of its own: a step in the commanded posture
        # jerks a physical robot (the servos' 30 ms lag, their torque limits) and can make its
        # feet slip or it fall. With smooth motion com_ik plans the way.
        origin = self.commanded_target
        minimum = self.args.ramp if target.motion == "smooth" else max(self.args.ramp, DIRECT_RAMP)
        ramp = transition_time(origin, target, minimum) if origin is not None else 0.0
        samples: list[tuple[float, float]] = []
        pending = list(self.SAMPLE_TIMES)
        settled_since = None
        last_send = -math.inf
        result = None
        while True:
            now = time.monotonic()
            elapsed = now - start
            if elapsed < ramp:
                self.send(interpolate(origin, target, minimum_jerk(elapsed / ramp)), settle=False)
            elif now - last_send > 0.25:  # repeat the command: volatile topics drop what arrives
                self.send(target)  # before discovery completes, and it is idempotent
                self.commanded_target = target
                last_send = now
            matched = self._status_matches(target)
            status = self.status.get("status", "") if (self.status and matched) else ""
            error = self.error_mm(target.com)
            while pending and elapsed >= pending[0]:
                samples.append((pending.pop(0), error))
            if self.fell:
                result = False
                break
            if target.reachable:
                done = matched and status == "converged" and error <= REACHED_MM
            elif self.physics:
                # The verdict held; the feet may have slid on the way (a real NAO would step),
                # so the measured COM need not sit exactly on the posture's.
                done = matched and status == "unreachable" and elapsed >= ramp + 1.0
            else:
                # settled on the closest feasible posture the solver reports
                done = matched and status == "unreachable" and self.error_mm(self.commanded) <= REACHED_MM
            if done:
                settled_since = settled_since if settled_since is not None else now
                if now - settled_since >= self.args.dwell:
                    result = True
                    break
            else:
                settled_since = None
            if elapsed > ramp + self.args.timeout:
                result = False
                break
            self.spin(0.01)
        elapsed = time.monotonic() - start
        final_error = self.error_mm(target.com)
        status = (self.status or {}).get("status", "?")
        trace = " -> ".join(f"{e:.2f}" if math.isfinite(e) else "-" for _, e in samples + [(elapsed, final_error)])
        times = ", ".join(f"{t:g}" for t, _ in samples) + f", {elapsed:.2f} s"
        rpy = ", ".join(f"{v:.2f}" for v in target.rpy)
        stance = (f"d {1000 * target.ankle_distance:.0f} mm" if target.other_ankle is None
                  else f"other ankle {_fmt_mm(target.other)} mm")
        if target.support != "double":
            stance = f"on the {target.support} foot, {stance}"
        head = (f"[{index}/{total}] {target.name:<10} target {_fmt_mm(target.com)} mm, rpy ({rpy}), "
                f"{stance}, feet {target.feet}")
        if target.note:
            head += f" [{target.note}]"
        if not target.reachable and self.commanded is not None:
            # Leave an unreachable target from the COM actually held: the way from there to
            # the next target stays in reach, so the posture changes smoothly.
            self.commanded_target = DemoTarget(target.name, tuple(self.commanded), target.rpy,
                                               target.ankle_distance)
        if self.fell:
            verdict = f"the robot FELL ({self.sim_message}); reset"
            self.reset_robot()
        elif target.reachable:
            verdict = (f"reached: measured COM {final_error:.3f} mm from target" if result
                       else f"NOT reached within {self.args.timeout:g} s ({final_error:.3f} mm; "
                            f"com_ik says: {self.status_message})")
        else:
            reason = (self.status or {}).get("reason", "")
            verdict = (f"unreachable as expected, held closest posture {final_error:.1f} mm away: {reason}"
                       if result else f"expected 'unreachable', got '{status}' ({final_error:.1f} mm; "
                                      f"com_ik says: {self.status_message})")
        line = f"{head} | error mm {trace} (t = {times}) | status {status} | {verdict}"
        return StepOutcome(target, bool(result), line)


def main(argv: Optional[Sequence[str]] = None,
         recording: Optional[ClosedLoopRecording] = None) -> int:
    """Run the demo; ``recording``, if given, receives every sample (make_figures uses it)."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    from .ros.local_network import keep_traffic_local, random_domain_id, watch_hint

    if not args.external:
        if args.domain_id is None:
            args.domain_id = random_domain_id()
        keep_traffic_local(args.domain_id)
    elif args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    try:
        import rclpy
        from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    except ImportError as exc:
        print(f"rclpy is not importable ({exc}). Install the ROS 2 Jazzy wheels "
              "(pip install -e .) or source a ROS 2 Jazzy installation.", file=sys.stderr)
        return 2

    # Global --ros-args reach every node of this process (the commander ignores them).
    ros_args = [] if args.external else ["--ros-args", "-p", f"model:={args.model}"]
    rclpy.init(args=["demo_commander", *ros_args])
    nodes = []
    recording = recording if recording is not None else ClosedLoopRecording(model=args.model)
    outcomes: list[StepOutcome] = []
    interrupted = False
    try:
        executor = SingleThreadedExecutor()
        if not args.external:
            from .com_ik_node import ComIkNode
            from .nao_sim_driver import NaoSimDriver
            # nao_sim follows the stance com_ik accepted, as the launch file remaps it
            nodes = [ComIkNode(), NaoSimDriver(cli_args=["--ros-args", "-r", "stance:=com_ik/stance"])]
            for n in nodes:
                executor.add_node(n)
        demo = Demo(args, executor, recording)
        nodes.append(demo.node)
        domain = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
        where = ("com_ik + nao_sim in this process, discovery on this host only"
                 if not args.external else "commanding external nodes")
        print(f"nao_com_ik_ros demo: rclpy, ROS_DOMAIN_ID={domain}, {where}", flush=True)
        if not args.external:
            print(f"watch it from another shell: {watch_hint(int(domain))}", flush=True)
        if not demo.wait_for_nodes(15.0):
            print("no data from nao_sim/com and com_ik on /diagnostics within 15 s; are the nodes "
                  "running on this domain?", file=sys.stderr)
            return 1
        if not demo.enable(10.0):
            print("com_ik/enable did not answer with success within 10 s", file=sys.stderr)
            return 1
        # the first step ramps from the posture com_ik holds since it was enabled
        demo.commanded_target = DemoTarget("enabled", tuple(demo.commanded))
        targets = demo_targets()
        if args.only:
            wanted = [w.strip() for w in args.only.split(",") if w.strip()]
            unknown = sorted(set(wanted) - {t.name for t in targets})
            if unknown:
                print(f"unknown targets {unknown}; choose from {sorted({t.name for t in targets})}",
                      file=sys.stderr)
                return 2
            targets = [t for t in targets if t.name in wanted]
        loop = 0
        while True:
            loop += 1
            if not args.once:
                print(f"--- pass {loop} (Ctrl-C to stop) ---", flush=True)
            for i, target in enumerate(targets, 1):
                outcome = demo.run_step(i, len(targets), target)
                outcomes.append(outcome)
                print(outcome.line, flush=True)
            if args.once:
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
        print("\ninterrupted", flush=True)
    finally:
        for n in nodes:
            try:
                n.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        rclpy.try_shutdown()
        if args.plot and recording.t:
            from .visualization import plot_closed_loop  # matplotlib only when a plot is asked for

            plot_closed_loop(recording, args.plot, model=args.model)
            print(f"plot written to {args.plot}", flush=True)
    failed = [o for o in outcomes if not o.ok]
    reached = sum(1 for o in outcomes if o.ok and o.target.reachable)
    print(f"{len(outcomes)} targets: {reached} reached within {REACHED_MM} mm, "
          f"{sum(1 for o in outcomes if o.ok and not o.target.reachable)} unreachable as expected, "
          f"{len(failed)} failed", flush=True)
    if args.once:
        if interrupted:
            return 130
        return 0 if outcomes and not failed else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
