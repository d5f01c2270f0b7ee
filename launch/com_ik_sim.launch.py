"""Start the COM IK node and the simulated NAO with the packaged parameter files.

    ros2 launch nao_com_ik_ros com_ik_sim.launch.py [model:=v40] [autostart:=false]
        [use_sim_time:=true] [real_time_factor:=0.0]

``model`` (v33, v40, v50) overrides the NAO version of both nodes. ``autostart`` (default
true here) enables com_ik at once, from the initial command; with ``autostart:=false``
nothing is commanded until ``ros2 service call /com_ik/enable std_srvs/srv/SetBool
'{data: true}'``, which starts from the measured posture. ``use_sim_time:=true`` makes
nao_sim publish ``/clock`` from simulation time and both nodes run on it;
``real_time_factor`` paces the simulation (1.0 real time, 0.0 as fast as possible). nao_sim
follows com_ik's accepted stance: its ``stance`` input is remapped to ``com_ik/stance``.
Everything else comes from ``config/com_ik.yaml`` and ``config/nao_sim.yaml`` in the
package's share directory.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    config = os.path.join(get_package_share_directory("nao_com_ik_ros"), "config")
    model = LaunchConfiguration("model")
    sim_time = ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument(
            "model", default_value="v50",
            description="NAO model version for both nodes: v33, v40 or v50 (V6 uses v50)"),
        DeclareLaunchArgument(
            "autostart", default_value="true",
            description="true: com_ik commands at once; false: only after ~/enable"),
        DeclareLaunchArgument(
            "use_sim_time", default_value="false",
            description="true: nao_sim publishes /clock and both nodes run on simulation time"),
        DeclareLaunchArgument(
            "real_time_factor", default_value="1.0",
            description="simulated s per wall-clock s (0.0: as fast as possible)"),
        Node(
            package="nao_com_ik_ros",
            executable="com_ik_node",
            name="com_ik",
            parameters=[os.path.join(config, "com_ik.yaml"),
                        {"model": model, "use_sim_time": sim_time,
                         "autostart": ParameterValue(LaunchConfiguration("autostart"), value_type=bool)}],
            output="screen",
        ),
        Node(
            package="nao_com_ik_ros",
            executable="nao_sim_driver",
            name="nao_sim",
            parameters=[os.path.join(config, "nao_sim.yaml"),
                        {"model": model, "use_sim_time": sim_time, "publish_clock": sim_time,
                         "real_time_factor": ParameterValue(LaunchConfiguration("real_time_factor"),
                                                            value_type=float)}],
            remappings=[("stance", "com_ik/stance")],
            output="screen",
        ),
    ])
