"""The floating base on ``/tf``: where the torso is in the support frame (``support`` → ``torso``).

robot_state_publisher, fed by ``joint_states`` and the URDF, publishes every link relative
to ``torso``; this one transform puts that tree into ``support``, so the RobotModel in RViz
(fixed frame ``support``) stands where the markers are. It needs ``tf2_msgs``, which a ROS 2
install has and the Jazzy wheels do not: without it :func:`floating_base_broadcaster` returns
None and the reason, for the node to log once. Transforms are sent only while ``/tf`` has
subscribers.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile

from ..kinematics.rotations import matrix_to_quaternion

TF_MISSING = ("tf2_msgs is not installed (the ROS 2 Jazzy wheels do not include it): the floating "
              "base support -> torso is not broadcast on /tf; ~/markers show the robot in 'support' "
              "without TF, and a sourced ROS 2 install adds it")


def fill_transform(transform: TransformStamped, stamp: Time, rotation, origin) -> TransformStamped:
    """Set ``transform``'s stamp and its child frame's pose in the parent frame: axes
    ``rotation`` (3×3) and ``origin`` (m)."""
    transform.header.stamp = stamp
    v = transform.transform.translation
    v.x, v.y, v.z = (float(c) for c in origin)
    q = transform.transform.rotation
    q.x, q.y, q.z, q.w = matrix_to_quaternion(np.asarray(rotation, dtype=float))
    return transform


class FloatingBaseBroadcaster:
    """Sends ``parent`` → ``child`` on ``/tf`` (reliable, keep last 100, as tf2_ros broadcasts)."""

    def __init__(self, node: Node, message_type, parent: str = "support", child: str = "torso") -> None:
        self._type = message_type
        self.publisher = node.create_publisher(message_type, "/tf", QoSProfile(depth=100))
        self._transform = TransformStamped()
        self._transform.header.frame_id, self._transform.child_frame_id = parent, child

    def publish(self, stamp: Time, pose: Callable[[], tuple[np.ndarray, np.ndarray]]) -> bool:
        """Send the child's pose ``pose()`` = (axes 3×3, origin m) in the parent frame, at
        ``stamp``, if anyone listens; ``pose`` is called only then. True when sent."""
        if self.publisher.get_subscription_count() == 0:
            return False
        fill_transform(self._transform, stamp, *pose())
        self.publisher.publish(self._type(transforms=[self._transform]))
        return True


def floating_base_broadcaster(node: Node) -> tuple[Optional[FloatingBaseBroadcaster], Optional[str]]:
    """The broadcaster where ``tf2_msgs`` imports, else None and :data:`TF_MISSING`."""
    try:
        from tf2_msgs.msg import TFMessage  # noqa: PLC0415  (a ROS install has it; the wheels do not)
    except ImportError:
        return None, TF_MISSING
    return FloatingBaseBroadcaster(node, TFMessage), None
