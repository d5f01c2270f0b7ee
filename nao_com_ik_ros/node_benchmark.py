"""Benchmark of the com_ik node's tick (solve + publish) at its 100 Hz rate.

    python -m nao_com_ik_ros.node_benchmark [--ticks 500] [--change-every 10] [--no-sim]

Runs ``com_ik`` (and, unless ``--no-sim``, ``nao_sim`` feeding it joint_states) in one
executor on a private domain, sends a new random reachable COM target every
``--change-every`` ticks (every fifth change also a new torso pitch), and reports the
tick time percentiles measured inside the node's timer callback: the whole callback
(solver tick + building and publishing joint_commands, ~/com and ~/status), and the
solver part alone. Target: p99 ≤ 2 ms. Not a test: numbers depend on the machine,
which is printed with them.
"""
from __future__ import annotations

import argparse
import os
import platform
import random
import statistics
import sys
import time


def _percentile(values, q):
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    k = min(len(ordered) - 1, max(0, round(q / 100.0 * (len(ordered) - 1))))
    return ordered[k]


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nao_com_ik_ros.node_benchmark",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=500, help="ticks to measure (default 500)")
    parser.add_argument("--change-every", type=int, default=10, help="ticks between new targets")
    parser.add_argument("--no-sim", action="store_true", help="without the simulated NAO")
    parser.add_argument("--domain-id", type=int, default=None)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)

    from .demo_commander import find_loopback_config

    if not os.environ.get("CYCLONEDDS_URI"):
        config = find_loopback_config()
        if config is not None:
            os.environ["CYCLONEDDS_URI"] = config.as_uri()
    domain = args.domain_id if args.domain_id is not None else random.randint(1, 101)

    from . import ros as rclpy
    from .com_ik_node import ComIkNode, command_qos
    from .kinematics.rotations import rpy_to_quaternion
    from .nao_sim_driver import NaoSimDriver
    from .ros import Node, SingleThreadedExecutor, conversions
    from .ros.backend import BACKEND
    from .ros.messages import PointStamped, QuaternionStamped

    rng = random.Random(args.seed)
    rclpy.init(args=[], domain_id=domain)
    nodes = []
    try:
        executor = SingleThreadedExecutor()
        ik = ComIkNode()
        nodes.append(ik)
        if not args.no_sim:
            nodes.append(NaoSimDriver())
        commander = Node("node_benchmark")
        nodes.append(commander)
        for n in nodes:
            executor.add_node(n)
        pub_target = commander.create_publisher(PointStamped, "com_ik/target_com", command_qos())
        pub_orient = commander.create_publisher(QuaternionStamped, "com_ik/body_orientation", command_qos())

        # warm up: discovery, first solutions
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.005)
        ik.tick_durations.clear()
        ik.solve_durations.clear()
        changes = 0
        next_change = len(ik.tick_durations)
        started = time.monotonic()
        while len(ik.tick_durations) < args.ticks:
            if len(ik.tick_durations) >= next_change:
                changes += 1
                target = (rng.uniform(-0.01, 0.03), rng.uniform(-0.07, -0.03), rng.uniform(0.19, 0.23))
                pub_target.publish(conversions.point_stamped(None, "support", target))
                if changes % 5 == 0:
                    pitch = rng.uniform(-0.2, 0.2)
                    pub_orient.publish(conversions.quaternion_stamped(
                        None, "support", rpy_to_quaternion(0.0, pitch, 0.0)))
                next_change += args.change_every
            executor.spin_once(timeout_sec=0.005)
            if time.monotonic() - started > 10.0 + args.ticks / 50.0:
                break
        wall = time.monotonic() - started
        ticks = list(ik.tick_durations)
        solves = [s for s in ik.solve_durations if s > 0.0]
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()

    ms = [1000.0 * t for t in ticks]
    solve_ms = [1000.0 * t for t in solves]
    print(f"machine: {_cpu_name()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"{platform.system()} {platform.release()}; backend {BACKEND}")
    print(f"com_ik tick (solve + publish): {len(ms)} ticks in {wall:.2f} s "
          f"({len(ms) / wall if wall else 0:.1f} Hz), {changes} command changes, "
          f"{'with' if not args.no_sim else 'without'} nao_sim")
    print(f"  whole tick : p50 {_percentile(ms, 50):.3f} ms  p90 {_percentile(ms, 90):.3f} ms  "
          f"p99 {_percentile(ms, 99):.3f} ms  max {max(ms) if ms else float('nan'):.3f} ms  "
          f"mean {statistics.fmean(ms) if ms else float('nan'):.3f} ms")
    if solve_ms:
        print(f"  solver part: {len(solve_ms)} ticks solved (others held a final answer); "
              f"p50 {_percentile(solve_ms, 50):.3f} ms  p99 {_percentile(solve_ms, 99):.3f} ms  "
              f"max {max(solve_ms):.3f} ms")
    p99 = _percentile(ms, 99)
    print(f"target p99 <= 2 ms: {'met' if p99 <= 2.0 else 'NOT met'} ({p99:.3f} ms)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
