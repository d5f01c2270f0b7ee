"""nao_sim on rclpy with the kinematic servo model (physics:=false): joint_states, measured COM, and what it does with bad commands."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rclpy.executors import SingleThreadedExecutor

from helpers_node_ros import Probe, new_context, shutdown_nodes
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support
from nao_com_ik_ros.model import ALL_JOINT_NAMES, load_model
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE

MODEL = load_model("v50")
OK, WARN, ERROR = 0, 1, 2


@pytest.fixture(scope="module")
def sim():
    context = new_context(["--ros-args", "-p", "time_constant:=0.0", "-p", "velocity_scale:=100.0",
                           "-p", "physics:=false"])
    executor = SingleThreadedExecutor(context=context)
    node = NaoSimDriver(context=context)
    executor.add_node(node)
    probe = Probe(executor, context=context)
    assert probe.spin_until(lambda: probe.states and probe.measured and probe.sim_status, 10.0)
    yield probe
    shutdown_nodes(probe, node, context=context)


def latest(probe):
    msg = probe.states[-1]
    return dict(zip(msg.name, msg.position))


def wait_position(probe, name, value, timeout=3.0, repeat=None):
    return probe.spin_until(lambda: abs(latest(probe)[name] - value) < 1e-9, timeout, repeat=repeat)


def test_joint_states_and_initial_com(sim):
    msg = sim.states[-1]
    assert list(msg.name) == list(ALL_JOINT_NAMES)
    assert len(msg.position) == 26 and len(msg.velocity) == 26
    assert msg.header.stamp.sec > 0 or msg.header.stamp.nanosec > 0
    q = latest(sim)
    for name, value in STAND_POSTURE.items():
        assert q[name] == pytest.approx(value)
    np.testing.assert_allclose(sim.measured[-1], com_in_support(MODEL, q), atol=1e-12)
    assert sim.measured_frames == {"support"}
    st = sim.sim_status[-1]
    assert st.level == OK and st.name == "nao_sim: servos" and st.hardware_id == "nao_v50"


def test_command_followed_and_clamped(sim):
    msg = sim.joint_state(["HeadYaw", "LAnkleRoll"], [0.3, -2.0])
    assert wait_position(sim, "HeadYaw", 0.3, repeat=lambda: sim.pub_commands.publish(msg))
    assert latest(sim)["LAnkleRoll"] == MODEL.joints["LAnkleRoll"].lower


def test_hip_yaw_pitch_one_motor(sim):
    msg = sim.joint_state(["RHipYawPitch"], [-0.25])
    assert wait_position(sim, "LHipYawPitch", -0.25, repeat=lambda: sim.pub_commands.publish(msg))
    assert latest(sim)["RHipYawPitch"] == pytest.approx(-0.25)
    msg = sim.joint_state(["LHipYawPitch", "RHipYawPitch"], [-0.1, -0.5])
    assert wait_position(sim, "RHipYawPitch", -0.1, repeat=lambda: sim.pub_commands.publish(msg))
    assert sim.spin_until(lambda: "one motor" in sim.sim_status[-1].message, 2.0)


def test_unknown_names_ignored_rest_applied(sim):
    msg = sim.joint_state(["HeadPitch", "Tail"], [0.2, 1.0])
    assert wait_position(sim, "HeadPitch", 0.2, repeat=lambda: sim.pub_commands.publish(msg))
    assert sim.spin_until(lambda: sim.sim_status[-1].level == WARN and "Tail" in sim.sim_status[-1].message, 2.0)
    assert "Tail" in sim.sim_status[-1].values["ignored_joint_names"]


@pytest.mark.parametrize("names, positions, velocities, field", [
    (["HeadYaw", "HeadPitch"], [0.5], [], "joint_commands.position"),
    (["HeadYaw"], [0.5], [1.0, 2.0], "joint_commands.velocity"),
    (["HeadYaw", "HeadYaw"], [0.5, 0.6], [], "joint_commands.name"),
    (["HeadYaw"], [math.nan], [], "joint_commands.position[0] (HeadYaw)"),
    (["HeadYaw"], [math.inf], [], "joint_commands.position[0] (HeadYaw)"),
])
def test_malformed_commands_rejected(sim, names, positions, velocities, field):
    before = latest(sim)
    msg = sim.joint_state(names, positions, velocities)
    assert sim.spin_until(lambda: sim.sim_status[-1].level == ERROR
                          and sim.sim_status[-1].values.get("problem_field") == field, 3.0,
                          repeat=lambda: sim.pub_commands.publish(msg))
    sim.spin(0.05)
    after = latest(sim)
    assert after == before  # nothing moved
    assert all(math.isfinite(v) for v in after.values())


def test_simulated_time_keeps_pace_with_the_wall_clock_when_ticks_come_late(sim):
    """On the wall clock, a tick delayed by a busy executor takes the steps it missed: a
    callback in the same executor blocking 20 ms of every 30 leaves the 100 Hz timer about
    33 ticks a second, and simulated time still advances at real time (without catching up
    it would advance at about a third of it)."""
    import time

    node = sim.node
    busy = node.create_timer(0.03, lambda: time.sleep(0.02))
    try:
        driver = next(n for n in sim.executor.get_nodes() if isinstance(n, NaoSimDriver))
        sim.spin(0.3)
        wall, simulated = time.monotonic(), driver.sim_time
        sim.spin(1.5)
        ratio = (driver.sim_time - simulated) / (time.monotonic() - wall)
    finally:
        node.destroy_timer(busy)
    assert 0.9 < ratio < 1.05, ratio
