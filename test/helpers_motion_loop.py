"""The two real nodes in one process for the motion tests: com_ik (smooth motion, the
default) and nao_sim (MuJoCo physics, following com_ik's stance), one executor, a Probe, and
recorders of com_ik's reference, planned ZMP and joint trajectories and of nao_sim's CoP."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from helpers_node_ros import Probe, new_context, qos, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

ERROR = 2


class Loop:
    """com_ik and nao_sim with their parameter overrides (none: com_ik's defaults, smooth
    motion; nao_sim's, MuJoCo at real time), spun by one SingleThreadedExecutor."""

    def __init__(self, ik_parameters: Sequence[Parameter] = (), sim_parameters: Sequence[Parameter] = (),
                 ready_timeout: float = 15.0):
        self.context = new_context()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.ik = ComIkNode(context=self.context, parameter_overrides=list(ik_parameters))
        self.sim = NaoSimDriver(context=self.context, cli_args=sim_follows(),
                                parameter_overrides=list(sim_parameters))
        for n in (self.ik, self.sim):
            self.executor.add_node(n)
        self.probe = p = Probe(self.executor, context=self.context)
        node = p.node
        self.reference, self.zmp, self.cop, self.trajectories = [], [], [], []
        node.create_subscription(PointStamped, "/com_ik/com_reference", lambda m: self.reference.append(m), qos())
        node.create_subscription(PointStamped, "/com_ik/zmp", lambda m: self.zmp.append(m), qos())
        node.create_subscription(PointStamped, "/nao_sim/cop",
                                 lambda m: self.cop.append((m.point.x, m.point.y)), qos())
        node.create_subscription(JointTrajectory, "/com_ik/joint_trajectory", self.trajectories.append, qos())
        self.pub_support = node.create_publisher(String, "/com_ik/support", qos())
        self.pub_other = node.create_publisher(PointStamped, "/com_ik/other_ankle", qos())
        self.pub_path = node.create_publisher(Path, "/com_ik/com_path", qos())
        assert p.spin_until(lambda: p.measured and p.sim_status, ready_timeout)
        p.enable()

    def close(self):
        shutdown_nodes(self.probe, self.ik, self.sim, context=self.context)

    def fallen(self) -> bool:
        return any(s.level == ERROR and "fallen" in s.message for s in self.probe.sim_status)

    def lifted(self) -> bool:
        return any("lifted" in s.message for s in self.probe.sim_status)

    def settled_at(self, target, timeout=6.0, repeat=None, other_ankle=None) -> bool:
        """Until com_ik's motion to ``target`` (and ``other_ankle``) has ended, the measured COM
        within 1 mm of it and the status saying settled."""
        p = self.probe
        controller = self.ik.controller

        def done() -> bool:
            follower = controller.follower
            return (follower.started and not follower.moving and np.allclose(controller.target, target)
                    and (other_ankle is None or np.allclose(follower.reference.stance.other_ankle, other_ankle))
                    and p.measured_error(target) < 1e-3 and p.last_ik_status().values.get("motion") == "settled")

        return p.spin_until(done, timeout, repeat=repeat, every=0.25)
