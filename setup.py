import os
from glob import glob

from setuptools import find_packages, setup

package_name = "nao_com_ik_ros"

# In a plain virtualenv pip installs everything, rclpy and the messages as the ROS 2 Jazzy
# wheels (CPython 3.10-3.12, x86_64 Linux). Under colcon, with a ROS 2 environment sourced
# (AMENT_PREFIX_PATH set), rosdep provides the package.xml keys and nothing comes from the
# index: the console scripts setuptools writes there check install_requires at start-up, so
# only what such an install has is declared.
ROS_WHEELS = [
    "ros-jazzy-rclpy[fastrtps]>=7.1",
    "ros-jazzy-std-msgs>=5.3",
    "ros-jazzy-geometry-msgs>=5.3",
    "ros-jazzy-sensor-msgs>=5.3",
    "ros-jazzy-diagnostic-msgs>=5.3",
    "ros-jazzy-rcl-interfaces>=2.0",
    "ros-jazzy-std-srvs>=5.3",
    "ros-jazzy-visualization-msgs>=5.3",
]
if os.environ.get("AMENT_PREFIX_PATH"):
    INSTALL_REQUIRES = ["setuptools"]
else:
    # mujoco 4.x: wheels for CPython 3.11-3.13 (this machine's 3.11, Jazzy's 3.12).
    INSTALL_REQUIRES = ["setuptools", "numpy>=1.26", "scipy>=1.11", "PyYAML>=6.0",
                        "mujoco>=4.0,<5", *ROS_WHEELS]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*")),
    ],
    python_requires=">=3.10",
    install_requires=INSTALL_REQUIRES,
    extras_require={
        "plot": ["matplotlib>=3.6"],
        "test": ["pytest>=7", "hypothesis>=6.80", "pin>=2.7", "matplotlib>=3.6"],
    },
    zip_safe=True,
    maintainer="nao_com_ik_ros maintainers",
    maintainer_email="maintainers@nao-com-ik-ros.invalid",
    description="Centre-of-mass inverse kinematics for NAO in double support, as ROS 2 nodes.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "com_ik_node = nao_com_ik_ros.com_ik_node:main",
            "nao_sim_driver = nao_com_ik_ros.nao_sim_driver:main",
            "nao_com_ik = nao_com_ik_ros.cli:main",
        ],
    },
)
