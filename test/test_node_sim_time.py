"""Sim time on rclpy: nao_sim steps MuJoCo by a fixed 1/rate s per tick and publishes /clock;
both nodes run on use_sim_time:=true, faster than real time, and the same run twice has the
same outcome. A node on sim time without /clock says so."""
from __future__ import annotations

import time

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from helpers_node_ros import Probe, new_context, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

OK, WARN, ERROR, STALE = 0, 1, 2, 3
SIM_TIME = Parameter("use_sim_time", value=True)
STEP = (0.015, -0.045, 0.215)  #: m in W: a few mm from the stand, a step the robot takes


def run_on_sim_time(physics: bool) -> dict:
    """Enable at 0.5 s, command STEP at 1.0 s, stop at 3.0 s of sim time; what happened."""
    context = new_context()
    executor = SingleThreadedExecutor(context=context)
    # each tick solves to convergence (the per-tick budget is wall-clock time, which differs
    # from run to run; the outcome must not)
    ik = ComIkNode(context=context, parameter_overrides=[
        SIM_TIME, Parameter("max_passes_per_tick", value=200), Parameter("time_budget_per_tick", value=0.5),
        Parameter("status_rate", value=50.0)])
    sim = NaoSimDriver(context=context, cli_args=sim_follows(), parameter_overrides=[
        # twice real time: faster than real time, with room for com_ik's ticks on a shared
        # machine (0.0, as fast as possible, outruns com_ik there and it skips ticks)
        SIM_TIME, Parameter("publish_clock", value=True), Parameter("real_time_factor", value=2.0),
        Parameter("physics", value=physics)])
    for n in (ik, sim):
        executor.add_node(n)
    probe = Probe(executor, context=context)
    stamped = []  # (stamp s, measured COM) from nao_sim/com
    probe.node.create_subscription(
        type(probe.target((0, 0, 0))), "/nao_sim/com",
        lambda m: stamped.append((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                                  (m.point.x, m.point.y, m.point.z))), 10)
    try:
        wall = time.monotonic()
        assert probe.spin_until(lambda: sim.sim_time >= 0.5, 20.0)
        probe.enable()
        enabled_at = sim.sim_time
        assert probe.spin_until(lambda: sim.sim_time >= 1.0, 20.0)
        assert probe.spin_until(lambda: probe.ik_status[-1].values.get("target", "").startswith("0.0150"),
                                5.0, repeat=lambda: probe.pub_target.publish(probe.target(STEP)))
        commanded_at = sim.sim_time
        assert probe.spin_until(lambda: sim.sim_time >= 3.0, 30.0)
        elapsed = time.monotonic() - wall
        ik_clock = ik.get_clock().now().nanoseconds * 1e-9
        final = min(stamped, key=lambda s: abs(s[0] - 3.0))
        statuses = [s.values.get("status") for s in probe.ik_status if s.values.get("enabled") == "true"]
        collapsed = [s for i, s in enumerate(statuses) if i == 0 or s != statuses[i - 1]]
        return {"sim_time": sim.sim_time, "wall": elapsed, "ik_clock": ik_clock, "enabled_at": enabled_at,
                "commanded_at": commanded_at, "final_stamp": final[0], "final_com": np.array(final[1]),
                "statuses": collapsed, "ik_levels": {s.level for s in probe.ik_status[-3:]},
                "sim_levels": {s.level for s in probe.sim_status}, "ticks": len(ik.tick_durations)}
    finally:
        shutdown_nodes(probe, ik, sim, context=context)


@pytest.mark.parametrize("physics", [pytest.param(True, id="mujoco"), pytest.param(False, id="kinematic")])
def test_closed_loop_on_sim_time_faster_than_real_time_and_reproducible(physics):
    if physics:
        pytest.importorskip("mujoco")
    runs = [run_on_sim_time(physics), run_on_sim_time(physics)]
    for r in runs:
        assert r["sim_time"] > 1.2 * r["wall"], r  # faster than real time
        assert abs(r["ik_clock"] - r["sim_time"]) < 0.1  # com_ik's ROS clock is nao_sim's /clock
        assert abs(r["final_stamp"] - 3.0) < 0.011  # messages stamped with simulation time
        assert np.linalg.norm(r["final_com"] - STEP) < 0.5e-3, r["final_com"]  # reached
        assert r["statuses"][-1] == "converged" and r["ik_levels"] == {OK}
        assert ERROR not in r["sim_levels"]  # nothing fell
        # ~100 Hz of sim time from 0.5 s to 3.0 s: 250 ticks, fewer if com_ik fell behind
        assert 100 <= r["ticks"] <= 260, r
    assert runs[0]["statuses"] == runs[1]["statuses"]
    assert np.linalg.norm(runs[0]["final_com"] - runs[1]["final_com"]) < 0.5e-3


def test_a_node_on_sim_time_without_clock_says_so():
    context = new_context()
    executor = SingleThreadedExecutor(context=context)
    ik = ComIkNode(context=context, parameter_overrides=[SIM_TIME, Parameter("autostart", value=True)])
    sim = NaoSimDriver(context=context, parameter_overrides=[SIM_TIME, Parameter("physics", value=False)])
    for n in (ik, sim):
        executor.add_node(n)
    probe = Probe(executor, context=context)
    try:
        def said() -> bool:
            return (probe.ik_status and "no /clock" in probe.ik_status[-1].message
                    and probe.sim_status and "no /clock" in probe.sim_status[-1].message)

        assert probe.spin_until(said, 6.0), (probe.ik_status[-1:], probe.sim_status[-1:])
        assert probe.ik_status[-1].level == STALE  # enabled, but its ticks wait for /clock
        assert probe.sim_status[-1].level == WARN and "publish_clock" in probe.sim_status[-1].message
        assert not probe.commands  # com_ik's ROS-time timer never fired
    finally:
        shutdown_nodes(probe, ik, sim, context=context)
