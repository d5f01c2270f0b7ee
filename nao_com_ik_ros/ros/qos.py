"""The QoS profiles of the nodes' endpoints."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data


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


def latched_qos() -> QoSProfile:
    """A state that a late joiner must still get (``~/stance``): reliable, transient local,
    keep last 1. Read it with the same profile (``ros2 topic echo`` matches it by itself)."""
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def clock_qos() -> QoSProfile:
    """``/clock``: reliable, volatile, keep last 1; rclpy's own reader (best effort) and
    reliable readers both connect."""
    return QoSProfile(depth=1)
