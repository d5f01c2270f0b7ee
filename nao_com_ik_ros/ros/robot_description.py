"""``robot_description``: the URDF of the model in use, latched as robot_state_publisher does.

std_msgs/String, reliable, transient local, keep last 1: RViz's RobotModel display and any
node started later receive the one message at once. The topic is relative
(``/robot_description`` in the root namespace), like robot_state_publisher's. The URDF is
written from the package's own model data with simple visual shapes
(:func:`~nao_com_ik_ros.model.urdf_export.urdf_from_model`).
"""
from __future__ import annotations

from typing import Optional

from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from ..model import NaoModel
from ..model.urdf_export import urdf_from_model
from ..nodes.output_settings import RobotDescriptionSettings
from .parameters import SettingsParameters

TOPIC = "robot_description"


def robot_description_qos() -> QoSProfile:
    """Reliable, transient local, keep last 1 (robot_state_publisher's profile)."""
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publish_robot_description(node: Node, model: NaoModel) -> Optional[Publisher]:
    """Declare the ``publish_robot_description`` parameter (read-only) and, when it is true,
    publish ``model``'s URDF once on :data:`TOPIC`; returns the publisher (None when off)."""
    settings = SettingsParameters(node, RobotDescriptionSettings).settings
    if not settings.publish_robot_description:
        return None
    publisher = node.create_publisher(String, TOPIC, robot_description_qos())
    publisher.publish(String(data=urdf_from_model(model)))
    return publisher
