"""One stance for both nodes, on rclpy: com_ik publishes the stance it accepted on ~/stance
and nao_sim follows it alone, so a refused stance command leaves both where they were;
r_ankle_support targets land on the right ankle's frame in every stance; overlapping soles
are refused with the reason."""
from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String

from helpers_node_ros import Probe, new_context, qos, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

OK, WARN, ERROR = 0, 1, 2
REACHED = 0.5e-3
OVER_LEFT, OVER_RIGHT = (0.01, -0.01, 0.22), (0.01, -0.09, 0.22)


class Loop:
    """com_ik + nao_sim (kinematic servos, fast) + a probe that also commands the stance."""

    def __init__(self):
        self.context = new_context()
        self.executor = SingleThreadedExecutor(context=self.context)
        # the stance plumbing with each command served as given (a smooth motion's sequenced
        # stance changes: test_motion_node_ros.py)
        self.ik = ComIkNode(context=self.context, parameter_overrides=[Parameter("motion", value="direct")])
        self.sim = NaoSimDriver(context=self.context, cli_args=sim_follows(), parameter_overrides=[
            Parameter("physics", value=False), Parameter("time_constant", value=0.0),
            Parameter("velocity_scale", value=100.0)])
        for n in (self.ik, self.sim):
            self.executor.add_node(n)
        self.probe = p = Probe(self.executor, context=self.context)
        self.pub_support = p.node.create_publisher(String, "/com_ik/support", qos())
        self.pub_other = p.node.create_publisher(PointStamped, "/com_ik/other_ankle", qos())
        assert p.spin_until(lambda: p.measured, 10.0)
        p.enable()
        assert p.spin_until(lambda: p.stances and p.ik_com, 5.0)

    def close(self):
        shutdown_nodes(self.probe, self.ik, self.sim, context=self.context)

    def send_until(self, publish, done, timeout=5.0):
        assert self.probe.spin_until(done, timeout, repeat=publish), self.probe.last_ik_status()

    def support(self, text):
        self.send_until(lambda: self.pub_support.publish(String(data=text)),
                        lambda: self.probe.stances[-1]["support"] == text)

    def other_ankle(self, xyz):
        self.send_until(lambda: self.pub_other.publish(self.probe.target(xyz)),
                        lambda: np.allclose(self.probe.stances[-1]["other_ankle"], xyz))

    def reach(self, target, frame="support", expected=None):
        p = self.probe
        expected = target if expected is None else expected
        self.send_until(lambda: p.pub_target.publish(p.target(target, frame)),
                        lambda: p.ik_com and np.linalg.norm(np.subtract(p.ik_com[-1], expected)) < 1e-4
                        and p.measured_error(expected) < REACHED)

    def same_stance(self):
        """com_ik's accepted stance, the latched ~/stance and nao_sim's are one."""
        p, accepted = self.probe, self.ik.controller.accepted_stance
        assert p.spin_until(lambda: self.sim.sim.stance == accepted, 2.0), (self.sim.sim.stance, accepted)
        latched = p.stances[-1]
        assert (latched["support"], tuple(latched["other_ankle"])) == (accepted.support, accepted.other_ankle)
        # and both express the COM in the same W: the measured COM sits on the commanded one
        assert p.spin_until(lambda: np.linalg.norm(np.subtract(p.measured[-1], p.ik_com[-1])) < REACHED, 3.0)


@pytest.fixture
def loop():
    s = Loop()
    yield s
    s.close()


def test_a_refused_support_leaves_both_nodes_in_the_same_stance(loop):
    p = loop.probe
    loop.reach(OVER_LEFT)
    loop.support("left")
    loop.other_ankle((0.0, -0.1, 0.02))  # the right foot 2 cm up
    loop.same_stance()
    # double support while the foot is up: com_ik refuses, and nao_sim never hears of it
    assert p.spin_until(lambda: p.last_ik_status().level == ERROR, 3.0,
                        repeat=lambda: loop.pub_support.publish(String(data="double")))
    assert p.last_ik_status().values["rejected_field"] == "support.data"
    assert "put it down" in p.last_ik_status().message
    p.spin(0.3)
    assert p.stances[-1]["support"] == "left" and loop.sim.sim.support == "left"
    loop.same_stance()
    # an ankle distance com_ik refuses (out of range) is not taken by the simulator either
    assert p.spin_until(lambda: p.last_ik_status().values.get("rejected_field") == "ankle_distance.data", 3.0,
                        repeat=lambda: p.pub_distance.publish(p.distance(0.5)))
    p.spin(0.3)
    assert loop.sim.sim.other_ankle == (0.0, -0.1, 0.02)
    loop.same_stance()


def test_r_ankle_support_target_in_right_support_is_a_target_in_w(loop):
    loop.reach(OVER_RIGHT)
    loop.support("right")
    loop.same_stance()
    # W's origin is the right ankle now: r_ankle_support (0.01, 0.01, 0.215) is that point in W
    loop.reach((0.01, 0.01, 0.215), "r_ankle_support")
    loop.same_stance()


def test_r_ankle_support_target_in_a_step_stance_takes_the_other_ankle_x(loop):
    loop.other_ankle((0.04, -0.1, 0.0))  # the right foot 4 cm ahead, both feet bearing weight
    loop.reach((-0.01, 0.05, 0.21), "r_ankle_support", expected=(0.03, -0.05, 0.21))
    assert loop.ik.controller.target == pytest.approx((0.03, -0.05, 0.21))
    loop.same_stance()


def test_an_overlapping_stance_is_refused_with_the_reason(loop):
    p = loop.probe
    before = loop.ik.controller.accepted_stance
    assert p.spin_until(lambda: "overlap" in p.last_ik_status().message, 3.0,
                        repeat=lambda: loop.pub_other.publish(p.target((0.0, -0.02, 0.0))))
    st = p.last_ik_status()
    assert st.level == ERROR and st.values["rejected_field"] == "other_ankle.point"
    assert "soles would overlap by" in st.values["rejected_reason"]
    p.spin(0.3)
    assert loop.ik.controller.stance == before and loop.sim.sim.stance == before
    loop.same_stance()
