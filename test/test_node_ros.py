"""com_ik + nao_sim in one SingleThreadedExecutor on rclpy (Fast DDS, discovery on this host)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from helpers_node_ros import Probe, new_context, next_domain_id, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w

OK, WARN, ERROR = 0, 1, 2
REACHED = 0.5e-3


class System:
    def __init__(self, args=(), ik_kwargs=None, sim_kwargs=None, probe_kwargs=None, enable=True):
        # A context of its own, so several systems (and node mains) can coexist in the process.
        self.context = new_context(args)
        self.executor = SingleThreadedExecutor(context=self.context)
        # the solver's answer to each command as given (smooth motion: test_node_motion_ros.py)
        ik_kwargs = {"parameter_overrides": [Parameter("motion", value="direct")], **(ik_kwargs or {})}
        self.ik = ComIkNode(context=self.context, **ik_kwargs)
        # The kinematic servo model: these tests are about the nodes, not physics
        # (test_sim_physics_ros.py closes the loop through MuJoCo).
        sim_kwargs = {"parameter_overrides": [Parameter("physics", value=False)],
                      "cli_args": sim_follows(self.ik.get_name()), **(sim_kwargs or {})}
        self.sim = NaoSimDriver(context=self.context, **sim_kwargs)
        for n in (self.ik, self.sim):
            self.executor.add_node(n)
        self.probe = Probe(self.executor, context=self.context, **(probe_kwargs or {}))
        if enable:  # from the measured posture, as make run does
            assert self.probe.spin_until(lambda: self.probe.measured, 10.0)
            self.probe.enable()

    def close(self):
        shutdown_nodes(self.probe, self.ik, self.sim, context=self.context)

    def command(self, target, rpy=None, d=None, timeout=6.0):
        """Send a full command (repeated until the status shows it) and wait for convergence."""
        p = self.probe
        msgs = []
        if d is not None:
            msgs.append((p.pub_distance, p.distance(d)))
        if rpy is not None:
            msgs.append((p.pub_orientation, p.orientation(rpy_to_quaternion(*rpy))))
        msgs.append((p.pub_target, p.target(target)))

        def send():
            for pub, msg in msgs:
                pub.publish(msg)

        def shown():
            st = p.last_ik_status()
            if st is None or st.level == ERROR:
                return False
            seen = [float(v) for v in st.values["target"].split(",")]
            return np.allclose(seen, target, atol=1e-4)

        assert p.spin_until(shown, timeout, repeat=send), p.last_ik_status()


@pytest.fixture(scope="module")
def system():
    s = System()
    s.probe.spin_until(lambda: s.probe.measured and s.probe.ik_status and s.probe.commands, 10.0)
    yield s
    s.close()


def settle(system, target, timeout=5.0):
    p = system.probe
    assert p.spin_until(lambda: p.measured_error(target) <= REACHED
                        and p.last_ik_status().values["status"] == "converged", timeout), \
        (p.measured_error(target), p.last_ik_status())


def test_closed_loop_reaches_target(system):
    p = system.probe
    target = (0.0, -0.04, 0.2)
    system.command(target)
    settle(system, target)
    p.check_commands_valid()
    st = p.last_ik_status()
    assert st.level == OK and st.name == "com_ik: solver" and st.hardware_id == "nao_v50"
    for key in ("com_error_mm", "passes", "solve_time_ms", "status", "target", "binding_joint"):
        assert key in st.values
    assert float(st.values["com_error_mm"]) <= 0.1
    assert p.ik_com_frames == {"support"} and p.measured_frames == {"support"}
    assert np.linalg.norm(np.subtract(p.ik_com[-1], target)) <= 1e-4
    state = p.states[-1]
    assert len(state.name) == 26 and len(state.position) == 26 and len(state.velocity) == 26
    assert state.header.stamp.sec > 0


@pytest.mark.parametrize("name", ["A", "B", "C"])
def test_paper_cases_reached_by_the_simulated_robot(system, name):
    com, rpy, d = paper_to_w(PAPER_CASES[name])
    system.command(com, rpy, d)
    settle(system, com)
    system.probe.check_commands_valid()


def test_paper_case_d_unreachable_served_closest(system):
    p = system.probe
    com, rpy, d = paper_to_w(PAPER_CASES["D"])
    system.command(com, rpy, d)
    assert p.spin_until(lambda: p.last_ik_status().values["status"] == "unreachable", 5.0)
    st = p.last_ik_status()
    assert st.level == WARN and "unreachable" in st.message and st.values["binding_joint"]
    # the robot settles on the commanded (closest feasible) posture
    assert p.spin_until(lambda: np.linalg.norm(np.subtract(p.measured[-1], p.ik_com[-1])) < REACHED, 5.0)
    p.check_commands_valid()
    system.command((0.01, -0.05, 0.22), (0.0, 0.0, 0.0), 0.1)  # back to the stand
    settle(system, (0.01, -0.05, 0.22))


NAN = math.nan
BAD_INPUTS = [
    ("target nan", "pub_target", lambda p: p.target((NAN, -0.05, 0.2)), "target_com.point.x"),
    ("target inf", "pub_target", lambda p: p.target((0.0, -0.05, math.inf)), "target_com.point.z"),
    ("target frame", "pub_target", lambda p: p.target((0.0, -0.05, 0.2), "map"),
     "target_com.header.frame_id"),
    ("zero quaternion", "pub_orientation", lambda p: p.orientation((0, 0, 0, 0)),
     "body_orientation.quaternion"),
    ("unnormalised quaternion", "pub_orientation", lambda p: p.orientation((0, 0.3, 0, 1.2)),
     "body_orientation.quaternion"),
    ("nan quaternion", "pub_orientation", lambda p: p.orientation((0, NAN, 0, 1)),
     "body_orientation.quaternion.y"),
    ("orientation frame", "pub_orientation", lambda p: p.orientation((0, 0, 0, 1), "base_link"),
     "body_orientation.header.frame_id"),
    ("infeasible orientation", "pub_orientation",
     lambda p: p.orientation(rpy_to_quaternion(1.3, 0.0, 0.0)), "body_orientation.quaternion"),
    ("zero ankle distance", "pub_distance", lambda p: p.distance(0.0), "ankle_distance.data"),
    ("negative ankle distance", "pub_distance", lambda p: p.distance(-0.1), "ankle_distance.data"),
    ("nan ankle distance", "pub_distance", lambda p: p.distance(NAN), "ankle_distance.data"),
    ("huge ankle distance", "pub_distance", lambda p: p.distance(2.0), "ankle_distance.data"),
    ("infeasible ankle distance", "pub_distance", lambda p: p.distance(0.29), "ankle_distance.data"),
    ("joint_states mismatched", "pub_states",
     lambda p: p.joint_state(["HeadYaw", "HeadPitch"], [0.1]), "joint_states.position"),
    ("joint_states velocity mismatched", "pub_states",
     lambda p: p.joint_state(["HeadYaw"], [0.1], [0.0, 0.0]), "joint_states.velocity"),
]


@pytest.mark.parametrize("label, publisher, make, field", BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS])
def test_bad_input_rejected_last_good_kept(system, label, publisher, make, field):
    p = system.probe
    good_target = (0.005, -0.045, 0.21)
    system.command(good_target, (0.0, 0.0, 0.0), 0.1)
    settle(system, good_target)
    good = p.commands[-1][1]
    p.commands.clear()
    msg = make(p)
    pub = getattr(p, publisher)
    assert p.spin_until(lambda: p.last_ik_status().level == ERROR, 3.0, repeat=lambda: pub.publish(msg)), \
        p.last_ik_status()
    st = p.last_ik_status()
    assert field in st.message and st.values["rejected_field"] == field
    p.spin(0.1)
    assert p.commands, "joint_commands stopped"
    p.check_commands_valid()
    assert all(q == good for _, q in p.commands), "the last good command was not kept"
    np.testing.assert_allclose([float(v) for v in st.values["target"].split(",")], good_target, atol=1e-9)
    # the node still serves a good command
    new_target = (0.0, -0.055, 0.205)
    system.command(new_target)
    settle(system, new_target)
    assert p.last_ik_status().level == OK


def test_unknown_joint_names_in_joint_states_ignored(system):
    p = system.probe
    p.pub_states.publish(p.joint_state(["HeadYaw", "Antenna"], [0.0, 1.0]))
    assert p.spin_until(lambda: "Antenna" in p.last_ik_status().values.get("ignored_joint_names", ""), 3.0)
    assert p.last_ik_status().level != ERROR
    p.check_commands_valid()


def test_flood_of_commands(system):
    p = system.probe
    for i in range(300):
        p.pub_target.publish(p.target((NAN, 0.0, 0.0)))
        p.pub_target.publish(p.target((0.0, -0.05, 0.2), "odom"))
        p.pub_orientation.publish(p.orientation((0, 0, 0, 0)))
        p.pub_distance.publish(p.distance(-1.0))
        p.pub_target.publish(p.target((0.004 * (i % 5), -0.05, 0.2)))
        if i % 20 == 0:
            p.spin(0.001)
    p.commands.clear()
    final = (0.002, -0.05, 0.215)
    system.command(final)
    settle(system, final)
    p.check_commands_valid()


def test_parameters_from_yaml_and_ros_args(tmp_path):
    yaml_file = tmp_path / "params.yaml"
    yaml_file.write_text(
        "com_ik:\n  ros__parameters:\n    model: v40\n    rate: 50.0\n    initial_ankle_distance: 0.12\n"
        "    initial_target_com_y: -0.06\n    tolerance: 0.0002\n"
        "/**:\n  ros__parameters:\n    status_rate: 5.0\n"
        "nao_sim:\n  ros__parameters:\n    model: v40\n    time_constant: 0.02\n")
    s = System(args=["--ros-args", "--params-file", str(yaml_file), "-p", "max_passes_per_tick:=4",
                     "-p", "feedback:=false", "-p", "rate:=40.0"])
    try:
        ik, sim = s.ik.settings, s.sim.settings
        assert (ik.model, ik.initial_ankle_distance, ik.initial_target_com_y, ik.tolerance) == \
            ("v40", 0.12, -0.06, 0.0002)
        assert (ik.max_passes_per_tick, ik.feedback, ik.rate, ik.status_rate) == (4, False, 40.0, 5.0)
        assert (sim.model, sim.time_constant, sim.status_rate) == ("v40", 0.02, 5.0)
        p = s.probe
        assert p.spin_until(lambda: p.ik_status and p.measured, 10.0)
        assert p.ik_status[-1].hardware_id == "nao_v40"
        target = (0.01, -0.06, 0.21)
        assert p.spin_until(lambda: p.measured_error(target) < REACHED, 6.0,
                            repeat=lambda: p.pub_target.publish(p.target(target)))
    finally:
        s.close()


@pytest.mark.parametrize("override, field", [("rate:=-1.0", "rate"), ("model:=v9", "model"),
                                              ("max_passes_per_tick:=0", "max_passes_per_tick"),
                                              ("rate:=fast", "rate"),
                                              ("initial_body_roll:=1.3", "initial_body_roll")])
def test_invalid_parameters_stop_the_node_with_a_message(override, field, capsys):
    from nao_com_ik_ros import com_ik_node

    domain = next_domain_id()
    import os
    old = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    try:
        code = com_ik_node.main(["com_ik_node", "--ros-args", "-p", override])
    finally:
        if old is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = old
    assert code == 2
    err = capsys.readouterr().err
    assert "invalid parameter" in err and field in err


def test_invalid_sim_parameter_stops_the_sim():
    from nao_com_ik_ros import nao_sim_driver
    from nao_com_ik_ros.exceptions import InvalidInputError

    context = new_context(["--ros-args", "-p", "initial_posture:=sit"])
    try:
        with pytest.raises(InvalidInputError) as info:
            nao_sim_driver.NaoSimDriver(context=context)
        assert info.value.field == "initial_posture"
    finally:
        rclpy.try_shutdown(context=context)


def test_namespaces_and_remaps():
    s = System(args=["--ros-args", "-r", "__ns:=/robot1", "-r", "joint_commands:=leg_commands"],
               ik_kwargs={"cli_args": ["--ros-args", "-r", "__node:=ik1"]},
               probe_kwargs={"ns": "/robot1", "ik": "ik1", "commands_topic": "leg_commands"})
    try:
        assert s.ik.get_fully_qualified_name() == "/robot1/ik1"
        p = s.probe
        target = (0.0, -0.045, 0.205)
        assert p.spin_until(lambda: p.measured_error(target) < REACHED, 10.0,
                            repeat=lambda: p.pub_target.publish(p.target(target)))
        st = p.last_ik_status()
        assert st.name == "ik1: solver"
        assert p.commands and p.commands[-1][0] == list(LEG_JOINT_NAMES)
    finally:
        s.close()
