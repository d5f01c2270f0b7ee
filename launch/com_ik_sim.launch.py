"""Start the COM IK node and the simulated NAO with the packaged parameter files.

    ros2 launch nao_com_ik_ros com_ik_sim.launch.py [model:=v40] [rviz:=true] [robot_state_publisher:=true]

``model`` (v33, v40, v50) overrides the NAO version of both nodes; everything else comes
from ``config/com_ik.yaml`` and ``config/nao_sim.yaml`` in the package's share directory.
``rviz:=true`` starts RViz with ``config/nao_com_ik.rviz`` (fixed frame ``support``: the
robot model, the markers of both nodes); ``robot_state_publisher:=true`` starts
robot_state_publisher with the model's URDF, fed by ``joint_states``. Each starts only where
its package is installed; the launch says so and goes on where it is not.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction, SetLaunchConfiguration
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _viewers(context):
    """RViz and robot_state_publisher where asked for and installed; a note where not."""
    from nao_com_ik_ros.model import load_model
    from nao_com_ik_ros.model.urdf_export import urdf_from_model
    from nao_com_ik_ros.viewers import launch_flag, plan_viewers

    plan = plan_viewers(launch_flag("rviz", LaunchConfiguration("rviz").perform(context)),
                        launch_flag("robot_state_publisher",
                                    LaunchConfiguration("robot_state_publisher").perform(context)))
    actions = [LogInfo(msg="[nao_com_ik_ros] " + note) for note in plan.notes]
    actions.append(SetLaunchConfiguration(
        "sim_robot_description", "true" if plan.simulator_publishes_description else "false"))
    if plan.robot_state_publisher:
        urdf = urdf_from_model(load_model(LaunchConfiguration("model").perform(context)))
        actions.append(Node(package="robot_state_publisher", executable="robot_state_publisher",
                            parameters=[{"robot_description": urdf}], output="screen"))
    if plan.rviz:
        rviz_config = os.path.join(get_package_share_directory("nao_com_ik_ros"), "config",
                                   "nao_com_ik.rviz")
        actions.append(Node(package="rviz2", executable="rviz2", arguments=["-d", rviz_config],
                            output="screen"))
    return actions


def generate_launch_description():
    config = os.path.join(get_package_share_directory("nao_com_ik_ros"), "config")
    model = LaunchConfiguration("model")
    return LaunchDescription([
        DeclareLaunchArgument(
            "model", default_value="v50",
            description="NAO model version for both nodes: v33, v40 or v50 (V6 uses v50)"),
        DeclareLaunchArgument(
            "rviz", default_value="false",
            description="true: start RViz with config/nao_com_ik.rviz (where rviz2 is installed)"),
        DeclareLaunchArgument(
            "robot_state_publisher", default_value="false",
            description="true: start robot_state_publisher with the model's URDF (where installed)"),
        OpaqueFunction(function=_viewers),
        Node(
            package="nao_com_ik_ros",
            executable="com_ik_node",
            name="com_ik",
            parameters=[os.path.join(config, "com_ik.yaml"), {"model": model}],
            output="screen",
        ),
        Node(
            package="nao_com_ik_ros",
            executable="nao_sim_driver",
            name="nao_sim",
            parameters=[os.path.join(config, "nao_sim.yaml"), {
                "model": model,
                "publish_robot_description": LaunchConfiguration("sim_robot_description")}],
            output="screen",
        ),
    ])
