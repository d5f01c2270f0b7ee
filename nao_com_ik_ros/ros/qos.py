"""The QoS profiles of the nodes' endpoints (DESIGN §5)."""
from __future__ import annotations

from rclpy.qos import QoSProfile, qos_profile_sensor_data


def command_qos() -> QoSProfile:
    """Commands and outputs: reliable, volatile, keep last 10 (rclpy's default profile).

    Volatile on purpose: a transient-local reader would refuse every volatile publisher,
    ``ros2 topic pub``'s default included.
    """
    return QoSProfile(depth=10)


def measurement_qos() -> QoSProfile:
    """Measured joint states are read best effort, so reliable and best-effort publishers
    (a real robot's driver often uses the sensor-data profile) both connect."""
    return qos_profile_sensor_data
