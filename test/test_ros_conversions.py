"""``ros.conversions`` on the real rclpy message classes."""
from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, QuaternionStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from nao_com_ik_ros.ros import conversions as cv


def test_joint_state_round_trip():
    positions = np.array([0.1, -0.2, 0.3])              # numpy in, as node code has it
    msg = cv.joint_state(Time(sec=1, nanosec=0), ["a", "b", "c"], positions, velocities=[0, 1, 2])
    assert isinstance(msg, JointState) and msg.header.stamp.sec == 1
    names, pos, vel, eff = cv.read_joint_state(msg)
    assert names == ["a", "b", "c"] and pos == pytest.approx([0.1, -0.2, 0.3])
    assert vel == [0.0, 1.0, 2.0] and eff == []
    assert all(type(v) is float for v in pos + vel)


def test_joint_state_length_checks():
    with pytest.raises(ValueError, match="position"):
        cv.joint_state(None, ["a", "b"], [1.0])
    with pytest.raises(ValueError, match="velocity"):
        cv.joint_state(None, ["a"], [1.0], velocities=[1.0, 2.0])


def test_joint_state_writer_reuses_one_message():
    writer = cv.JointStateWriter(["a", "b"])
    first = writer.fill(Time(sec=1), [0.5, 0.25], [1.0, 2.0])
    second = writer.fill(Time(sec=2), np.array([-0.5, 0.75]))
    assert first is second and list(second.name) == ["a", "b"]
    assert list(second.position) == [-0.5, 0.75] and second.header.stamp.sec == 2
    assert list(second.velocity) == [1.0, 2.0]  # not given: the previous values stay
    with pytest.raises(ValueError, match="2 joint names but 3"):
        writer.fill(Time(), [1.0, 2.0, 3.0])


def test_read_joint_state_returns_what_was_sent():
    # A mismatched message is returned as sent: the node decides what is wrong with it.
    odd = JointState(name=["x", "y"], position=[1.0])
    assert cv.read_joint_state(odd) == (["x", "y"], [1.0], [], [])


def test_point_and_quaternion_round_trip():
    point = cv.point_stamped(Time(sec=3), "support", np.array([0.01, -0.02, 0.25]))
    assert isinstance(point, PointStamped) and cv.stamp_seconds(point) == 3.0
    assert cv.read_point_stamped(point) == ("support", pytest.approx((0.01, -0.02, 0.25)))
    quat = cv.quaternion_stamped(None, "", (0, 0, 0, 1))
    assert isinstance(quat, QuaternionStamped)
    frame, xyzw = cv.read_quaternion_stamped(quat)
    assert frame == "" and xyzw == (0.0, 0.0, 0.0, 1.0) and all(type(v) is float for v in xyzw)
    with pytest.raises(ValueError):
        cv.point_stamped(None, "support", (1.0, 2.0))
    x, _, z = cv.read_point_stamped(cv.point_stamped(None, "support", (math.nan, 0.0, math.inf)))[1]
    assert math.isnan(x) and math.isinf(z)   # carried as sent; validation is the node's job


def test_float64_and_string():
    msg = cv.float64(np.float64(0.1))
    assert isinstance(msg, Float64) and cv.read_float64(msg) == 0.1
    assert cv.read_float64(cv.float64(2)) == 2.0
    text = cv.string("left")
    assert isinstance(text, String) and cv.read_string(text) == "left"


def test_diagnostics_round_trip():
    status = cv.diagnostic_status(cv.WARN, "com_ik: solver", "not converged", "nao",
                                  {"error_m": 0.0012, "passes": 4, "ok": True, "nan": math.nan})
    array_msg = cv.diagnostic_array(Time(sec=5), [status])
    assert isinstance(array_msg, DiagnosticArray)
    assert array_msg.status[0].level == DiagnosticStatus.WARN
    assert cv.read_diagnostic_array(array_msg) == [
        (1, "com_ik: solver", "not converged", "nao",
         {"error_m": "0.0012", "passes": "4", "ok": "True", "nan": "nan"})]
    assert cv.status_level(array_msg.status[0]) == cv.WARN
    assert cv.status_level(DiagnosticStatus.ERROR) == cv.ERROR == 2
    with pytest.raises(ValueError):
        cv.diagnostic_status(300, "x", "y")
    assert cv.LEVEL_NAMES[cv.STALE] == "STALE"


def test_point_stamped_writer_reuses_one_message():
    writer = cv.PointStampedWriter("support")
    first = writer.fill(Time(sec=1), np.array([0.1, 0.2, 0.3]))
    second = writer.fill(Time(sec=2), (0.4, 0.5, 0.6))
    assert first is second and cv.read_point_stamped(second) == ("support", (0.4, 0.5, 0.6))
    assert second.header.stamp.sec == 2
