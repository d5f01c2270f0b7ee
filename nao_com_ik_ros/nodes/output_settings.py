"""The nodes' visualisation and command-output parameters, without ROS.

Each dataclass is declared as parameters of its own beside a node's main settings (a
second :class:`~nao_com_ik_ros.ros.parameters.SettingsParameters` on the node), by the ROS
helper that uses it: :class:`MarkerSettings` (both nodes, ``~/markers``),
:class:`RobotDescriptionSettings` (``nao_sim``, ``/robot_description``) and
:class:`CommandOutputSettings` (``com_ik``: which command outputs are on, the joint order
of the forward-command output).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..exceptions import InvalidInputError
from ..model import LEG_JOINT_NAMES
from .parameter_spec import parameter

#: com_ik's command outputs: ``joint_state`` = ``joint_commands`` (sensor_msgs/JointState),
#: ``forward_command`` = ``leg_position_controller/commands`` (std_msgs/Float64MultiArray, for
#: a forward_command_controller), ``joint_trajectory`` = ``~/joint_trajectory``
#: (trajectory_msgs/JointTrajectory of each planned motion, from the motion planner).
COMMAND_OUTPUTS = ("joint_state", "forward_command", "joint_trajectory")


def names_list(values, name: str, allowed: tuple[str, ...], what: str) -> tuple[str, ...]:
    """``values`` as a tuple, refused (InvalidInputError naming ``name``) unless it is a
    non-empty list of strings from ``allowed``, none twice."""
    if isinstance(values, str) or not all(isinstance(v, str) for v in values):
        raise InvalidInputError(name, f"must be a list of strings, got {values!r}")
    values = tuple(values)
    if not values:
        raise InvalidInputError(name, f"must name at least one {what}")
    unknown = [v for v in values if v not in allowed]
    if unknown:
        raise InvalidInputError(name, f"unknown {what} {unknown}; expected some of: {', '.join(allowed)}")
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise InvalidInputError(name, f"names {repeated} more than once")
    return values


@dataclass(frozen=True)
class MarkerSettings:
    """``~/markers``: how often the scene is published."""

    marker_rate: float = parameter(5.0, "Hz: ~/markers (nothing is built while nobody subscribes)",
                                   minimum=0.1, maximum=100.0)

    def validate(self) -> None:
        rate = self.marker_rate
        if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) \
                or rate <= 0:
            raise InvalidInputError("marker_rate", f"must be a finite number > 0 Hz, got {rate!r}")



@dataclass(frozen=True)
class RobotDescriptionSettings:
    """Whether the simulator publishes the URDF on ``robot_description``."""

    publish_robot_description: bool = parameter(
        True, "true: publish the URDF of the model in use on robot_description (transient "
              "local); false where robot_state_publisher publishes it", read_only=True)

    def validate(self) -> None:
        if not isinstance(self.publish_robot_description, bool):
            raise InvalidInputError("publish_robot_description",
                                    f"must be true or false, got {self.publish_robot_description!r}")



@dataclass(frozen=True)
class CommandOutputSettings:
    """com_ik's command outputs and the joint order of the forward-command one."""

    outputs: tuple = parameter(("joint_state", "joint_trajectory"), "command outputs that are on: joint_state "
                                                 "(joint_commands), forward_command "
                                                 "(leg_position_controller/commands), "
                                                 "joint_trajectory (~/joint_trajectory, each "
                                                 "planned motion)",
                               constraints="some of: " + ", ".join(COMMAND_OUTPUTS) + "; at least one")
    forward_command_joints: tuple = parameter(LEG_JOINT_NAMES, "joint order of the forward_command "
                                                               "output (the controller's joints list)",
                                              constraints="leg joints, each at most once")

    def validate(self) -> None:
        names_list(self.outputs, "outputs", COMMAND_OUTPUTS, "output")
        names_list(self.forward_command_joints, "forward_command_joints", LEG_JOINT_NAMES, "joint")

