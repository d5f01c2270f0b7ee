"""com_ik's command outputs besides ``joint_commands``: the ros2_control shapes.

Parameters (declared here, :class:`~nao_com_ik_ros.nodes.output_settings.CommandOutputSettings`):
``outputs`` picks the outputs that are on, ``forward_command_joints`` the joint order of
the forward-command output. Both may change while the node runs; a bad value is refused
with the reason.

* ``joint_state``: ``joint_commands`` (sensor_msgs/JointState), published by the node itself;
  :attr:`CommandOutputs.joint_state` says whether it is on.
* ``forward_command``: ``leg_position_controller/commands`` (std_msgs/Float64MultiArray):
  the commanded positions (rad) in ``forward_command_joints`` order, each tick, as a
  ``forward_command_controller/ForwardCommandController`` (``interface_name: position``) of
  that name expects (``config/ros2_controllers.yaml``). Remap the topic for a controller of
  another name.
* ``joint_trajectory``: ``~/joint_trajectory`` (trajectory_msgs/JointTrajectory) of each
  planned motion, published by the node itself (while someone subscribes);
  :attr:`CommandOutputs.joint_trajectory` says whether it is on.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64MultiArray

from ..nodes.output_settings import CommandOutputSettings
from .parameters import SettingsParameters

FORWARD_COMMAND_TOPIC = "leg_position_controller/commands"


class CommandOutputs:
    """The ``outputs`` / ``forward_command_joints`` parameters of ``node`` and the
    forward-command publisher (created while that output is on)."""

    def __init__(self, node: Node, qos: QoSProfile) -> None:
        self._node, self._qos = node, qos
        self._forward = None
        self._message = Float64MultiArray()
        self.parameters = SettingsParameters(node, CommandOutputSettings, apply=self._apply)
        self._apply(self.parameters.settings)

    @property
    def settings(self) -> CommandOutputSettings:
        return self.parameters.settings

    @property
    def joint_state(self) -> bool:
        """True while ``joint_commands`` (sensor_msgs/JointState) is on."""
        return "joint_state" in self.settings.outputs

    @property
    def joint_trajectory(self) -> bool:
        """True while ``~/joint_trajectory`` (trajectory_msgs/JointTrajectory) is on."""
        return "joint_trajectory" in self.settings.outputs

    def _apply(self, settings: CommandOutputSettings) -> None:
        on = "forward_command" in settings.outputs
        if on and self._forward is None:
            self._forward = self._node.create_publisher(Float64MultiArray, FORWARD_COMMAND_TOPIC, self._qos)
        elif not on and self._forward is not None:
            self._node.destroy_publisher(self._forward)
            self._forward = None
        self._joints = tuple(settings.forward_command_joints)

    def publish(self, positions: Mapping[str, float]) -> None:
        """Send the command ``positions`` (joint name -> rad) on the outputs that are on."""
        if self._forward is not None:
            self._message.data = np.array([positions[name] for name in self._joints], dtype=np.float64)
            self._forward.publish(self._message)
