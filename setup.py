from glob import glob

from setuptools import find_packages, setup

package_name = "nao_com_ik_ros"

# Requirements are the same wherever the package is built (no look at the building shell):
# the numerics below are what Ubuntu 24.04's python3-numpy / python3-scipy / python3-yaml
# provide too, so under colcon rosdep satisfies them from package.xml. What a sourced ROS 2
# provides comes as extras for a plain virtualenv instead:
#   [ros]      rclpy and the message packages as the ROS 2 Jazzy wheels (CPython 3.10-3.12,
#              x86_64 Linux); under colcon rosdep installs them from package.xml
#   [physics]  MuJoCo for nao_sim's rigid-body physics (mujoco 4 has wheels for CPython
#              3.11-3.13; without it nao_sim says so once and runs its kinematic servo model)
#   [plot]     matplotlib for figures;  [test] pytest, hypothesis and the test-only references
ROS_WHEELS = [
    "ros-jazzy-rclpy[fastrtps]>=7.1",
    "ros-jazzy-std-msgs>=5.3",
    "ros-jazzy-geometry-msgs>=5.3",
    "ros-jazzy-sensor-msgs>=5.3",
    "ros-jazzy-diagnostic-msgs>=5.3",
    "ros-jazzy-rcl-interfaces>=2.0",
    "ros-jazzy-std-srvs>=5.3",
    "ros-jazzy-rosgraph-msgs>=2.0",
    "ros-jazzy-visualization-msgs>=5.3",
    "ros-jazzy-trajectory-msgs>=5.3",
    "ros-jazzy-nav-msgs>=5.3",
]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "LICENSE"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*")),
    ],
    python_requires=">=3.10",
    install_requires=["setuptools", "numpy>=1.26", "scipy>=1.11", "PyYAML>=6.0"],
    extras_require={
        "ros": ROS_WHEELS,
        "physics": ["mujoco>=4.0,<5; python_version >= '3.11'"],
        "plot": ["matplotlib>=3.6"],
        "test": ["pytest>=7", "hypothesis>=6.80", "pin>=2.7", "matplotlib>=3.6"],
    },
    zip_safe=True,
    maintainer="nao_com_ik_ros maintainers",
    maintainer_email="maintainers@nao-com-ik-ros.invalid",
    description="Centre-of-mass inverse kinematics for the NAO humanoid, served as ROS 2 nodes with a simulated NAO.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "com_ik_node = nao_com_ik_ros.com_ik_node:main",
            "nao_sim_driver = nao_com_ik_ros.nao_sim_driver:main",
            "nao_com_ik = nao_com_ik_ros.cli:main",
        ],
    },
)
