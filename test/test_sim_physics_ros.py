"""The closed loop through MuJoCo: com_ik + nao_sim (physics, the default) on rclpy.

What only physics shows, through the nodes: a reachable target whose COM projection leaves
the soles makes the robot fall and nao_sim say so; ~/reset stands it up again; at rest the
measured centre of pressure lies inside the soles and under the COM.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from std_srvs.srv import Trigger

from helpers_node_ros import Probe, new_context, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

pytest.importorskip("mujoco")

OK, WARN, ERROR = 0, 1, 2
STAND = (0.01, -0.05, 0.22)
SOLE_HALF_LENGTH, SOLE_HALF_WIDTH = 0.08, 0.044


class PhysicsLoop:
    def __init__(self):
        self.context = new_context()
        self.executor = SingleThreadedExecutor(context=self.context)
        # each command served as given (the smooth motion through MuJoCo: test_motion_node_ros.py)
        from rclpy.parameter import Parameter
        self.ik = ComIkNode(context=self.context, parameter_overrides=[Parameter("motion", value="direct")])
        self.sim = NaoSimDriver(context=self.context, cli_args=sim_follows())
        for n in (self.ik, self.sim):
            self.executor.add_node(n)
        self.probe = Probe(self.executor, context=self.context)
        self.cop: list[tuple[float, float, float]] = []
        from geometry_msgs.msg import PointStamped
        self.probe.node.create_subscription(PointStamped, "/nao_sim/cop",
                                            lambda m: self.cop.append((m.point.x, m.point.y, m.point.z)), 10)
        self.reset_client = self.probe.node.create_client(Trigger, "/nao_sim/reset")
        self.last = STAND

    def move_to(self, target, seconds=1.5):
        self.probe.ramp_target(self.last, target, seconds)
        self.last = tuple(target)

    def reset(self):
        assert self.probe.spin_until(lambda: self.reset_client.service_is_ready(), 5.0)
        future = self.reset_client.call_async(Trigger.Request())
        assert self.probe.spin_until(future.done, 5.0)
        return future.result()

    def close(self):
        shutdown_nodes(self.probe, self.ik, self.sim, context=self.context)


@pytest.fixture(scope="module")
def loop():
    s = PhysicsLoop()
    p = s.probe
    assert p.spin_until(lambda: p.measured and p.ik_status and p.sim_status and s.cop, 15.0)
    assert s.sim.physics
    p.enable()  # from the measured posture: the stand the robot is in
    p.ramp_target(tuple(s.ik.controller.target), STAND, 0.5)
    yield s
    s.close()


def test_reachable_target_reached_by_the_physical_robot(loop):
    p = loop.probe
    target = (0.015, -0.04, 0.205)
    loop.move_to(target)
    assert p.spin_until(lambda: p.measured_error(target) < 0.5e-3, 5.0), p.measured_error(target)
    assert "fallen" not in p.sim_status[-1].message  # a slip WARN of ~2 mm may come and go
    p.check_commands_valid()


def test_at_rest_the_cop_is_inside_the_soles_and_under_the_com(loop):
    p = loop.probe
    loop.move_to(STAND, 1.0)
    p.spin(1.0)
    cop, com = np.array(loop.cop[-1]), np.array(p.measured[-1])
    assert cop[2] == pytest.approx(-0.0451, abs=1.5e-3)  # on the floor: the soles, below the ankles
    np.testing.assert_allclose(cop[:2], com[:2], atol=1e-3)
    # inside the hull of the two soles (rectangles around x ~ 0.02 m under each ankle)
    d = loop.ik.controller.ankle_distance
    assert -0.06 < cop[0] < 0.10 and -d - SOLE_HALF_WIDTH < cop[1] < SOLE_HALF_WIDTH
    values = p.sim_status[-1].values
    left, right = float(values["left_normal_force_n"]), float(values["right_normal_force_n"])
    assert left > 10.0 and right > 10.0 and math.isclose(left + right, 5.3054 * 9.81, rel_tol=0.05)


def test_projection_outside_the_soles_falls_and_reset_stands_it_up(loop):
    p = loop.probe
    # the margin check off (it would refuse this target: its COM projection leaves the soles)
    from rclpy.parameter import Parameter
    assert loop.ik.set_parameters([Parameter("min_support_margin", value=-1.0)])[0].successful
    behind_heels = (-0.075, -0.05, 0.20)  # converges in the solver, but behind the heels
    loop.move_to(behind_heels, 1.0)
    assert p.spin_until(lambda: p.sim_status[-1].level == ERROR and "fallen" in p.sim_status[-1].message, 8.0), \
        p.sim_status[-1]
    assert p.last_ik_status().values["status"] == "converged"  # kinematically fine
    assert p.last_ik_status().message.startswith("statically unstable")
    # back to standing: first the command, then the robot
    p.pub_target.publish(p.target(STAND))
    loop.last = STAND
    p.spin(0.3)
    result = loop.reset()
    assert result.success, result.message
    assert p.spin_until(lambda: p.sim_status[-1].level == OK, 5.0), p.sim_status[-1]
    assert p.spin_until(lambda: p.measured_error(STAND) < 0.5e-3, 5.0), p.measured_error(STAND)
    assert loop.ik.set_parameters([Parameter("min_support_margin", value=0.0)])[0].successful


def test_margin_check_refuses_the_same_target_and_the_robot_stays_up(loop):
    p = loop.probe
    loop.move_to(STAND, 0.5)
    p.spin(0.5)
    p.pub_target.publish(p.target((-0.075, -0.05, 0.20)))
    assert p.spin_until(lambda: p.last_ik_status().level == ERROR
                        and "min_support_margin" in p.last_ik_status().message, 5.0), p.last_ik_status()
    p.spin(1.0)
    assert p.sim_status[-1].level != ERROR and p.measured_error(STAND) < 1e-3
