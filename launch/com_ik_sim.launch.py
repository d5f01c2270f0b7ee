"""Start the COM IK node and the simulated NAO with the packaged parameter files.

    ros2 launch nao_com_ik_ros com_ik_sim.launch.py [model:=v40]

``model`` (v33, v40, v50) overrides the NAO version of both nodes; everything else comes
from ``config/com_ik.yaml`` and ``config/nao_sim.yaml`` in the package's share directory.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    config = os.path.join(get_package_share_directory("nao_com_ik_ros"), "config")
    model = LaunchConfiguration("model")
    return LaunchDescription([
        DeclareLaunchArgument(
            "model", default_value="v50",
            description="NAO model version for both nodes: v33, v40 or v50 (V6 uses v50)"),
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
            parameters=[os.path.join(config, "nao_sim.yaml"), {"model": model}],
            output="screen",
        ),
    ])
