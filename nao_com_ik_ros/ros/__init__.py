"""The ROS layer over rclpy: message conversion, parameters, QoS and local-network settings.

The only package modules that import ROS, besides the two node executables. Whether rclpy
comes from a sourced ROS 2 Jazzy or from the Jazzy wheels in a virtualenv makes no
difference here.
"""
