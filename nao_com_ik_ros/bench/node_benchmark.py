"""Benchmark of the com_ik node's tick (solve + publish) at 100 Hz under a command flood.

    python -m nao_com_ik_ros.bench.node_benchmark [--seconds 10] [--flood-rate 1000] [--no-sim]

Runs ``com_ik`` in this process, on rclpy, on a domain of its own with discovery on this
host only, and, unless ``--no-sim``, ``nao_sim`` (MuJoCo physics) in a process of its own
feeding it joint_states, as the launch file starts them. Another process publishes ``~/target_com`` at ``--flood-rate`` Hz (a new reachable
COM target every message, so every tick solves a new command; every tenth message also a
new torso pitch) and records when each ``joint_commands`` message arrives. Reported: the
tick time measured inside the node's timer callback, from the timer to the command
published (solver tick + building and publishing joint_commands and ~/com; the status on
/diagnostics goes out at status_rate; with smooth motion the planning then runs in the
same callback, after the command, and is reported beside it), its CPU time on the node's
thread (what the OS spent on the tick, not on other processes) and the solver's share, and
the rate and the largest gap of joint_commands as the other process received them.
Targets: tick p99 <= 2 ms, joint_commands >= 95 Hz, no gap over 50 ms. Not a test: the
numbers depend on the machine, which is printed with them.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time


def _percentile(values, q):
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    k = min(len(ordered) - 1, max(0, round(q / 100.0 * (len(ordered) - 1))))
    return ordered[k]


def flood(rate: float, seconds: float, warmup: float) -> int:
    """The other process: publish targets at ``rate`` Hz, time the joint_commands received."""
    import rclpy
    from geometry_msgs.msg import PointStamped, QuaternionStamped
    from sensor_msgs.msg import JointState

    from ..kinematics.rotations import rpy_to_quaternion
    from ..ros import conversions
    from ..ros.qos import command_qos

    rclpy.init()
    node = rclpy.create_node("node_benchmark_flood")
    arrivals: list[float] = []
    recording = [False]
    node.create_subscription(JointState, "joint_commands",
                             lambda _m: recording[0] and arrivals.append(time.monotonic()), command_qos())
    pub_target = node.create_publisher(PointStamped, "com_ik/target_com", command_qos())
    pub_orientation = node.create_publisher(QuaternionStamped, "com_ik/body_orientation", command_qos())
    sent = 0
    try:
        start = time.monotonic()
        period = 1.0 / rate
        next_send = start
        while (now := time.monotonic()) < start + warmup + seconds:
            recording[0] = now >= start + warmup
            if now >= next_send:
                phase = 2.0 * math.pi * sent / 500.0  # a slow COM circle: ~2 s per turn at 1 kHz
                target = (0.01 + 0.01 * math.cos(phase), -0.05 + 0.015 * math.sin(phase),
                          0.21 + 0.005 * math.sin(2 * phase))
                pub_target.publish(conversions.point_stamped(None, "support", target))
                if sent % 10 == 0:
                    pitch = 0.1 * math.sin(phase / 3.0)
                    pub_orientation.publish(conversions.quaternion_stamped(
                        None, "support", rpy_to_quaternion(0.0, pitch, 0.0)))
                sent += 1
                next_send += period
            rclpy.spin_once(node, timeout_sec=max(0.0, min(next_send - time.monotonic(), 0.001)))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    gaps = [b - a for a, b in zip(arrivals, arrivals[1:])]
    span = arrivals[-1] - arrivals[0] if len(arrivals) > 1 else 0.0
    print(json.dumps({"sent": sent, "received": len(arrivals),
                      "rate_hz": (len(arrivals) - 1) / span if span else 0.0,
                      "max_gap_ms": 1000.0 * max(gaps) if gaps else float("inf"),
                      "p99_gap_ms": 1000.0 * _percentile(gaps, 99) if gaps else float("inf")}))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nao_com_ik_ros.bench.node_benchmark",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="measured time (default 10 s)")
    parser.add_argument("--flood-rate", type=float, default=1000.0, help="commands per second")
    parser.add_argument("--no-sim", action="store_true", help="without the simulated NAO")
    parser.add_argument("--feet", choices=("planted", "free"), default="planted",
                        help="com_ik's feet mode (default: planted, the node's default)")
    parser.add_argument("--motion", choices=("smooth", "direct"), default="smooth",
                        help="com_ik's motion: smooth (plans a motion to every new target) or direct")
    parser.add_argument("--domain-id", type=int, default=None)
    parser.add_argument("--flood", action="store_true", help=argparse.SUPPRESS)  # the child
    parser.add_argument("--warmup", type=float, default=2.0, help=argparse.SUPPRESS)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.flood:
        return flood(args.flood_rate, args.seconds, args.warmup)

    from ..ros.local_network import keep_traffic_local, random_domain_id

    domain = args.domain_id if args.domain_id is not None else random_domain_id()
    keep_traffic_local(domain)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from rclpy.parameter import Parameter

    from ..com_ik_node import ComIkNode

    child = subprocess.Popen(
        [sys.executable, "-m", "nao_com_ik_ros.bench.node_benchmark", "--flood", "--seconds",
         str(args.seconds), "--flood-rate", str(args.flood_rate), "--warmup", str(args.warmup)],
        stdout=subprocess.PIPE, text=True)
    sim = None if args.no_sim else subprocess.Popen(
        [sys.executable, "-m", "nao_com_ik_ros.nao_sim_driver", "--ros-args", "-r",
         "stance:=com_ik/stance"], stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    rclpy.init()
    nodes = []
    try:
        executor = SingleThreadedExecutor()
        ik = ComIkNode(parameter_overrides=[Parameter("feet", value=args.feet), Parameter("motion", value=args.motion),
                                            Parameter("autostart", value=True)])
        nodes.append(ik)
        for n in nodes:
            executor.add_node(n)
        measure_from = time.monotonic() + args.warmup + 1.0  # the child's start-up, then warm-up
        cleared = False
        while child.poll() is None:
            executor.spin_once(timeout_sec=0.01)
            if not cleared and time.monotonic() >= measure_from:
                ik.tick_durations.clear()
                ik.solve_durations.clear()
                ik.tick_cpu_durations.clear()
                ik.planning_durations.clear()
                cleared = True
        ticks = list(ik.tick_durations)
        cpu = [1000.0 * t for t in ik.tick_cpu_durations]
        solves = [s for s in ik.solve_durations if s > 0.0]
        planning = [1000.0 * t for t in ik.planning_durations if t > 0.0]
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()
        if sim is not None:
            sim.terminate()
            sim.wait(timeout=10)
    out, _ = child.communicate(timeout=30)
    received = json.loads(out.strip().splitlines()[-1]) if out.strip() else {}

    ms = [1000.0 * t for t in ticks]
    solve_ms = [1000.0 * t for t in solves]
    from .solver_benchmark import machine_description

    print(f"machine: {machine_description()}; rclpy, RMW "
          f"{os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp (default)')}, domain {domain}")
    print(f"com_ik at 100 Hz, feet {args.feet}, "
          f"{'nao_sim (physics) in another process' if not args.no_sim else 'without nao_sim'}, "
          f"{received.get('sent', 0)} commands flooded from another process at "
          f"{args.flood_rate:g} Hz; {len(ms)} ticks measured")
    print(f"  whole tick : p50 {_percentile(ms, 50):.3f} ms  p90 {_percentile(ms, 90):.3f} ms  "
          f"p99 {_percentile(ms, 99):.3f} ms  max {max(ms) if ms else float('nan'):.3f} ms  "
          f"mean {statistics.fmean(ms) if ms else float('nan'):.3f} ms")
    if cpu:
        print(f"  its CPU time: p50 {_percentile(cpu, 50):.3f} ms  p90 {_percentile(cpu, 90):.3f} ms  "
              f"p99 {_percentile(cpu, 99):.3f} ms  max {max(cpu):.3f} ms (where far below the whole "
              f"tick, the OS was running other processes)")
    if solve_ms:
        print(f"  solver part: {len(solve_ms)} ticks solved; p50 {_percentile(solve_ms, 50):.3f} ms  "
              f"p99 {_percentile(solve_ms, 99):.3f} ms  max {max(solve_ms):.3f} ms")
    if planning and args.motion == "smooth":
        print(f"  the motion's planning after the command was out: {len(planning)} ticks; p50 "
              f"{_percentile(planning, 50):.3f} ms  p99 {_percentile(planning, 99):.3f} ms  max {max(planning):.3f} ms")
    rate, gap = received.get("rate_hz", 0.0), received.get("max_gap_ms", float("inf"))
    print(f"  joint_commands received by the other process: {received.get('received', 0)} at "
          f"{rate:.1f} Hz, largest gap {gap:.1f} ms (p99 {received.get('p99_gap_ms', float('inf')):.1f} ms)")
    p99 = _percentile(ms, 99)
    print(f"targets: tick p99 <= 2 ms {'met' if p99 <= 2.0 else 'NOT met'} ({p99:.3f} ms); "
          f">= 95 Hz {'met' if rate >= 95.0 else 'NOT met'}; no gap > 50 ms "
          f"{'met' if gap <= 50.0 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
