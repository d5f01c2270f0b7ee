"""The com_ik node on rclpy with a tiny per-tick budget: the unreachable verdict's cold solve
runs over many ticks, joint_commands keep coming (the last posture held) and the status says
so, the verdict published is solve()'s to the bit, and destroying the node ends its solver
thread."""
from __future__ import annotations

import numpy as np

from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from helpers_node_ros import Probe, new_context, shutdown_nodes
from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES

WARN = 1
FAR = ((0.35, -0.25, 0.45), (0.05, -0.08), 0.12)  #: COM (m), roll/pitch (rad), ankle distance (m)


def test_verdict_over_many_ticks_is_solves_and_commands_keep_coming():
    context = new_context()
    executor = SingleThreadedExecutor(context=context)
    ik = ComIkNode(context=context, parameter_overrides=[
        Parameter("time_budget_per_tick", value=1e-5),  # a slice: up to the solver's next checkpoint
        Parameter("status_rate", value=1000.0),  # every tick's status
        Parameter("min_support_margin", value=-1.0),  # far postures leave the support polygon
        Parameter("motion", value="direct"),  # the solver's verdict, not a planned motion
        Parameter("autostart", value=True)])  # no simulator: the initial command, at once
    executor.add_node(ik)
    probe = Probe(executor, context=context)
    thread = ik.controller._runner._shared.thread
    try:
        assert probe.spin_until(lambda: probe.commands and probe.ik_status, 10.0)
        (com, rpy, d) = FAR

        def send():
            probe.pub_distance.publish(probe.distance(d))
            probe.pub_orientation.publish(probe.orientation(rpy_to_quaternion(*rpy, 0.0)))
            probe.pub_target.publish(probe.target(com))

        def shown():
            st = probe.last_ik_status()
            return st is not None and np.allclose([float(v) for v in st.values["target"].split(",")], com)

        assert probe.spin_until(shown, 6.0, repeat=send), probe.last_ik_status()
        seen = len(probe.ik_status)
        commands_when = {}  # joint_commands received by the first and the last pending status

        def verdict() -> bool:
            st = probe.last_ik_status()
            if int(st.values.get("pending_ticks", "0")) > 0:
                commands_when.setdefault("first", len(probe.commands))
                commands_when["last"] = len(probe.commands)
            return st.values["status"] == "unreachable"

        assert probe.spin_until(verdict, 30.0), probe.last_ik_status()
        pending = [st for st in probe.ik_status[seen:] if int(st.values.get("pending_ticks", "0")) > 0]
        assert pending, "the cold solve ended within one tick"
        assert all(st.level == WARN and st.values["status"] == "max_iterations" for st in pending)
        assert commands_when["last"] > commands_when["first"]  # the last posture published meanwhile
        c = ik.controller
        reference = ComIkSolver(model="v50", tolerance=c.settings.tolerance).solve(
            c.target, c.torso_rpy[:2], feet="planted", other_ankle=(0.0, -c.ankle_distance, 0.0))
        assert str(reference.status) == "unreachable"
        names, positions = probe.commands[-1]
        assert names == list(LEG_JOINT_NAMES)
        assert positions == [reference.joint_positions[n] for n in LEG_JOINT_NAMES]
        probe.check_commands_valid()
    finally:
        shutdown_nodes(probe, ik, context=context)
    assert not thread.is_alive()  # destroy_node ended it
