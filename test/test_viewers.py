"""The files a ROS user plugs in: the launch file's viewer choices, the RViz configuration and
the example ros2_control controllers, checked against what the nodes publish."""
from __future__ import annotations

import pathlib

import pytest
import yaml

from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nodes.output_settings import CommandOutputSettings
from nao_com_ik_ros.ros.command_outputs import FORWARD_COMMAND_TOPIC
from nao_com_ik_ros.viewers import launch_flag, package_installed, plan_viewers

CONFIG = pathlib.Path(__file__).resolve().parents[1] / "config"


def test_viewers_start_where_installed_and_say_so_where_not():
    everything = plan_viewers(True, True, installed=lambda package: True)
    assert (everything.rviz, everything.robot_state_publisher, everything.notes) == (True, True, ())
    assert not everything.simulator_publishes_description  # robot_state_publisher publishes it
    nothing = plan_viewers(True, True, installed=lambda package: False)
    assert (nothing.rviz, nothing.robot_state_publisher) == (False, False)
    assert nothing.simulator_publishes_description
    assert any("rviz2 is not installed" in n for n in nothing.notes)
    assert any("robot_state_publisher is not installed" in n for n in nothing.notes)
    only_rviz = plan_viewers(True, False, installed=lambda package: True)
    assert only_rviz.rviz and not only_rviz.robot_state_publisher
    assert any("markers show the robot" in n for n in only_rviz.notes)
    assert plan_viewers(False, False, installed=lambda package: True) == plan_viewers(False, False)


def test_launch_flags_and_the_package_check():
    assert launch_flag("rviz", "True") and launch_flag("rviz", "1")
    assert not launch_flag("rviz", "false")
    with pytest.raises(ValueError, match="rviz:='maybe'"):
        launch_flag("rviz", "maybe")
    assert package_installed("no_such_package_here") is False  # also with no ament index at all


def test_the_rviz_config_shows_the_robot_and_both_marker_topics():
    rviz = yaml.safe_load((CONFIG / "nao_com_ik.rviz").read_text())
    manager = rviz["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "support"
    displays = {d["Class"]: d for d in manager["Displays"]}
    model = displays["rviz_default_plugins/RobotModel"]
    assert model["Description Source"] == "Topic"
    assert model["Description Topic"]["Value"] == "/robot_description"
    assert model["Description Topic"]["Durability Policy"] == "Transient Local"
    markers = [d["Topic"]["Value"] for d in manager["Displays"]
               if d["Class"] == "rviz_default_plugins/MarkerArray"]
    assert sorted(markers) == ["/com_ik/markers", "/nao_sim/markers"]


def test_the_controllers_yaml_lists_the_forward_command_order():
    controllers = yaml.safe_load((CONFIG / "ros2_controllers.yaml").read_text())
    name = FORWARD_COMMAND_TOPIC.split("/")[0]
    manager = controllers["controller_manager"]["ros__parameters"]
    assert manager[name]["type"] == "forward_command_controller/ForwardCommandController"
    params = controllers[name]["ros__parameters"]
    assert params["interface_name"] == "position"
    assert tuple(params["joints"]) == CommandOutputSettings().forward_command_joints == LEG_JOINT_NAMES
