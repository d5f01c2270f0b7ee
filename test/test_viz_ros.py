"""What a ROS user looks at and plugs in, on real rclpy in process: robot_description (latched),
~/markers of both nodes, the forward-command output, their parameters, the floating base."""
from __future__ import annotations

import time

import numpy as np
import pytest

import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from visualization_msgs.msg import Marker, MarkerArray

from helpers_node_ros import new_context, qos, shutdown_nodes
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.stick_figure import stick_figure
from nao_com_ik_ros.model import LEG_JOINT_NAMES, load_model
from nao_com_ik_ros.model.urdf_export import urdf_from_model
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver
from nao_com_ik_ros.nodes.scene import sim_torso_pose
from nao_com_ik_ros.ros.robot_description import robot_description_qos

KINEMATIC = Parameter("physics", value=False)
AUTOSTART = Parameter("autostart", value=True)  # com_ik commands from start-up, no ~/enable call
DIRECT = Parameter("motion", value="direct")  # each command solved as given: no measured posture needed


class Harness:
    """A context, an executor, the nodes under test and a listener node."""

    def __init__(self) -> None:
        self.context = new_context()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list = []
        self.listener = self.add(Node("test_listener", context=self.context))

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout: float = 5.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)
            if predicate():
                return True
        return bool(predicate())

    def close(self) -> None:
        shutdown_nodes(*reversed(self.nodes), context=self.context)


@pytest.fixture
def harness():
    h = Harness()
    try:
        yield h
    finally:
        h.close()


def markers_by_key(array: MarkerArray) -> dict[tuple[str, int], Marker]:
    return {(m.ns, m.id): m for m in array.markers}


def points_of(m: Marker) -> np.ndarray:
    return np.array([(p.x, p.y, p.z) for p in m.points])


def position_of(m: Marker) -> np.ndarray:
    return np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])


# --------------------------------------------------------------------------- robot_description

def test_a_subscriber_started_later_receives_robot_description(harness):
    sim = harness.add(NaoSimDriver(context=harness.context,
                                   parameter_overrides=[KINEMATIC, Parameter("model", value="v40")]))
    harness.spin_until(lambda: False, 0.3)  # the one message is out before anyone listens
    received = []
    harness.listener.create_subscription(String, "/robot_description", received.append,
                                         robot_description_qos())
    assert harness.spin_until(lambda: received, 5.0), "no robot_description for a late subscriber"
    assert len(received) == 1
    assert received[0].data == urdf_from_model(load_model("v40"))
    (info,) = harness.listener.get_publishers_info_by_topic("/robot_description")
    assert info.node_name == sim.get_name()
    assert info.qos_profile.durability == rclpy.qos.DurabilityPolicy.TRANSIENT_LOCAL
    assert info.qos_profile.reliability == rclpy.qos.ReliabilityPolicy.RELIABLE


def test_robot_description_off_leaves_the_topic_to_robot_state_publisher(harness):
    sim = harness.add(NaoSimDriver(context=harness.context, parameter_overrides=[
        KINEMATIC, Parameter("publish_robot_description", value=False)]))
    harness.spin_until(lambda: False, 0.2)
    assert sim.robot_description is None
    assert harness.listener.get_publishers_info_by_topic("/robot_description") == []


# --------------------------------------------------------------------------- markers

def receive_markers(harness, topic: str, count: int = 1, timeout: float = 5.0) -> list[MarkerArray]:
    arrays: list[MarkerArray] = []
    harness.listener.create_subscription(MarkerArray, topic, arrays.append, qos())
    assert harness.spin_until(lambda: len(arrays) >= count, timeout), f"no {topic}"
    return arrays


def test_sim_markers_show_the_measured_state(harness):
    sim = harness.add(NaoSimDriver(context=harness.context, parameter_overrides=[
        KINEMATIC, Parameter("marker_rate", value=20.0)]))
    harness.spin_until(lambda: False, 0.2)
    assert sim.markers.publish() is None  # nobody subscribes: nothing built, nothing sent
    arrays = receive_markers(harness, "/nao_sim/markers", count=2)
    first, last = markers_by_key(arrays[0]), markers_by_key(arrays[-1])
    assert set(first) == set(last)  # stable namespaces and ids
    assert {ns for ns, _ in first} == {"measured_com", "measured_com_ground", "stick_figure", "soles"}
    for m in arrays[-1].markers:
        assert m.header.frame_id == "support" and m.action == Marker.ADD
        assert 0.0 < m.lifetime.sec + 1e-9 * m.lifetime.nanosec <= 1.0
    # The robot stands still (no commands): the scene is the simulator's state now.
    np.testing.assert_allclose(position_of(last[("measured_com", 0)]), sim.sim.measured_com(), atol=1e-9)
    ground = last[("measured_com_ground", 0)]
    np.testing.assert_allclose(position_of(ground)[:2], sim.sim.measured_com()[:2], atol=1e-9)
    assert position_of(ground)[2] == pytest.approx(-sim.sim.model.legs.foot_height)
    figure = stick_figure(sim.sim.model, sim.sim.servos.position_dict(), *sim_torso_pose(sim.sim))
    joints = points_of(last[("stick_figure", 1)])
    for name in ("LHip", "RKnee", "LAnkle", "RShoulder", "Neck"):
        assert np.min(np.linalg.norm(joints - figure.points[name], axis=1)) < 1e-9, name
    for index, side in enumerate("LR"):
        outline = points_of(last[("soles", index)])
        np.testing.assert_allclose(outline[:-1], figure.outlines[side], atol=1e-9)
        np.testing.assert_allclose(outline[-1], outline[0])  # closed
    # The left sole is W's: flat on the ground plane, its ankle at W's origin.
    np.testing.assert_allclose(points_of(last[("soles", 0)])[:, 2], -sim.sim.model.legs.foot_height, atol=1e-9)
    np.testing.assert_allclose(figure.points["LAnkle"], 0.0, atol=1e-9)


def test_com_ik_markers_show_target_com_and_polygon(harness):
    # motion direct: the commanded posture without a simulator's joint_states (the planned
    # ZMP's markers during a motion: test_motion_follower)
    ik = harness.add(ComIkNode(context=harness.context,
                               parameter_overrides=[AUTOSTART, DIRECT, Parameter("marker_rate", value=20.0)]))
    assert harness.spin_until(lambda: ik.controller.com is not None, 5.0)
    arrays = receive_markers(harness, "/com_ik/markers")
    c = ik.controller
    m = markers_by_key(arrays[-1])
    assert {ns for ns, _ in m} == {"target_com", "commanded_com", "commanded_com_ground", "support_polygon"}
    np.testing.assert_allclose(position_of(m[("target_com", 0)]), c.target, atol=1e-12)
    np.testing.assert_allclose(position_of(m[("commanded_com", 0)]), c.com, atol=1e-12)
    polygon = points_of(m[("support_polygon", 0)])
    np.testing.assert_allclose(polygon[:-1, :2], c.last_result.support_polygon, atol=1e-12)
    np.testing.assert_allclose(polygon[-1], polygon[0])
    np.testing.assert_allclose(polygon[:, 2], -c.model.legs.foot_height)
    assert len(polygon) == len(c.last_result.support_polygon) + 1 >= 5  # two soles' hull


# --------------------------------------------------------------------------- command outputs

def test_forward_command_equals_the_joint_state_command_in_the_configured_order(harness):
    order = list(reversed(LEG_JOINT_NAMES))
    ik = harness.add(ComIkNode(context=harness.context, parameter_overrides=[
        AUTOSTART, DIRECT, Parameter("outputs", value=["joint_state", "forward_command"]),
        Parameter("forward_command_joints", value=order)]))
    states, forwards = [], []
    harness.listener.create_subscription(JointState, "/joint_commands", states.append, qos())
    harness.listener.create_subscription(Float64MultiArray, "/leg_position_controller/commands",
                                         forwards.append, qos())
    target = harness.listener.create_publisher(PointStamped, "/com_ik/target_com", qos())
    assert harness.spin_until(lambda: len(states) > 5 and len(forwards) > 5)
    msg = PointStamped()
    msg.header.frame_id, msg.point.x, msg.point.y, msg.point.z = "support", 0.02, -0.05, 0.21
    target.publish(msg)
    count = len(forwards)
    assert harness.spin_until(lambda: len(forwards) > count + 20)
    commanded = {tuple(dict(zip(s.name, s.position))[n] for n in order) for s in states}
    assert len(commanded) >= 2  # the command changed with the target
    for f in forwards:
        assert len(f.data) == 12
        assert tuple(f.data) in commanded
    assert ik.outputs.joint_state
    # Run time: the JointState output off, the forward command goes on.
    assert ik.set_parameters([Parameter("outputs", value=["forward_command"])])[0].successful
    harness.spin_until(lambda: False, 0.1)
    states_before, forwards_before = len(states), len(forwards)
    harness.spin_until(lambda: False, 0.3)
    assert len(states) == states_before and len(forwards) > forwards_before + 5


def test_bad_output_parameters_are_refused_with_the_reason(harness):
    ik = harness.add(ComIkNode(context=harness.context))
    cases = [
        (Parameter("outputs", value=["joint_state", "joint_position"]), "joint_position"),
        (Parameter("outputs", Parameter.Type.STRING_ARRAY, []), "at least one"),
        (Parameter("outputs", value=["joint_state", "joint_state"]), "more than once"),
        (Parameter("forward_command_joints", value=["LKneePitch", "HeadYaw"]), "HeadYaw"),
        (Parameter("forward_command_joints", value=["LKneePitch", "LKneePitch"]), "more than once"),
        (Parameter("marker_rate", value=0.0), "marker_rate"),
        (Parameter("marker_rate", value="fast"), "Type.DOUBLE"),  # rclpy checks the type
    ]
    for parameter, words in cases:
        (result,) = ik.set_parameters([parameter])
        assert not result.successful, parameter.name
        assert words in result.reason, (parameter.name, result.reason)
    assert ik.outputs.settings.outputs == ("joint_state", "joint_trajectory")  # nothing changed (the default)
    assert ik.markers.lifetime == pytest.approx(0.6)  # three periods at 5 Hz
    assert ik.set_parameters([Parameter("marker_rate", value=2.0)])[0].successful  # at run time
    assert ik.markers.lifetime == pytest.approx(1.5)
    assert ik.markers._timer.timer_period_ns == 500_000_000
    assert tuple(ik.get_parameter("forward_command_joints").value) == LEG_JOINT_NAMES
    with pytest.raises(InvalidInputError, match="outputs"):
        harness.add(ComIkNode("com_ik_bad", context=harness.context,
                              parameter_overrides=[Parameter("outputs", value=["motor_torques"])]))


def test_the_joint_trajectory_output_is_on_by_default_and_can_be_turned_off(harness):
    ik = harness.add(ComIkNode(context=harness.context))
    assert ik.outputs.joint_state and ik.outputs.joint_trajectory
    assert ik.set_parameters([Parameter("outputs", value=["joint_state"])])[0].successful
    assert ik.outputs.joint_state and not ik.outputs.joint_trajectory


# --------------------------------------------------------------------------- the floating base

def test_floating_base_on_tf_where_tf2_msgs_imports(harness):
    sim = harness.add(NaoSimDriver(context=harness.context, parameter_overrides=[KINEMATIC]))
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        assert sim.floating_base is None  # said once at start-up; the markers need no TF
        return
    received = []
    harness.listener.create_subscription(TFMessage, "/tf", received.append, qos())
    assert harness.spin_until(lambda: received, 5.0)
    (t,) = received[-1].transforms
    assert (t.header.frame_id, t.child_frame_id) == ("support", "torso")
    _, origin = sim_torso_pose(sim.sim)
    v = t.transform.translation
    np.testing.assert_allclose((v.x, v.y, v.z), origin, atol=1e-6)


def test_the_floating_base_transform_puts_the_torso_where_the_simulator_has_it():
    """The transform's content (built with geometry_msgs, which the wheels have), also for a
    robot lying on its back (pitch 90°, where roll/pitch/yaw would lose the rotation)."""
    from geometry_msgs.msg import TransformStamped

    from nao_com_ik_ros.kinematics.forward_kinematics import com_in_torso
    from nao_com_ik_ros.kinematics.rotations import quaternion_to_matrix, rpy_to_matrix
    from nao_com_ik_ros.nodes.simulated_nao import SimSettings, SimulatedNao
    from nao_com_ik_ros.ros.floating_base import fill_transform

    sim = SimulatedNao(SimSettings())
    from nao_com_ik_ros.nodes.stance_command import StanceCommand

    sim.follow_stance(StanceCommand("planted", "double", (0.04, -0.1, 0.0), 0.0))  # a step stance: W turned from the ankle line
    rotation, origin = sim_torso_pose(sim)
    for rot, pos in ((rotation, origin), (rpy_to_matrix(0.2, np.pi / 2, -0.7), np.array([0.1, 0.0, -0.2]))):
        t = fill_transform(TransformStamped(), rclpy.time.Time().to_msg(), rot, pos)
        q, v = t.transform.rotation, t.transform.translation
        np.testing.assert_allclose(quaternion_to_matrix(q.x, q.y, q.z, q.w), rot, atol=1e-12)
        np.testing.assert_allclose((v.x, v.y, v.z), pos, atol=1e-15)
    q = fill_transform(TransformStamped(), rclpy.time.Time().to_msg(), rotation, origin).transform.rotation
    com = quaternion_to_matrix(q.x, q.y, q.z, q.w) @ com_in_torso(sim.model, sim.servos.position_dict()) + origin
    np.testing.assert_allclose(com, sim.measured_com(), atol=1e-12)
