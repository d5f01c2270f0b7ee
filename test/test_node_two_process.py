"""Both nodes as subprocesses (``python -m ...`` on rclpy), commanded from this process."""
from __future__ import annotations

import math
import signal
import subprocess
import sys

from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from rclpy.executors import SingleThreadedExecutor

from helpers_node_ros import Probe, ROOT, new_context, next_domain_id, node_env, shutdown_nodes

OK, WARN, ERROR = 0, 1, 2


def start(module, env, *ros_args):
    args = [sys.executable, "-m", module]
    if ros_args:
        args += ["--ros-args", *ros_args]
    return subprocess.Popen(args, env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def stop(process, sig=signal.SIGINT):
    """Ctrl-C (or ``sig``), as a user would; returns (exit code, output)."""
    if process.poll() is None:
        process.send_signal(sig)
    try:
        out, _ = process.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        out, _ = process.communicate()
    return process.returncode, out


def test_two_processes_closed_loop():
    domain = next_domain_id()
    env = node_env(domain)
    ik = start("nao_com_ik_ros.com_ik_node", env, "--params-file", str(ROOT / "config" / "com_ik.yaml"))
    sim = start("nao_com_ik_ros.nao_sim_driver", env, "--params-file", str(ROOT / "config" / "nao_sim.yaml"),
                "-r", "stance:=com_ik/stance")
    context = new_context(domain_id=domain)
    executor = SingleThreadedExecutor(context=context)
    probe = Probe(executor, context=context)
    try:
        assert probe.spin_until(lambda: probe.measured and probe.ik_status, 20.0), (ik.poll(), sim.poll())
        probe.spin(0.5)
        assert not probe.commands  # nothing commanded before ~/enable
        assert "enabled" in probe.enable()
        assert probe.spin_until(lambda: probe.commands and probe.stances and probe.ik_com, 5.0)
        assert probe.stances[-1]["support"] == "double"
        target = (0.01, -0.035, 0.205)
        probe.ramp_target(probe.ik_com[-1], target)  # from the measured stand
        # reached, and the motion there settled (the measured COM can be within 0.5 mm while
        # the reference still moves its last fraction of a millimetre)
        assert probe.spin_until(lambda: probe.measured_error(target) < 0.5e-3
                                and probe.last_ik_status().level == OK, 10.0,
                                repeat=lambda: probe.pub_target.publish(probe.target(target)))
        bad = probe.target((math.nan, 0.0, 0.2))
        assert probe.spin_until(lambda: probe.last_ik_status().level == ERROR, 5.0,
                                repeat=lambda: probe.pub_target.publish(bad))
        assert "target_com.point.x" in probe.last_ik_status().message
        probe.commands.clear()
        probe.spin(0.2)
        probe.check_commands_valid()
        assert probe.measured_error(target) < 0.5e-3

        # ros2 param's services, across processes: a refusal with its reason, then a change
        params = AsyncParameterClient(probe.node, "com_ik")
        assert probe.spin_until(params.services_are_ready, 10.0)

        def set_parameter(name, value):
            future = params.set_parameters([Parameter(name, value=value)])
            assert probe.spin_until(future.done, 5.0)
            return future.result().results[0]

        refused = set_parameter("tolerance", 0.5)
        assert not refused.successful and "tolerance" in refused.reason
        # the start-up command is read-only: a set never reports success while doing nothing
        refused = set_parameter("initial_target_com_z", 0.21)
        assert not refused.successful and "read-only" in refused.reason
        assert set_parameter("tolerance", 0.0002).successful
        assert probe.spin_until(lambda: probe.last_ik_status().values.get("tolerance_mm") == "0.2000", 5.0)
        assert probe.measured_error(target) < 0.5e-3
        assert ik.poll() is None and sim.poll() is None
    finally:
        shutdown_nodes(probe, context=context)
        codes = [stop(ik), stop(sim, signal.SIGTERM)]
    for code, out in codes:
        assert code == 0, out
    assert "rejected target_com.point.x" in codes[0][1]  # the throttled log line


def test_invalid_parameter_at_start_up_exits_2_naming_it(tmp_path):
    params = tmp_path / "bad.yaml"
    params.write_text("/**:\n  ros__parameters:\n    max_passes_per_tick: 0\n")
    ik = start("nao_com_ik_ros.com_ik_node", node_env(next_domain_id()), "--params-file", str(params))
    out, _ = ik.communicate(timeout=30)
    assert ik.returncode == 2, out
    assert "invalid parameter" in out and "max_passes_per_tick" in out
