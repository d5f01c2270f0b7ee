"""The facade on a real rclpy (runs only where ROS 2 is installed and sourced)."""

from __future__ import annotations

import array
import os

import pytest

rclpy = pytest.importorskip("rclpy")

if os.environ.get("NAO_COM_IK_BACKEND", "").lower() == "dds":
    pytest.skip("NAO_COM_IK_BACKEND=dds selects the DDS backend", allow_module_level=True)

import nao_com_ik_ros.ros as facade  # noqa: E402
from nao_com_ik_ros.ros import conversions as cv  # noqa: E402
from nao_com_ik_ros.ros import messages  # noqa: E402


def test_facade_is_rclpy():
    import rclpy.node
    import sensor_msgs.msg

    assert facade.BACKEND == "rclpy"
    assert facade.Node is rclpy.node.Node
    assert messages.JointState is sensor_msgs.msg.JointState


def test_conversions_on_real_messages():
    js = cv.joint_state(None, ["a"], [1], velocities=[0.5])
    assert isinstance(js.position, array.array)
    assert cv.read_joint_state(js) == (["a"], [1.0], [0.5], [])
    status = cv.diagnostic_status(cv.ERROR, "n", "m", "h", {"k": 1.5})
    assert status.level == b"\x02" and cv.status_level(status) == cv.ERROR
    assert cv.read_point_stamped(cv.point_stamped(1.5, "support", (1, 2, 3))) == ("support", (1.0, 2.0, 3.0))


def test_node_round_trip_on_rclpy():
    facade.init(args=[])
    try:
        node = facade.Node("facade_test")
        received = []
        node.create_subscription(messages.Float64, "facade_test_topic", received.append,
                                 facade.QoSProfile(depth=10))
        publisher = node.create_publisher(messages.Float64, "facade_test_topic", facade.QoSProfile(depth=10))
        executor = facade.SingleThreadedExecutor()
        executor.add_node(node)
        for _ in range(50):
            publisher.publish(cv.float64(2.0))
            executor.spin_once(timeout_sec=0.05)
            if received:
                break
        assert received and received[0].data == 2.0
        node.destroy_node()
    finally:
        facade.try_shutdown()
