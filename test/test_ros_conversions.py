"""``conversions`` for both backends' message shapes.

The DDS shapes are the real DDS-backend classes. The rclpy shapes are stand-ins that behave
like rclpy's generated messages where it matters: float64[] stored as ``array.array('d')``
and accepting only floats, ``byte`` as 1-byte ``bytes``, typed scalar fields.
"""

from __future__ import annotations

import array
import math
import types

import numpy as np
import pytest

from nao_com_ik_ros.ros import conversions as cv
from nao_com_ik_ros.ros.dds import msg_types as dds_msgs
from nao_com_ik_ros.ros.dds.clock import Clock, ClockType


# --- stand-ins for rclpy's generated message classes ---------------------------------------
class _Checked:
    """Setters check types as rosidl_generator_py's do (AssertionError on a wrong type)."""

    _float_fields: tuple = ()
    _float_array_fields: tuple = ()
    _int_fields: tuple = ()
    _str_fields: tuple = ()
    _str_array_fields: tuple = ()
    _byte_fields: tuple = ()

    def __init__(self, **kwargs):
        for name, value in self._defaults().items():
            object.__setattr__(self, name, value)
        for name, value in kwargs.items():
            assert name in self._defaults(), f"Invalid arguments passed to constructor: {name}"
            setattr(self, name, value)

    def __setattr__(self, name, value):
        if name in self._float_fields:
            assert isinstance(value, float), f"The '{name}' field must be of type 'float'"
        elif name in self._float_array_fields:
            if not isinstance(value, array.array):
                assert isinstance(value, (list, tuple)) and all(isinstance(v, float) for v in value), \
                    f"The '{name}' field must be a set or sequence and each value of type 'float'"
                value = array.array("d", value)
        elif name in self._int_fields:
            assert isinstance(value, int), f"The '{name}' field must be of type 'int'"
        elif name in self._str_fields:
            assert isinstance(value, str), f"The '{name}' field must be of type 'str'"
        elif name in self._str_array_fields:
            assert all(isinstance(v, str) for v in value)
            value = list(value)
        elif name in self._byte_fields:
            assert isinstance(value, bytes) and len(value) == 1, f"The '{name}' field must be of type 'bytes'"
        object.__setattr__(self, name, value)


class Time(_Checked):
    _int_fields = ("sec", "nanosec")

    def _defaults(self):
        return {"sec": 0, "nanosec": 0}


class Header(_Checked):
    _str_fields = ("frame_id",)

    def _defaults(self):
        return {"stamp": Time(), "frame_id": ""}


class JointState(_Checked):
    _float_array_fields = ("position", "velocity", "effort")
    _str_array_fields = ("name",)

    def _defaults(self):
        return {"header": Header(), "name": [], "position": array.array("d"),
                "velocity": array.array("d"), "effort": array.array("d")}


class Point(_Checked):
    _float_fields = ("x", "y", "z")

    def _defaults(self):
        return {"x": 0.0, "y": 0.0, "z": 0.0}


class Quaternion(_Checked):
    _float_fields = ("x", "y", "z", "w")

    def _defaults(self):
        return {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


class PointStamped(_Checked):
    def _defaults(self):
        return {"header": Header(), "point": Point()}


class QuaternionStamped(_Checked):
    def _defaults(self):
        return {"header": Header(), "quaternion": Quaternion()}


class Float64(_Checked):
    _float_fields = ("data",)

    def _defaults(self):
        return {"data": 0.0}


class KeyValue(_Checked):
    _str_fields = ("key", "value")

    def _defaults(self):
        return {"key": "", "value": ""}


class DiagnosticStatus(_Checked):
    OK, WARN, ERROR, STALE = b"\x00", b"\x01", b"\x02", b"\x03"
    _byte_fields = ("level",)
    _str_fields = ("name", "message", "hardware_id")

    def _defaults(self):
        return {"level": b"\x00", "name": "", "message": "", "hardware_id": "", "values": []}


class DiagnosticArray(_Checked):
    def _defaults(self):
        return {"header": Header(), "status": []}


RCLPY_SHAPED = types.SimpleNamespace(
    Time=Time, Header=Header, JointState=JointState, Point=Point, Quaternion=Quaternion,
    PointStamped=PointStamped, QuaternionStamped=QuaternionStamped, Float64=Float64,
    KeyValue=KeyValue, DiagnosticStatus=DiagnosticStatus, DiagnosticArray=DiagnosticArray)


@pytest.fixture(params=["dds", "rclpy-shaped"])
def backend_messages(request, monkeypatch):
    """Run a test with conversions building DDS messages, then rclpy-shaped ones."""
    if request.param == "rclpy-shaped":
        monkeypatch.setattr(cv, "_m", RCLPY_SHAPED)
    else:
        monkeypatch.setattr(cv, "_m", dds_msgs)
    return cv._m


# --- stamps ---------------------------------------------------------------------------------
def test_time_msg_accepts_the_usual_stamp_forms(backend_messages):
    assert _sec_ns(cv.time_msg(None)) == (0, 0)
    assert _sec_ns(cv.time_msg(12.25)) == (12, 250_000_000)
    assert _sec_ns(cv.time_msg(7)) == (7, 0)
    assert _sec_ns(cv.time_msg(dds_msgs.Time(sec=1, nanosec=2))) == (1, 2)
    assert _sec_ns(cv.time_msg(Time(sec=3, nanosec=4))) == (3, 4)
    clock_time = Clock(clock_type=ClockType.ROS_TIME).now()
    assert _sec_ns(cv.time_msg(clock_time)) == divmod(clock_time.nanoseconds, 10**9)
    assert _sec_ns(cv.time_from_nanoseconds(5_000_000_006)) == (5, 6)
    assert isinstance(cv.time_msg(None), backend_messages.Time)
    with pytest.raises(ValueError):
        cv.time_msg(float("nan"))
    with pytest.raises(TypeError):
        cv.time_msg("now")


def _sec_ns(t):
    return t.sec, t.nanosec


def test_stamp_readers():
    msg = dds_msgs.PointStamped(header=dds_msgs.Header(stamp=dds_msgs.Time(sec=2, nanosec=500_000_000)))
    assert cv.stamp_seconds(msg) == 2.5
    assert cv.stamp_seconds(msg.header) == 2.5
    assert cv.stamp_nanoseconds(msg.header.stamp) == 2_500_000_000


# --- JointState -----------------------------------------------------------------------------
def test_joint_state_round_trip(backend_messages):
    positions = np.array([0.1, -0.2, 0.3])              # numpy in, as node code has it
    msg = cv.joint_state(dds_msgs.Time(sec=1, nanosec=0), ["a", "b", "c"], positions,
                         velocities=[0, 1, 2])          # ints become floats
    assert isinstance(msg, backend_messages.JointState)
    names, pos, vel, eff = cv.read_joint_state(msg)
    assert names == ["a", "b", "c"] and pos == pytest.approx([0.1, -0.2, 0.3])
    assert vel == [0.0, 1.0, 2.0] and eff == []
    assert all(type(v) is float for v in pos + vel)
    assert msg.header.stamp.sec == 1


def test_joint_state_length_checks(backend_messages):
    with pytest.raises(ValueError, match="positions"):
        cv.joint_state(None, ["a", "b"], [1.0])
    with pytest.raises(ValueError, match="velocities"):
        cv.joint_state(None, ["a"], [1.0], velocities=[1.0, 2.0])


def test_read_joint_state_accepts_array_array():
    msg = JointState(name=["x"], position=array.array("d", [1.5]), velocity=array.array("d"),
                     effort=array.array("d", [2.0]))
    assert cv.read_joint_state(msg) == (["x"], [1.5], [], [2.0])
    # A mismatched message is returned as sent: the node decides what is wrong with it.
    odd = dds_msgs.JointState(name=["x", "y"], position=[1.0])
    assert cv.read_joint_state(odd) == (["x", "y"], [1.0], [], [])


# --- geometry -------------------------------------------------------------------------------
def test_point_and_quaternion_round_trip(backend_messages):
    point = cv.point_stamped(3.0, "support", np.array([0.01, -0.02, 0.25]))
    assert isinstance(point, backend_messages.PointStamped)
    assert cv.read_point_stamped(point) == ("support", pytest.approx((0.01, -0.02, 0.25)))
    quat = cv.quaternion_stamped(None, "", (0, 0, 0, 1))
    frame, xyzw = cv.read_quaternion_stamped(quat)
    assert frame == "" and xyzw == (0.0, 0.0, 0.0, 1.0) and all(type(v) is float for v in xyzw)
    with pytest.raises(ValueError):
        cv.point_stamped(None, "support", (1.0, 2.0))
    nan_point = cv.point_stamped(None, "support", (math.nan, 0.0, math.inf))
    x, _, z = cv.read_point_stamped(nan_point)[1]
    assert math.isnan(x) and math.isinf(z)   # carried as sent; validation is the node's job


def test_float64_round_trip(backend_messages):
    msg = cv.float64(np.float64(0.1))
    assert isinstance(msg, backend_messages.Float64) and cv.read_float64(msg) == 0.1
    assert cv.read_float64(cv.float64(2)) == 2.0


# --- diagnostics ----------------------------------------------------------------------------
def test_diagnostics_round_trip(backend_messages):
    status = cv.diagnostic_status(cv.WARN, "com_ik: solver", "not converged", "nao",
                                  {"error_m": 0.0012, "passes": 4, "ok": True})
    array_msg = cv.diagnostic_array(cv.time_msg(5.0), [status])
    assert isinstance(array_msg, backend_messages.DiagnosticArray)
    expected_level = b"\x01" if backend_messages is RCLPY_SHAPED else 1
    assert array_msg.status[0].level == expected_level     # the backend's own representation
    assert cv.read_diagnostic_array(array_msg) == [
        (1, "com_ik: solver", "not converged", "nao",
         {"error_m": "0.0012", "passes": "4", "ok": "True"})]
    assert cv.status_level(array_msg.status[0]) == cv.WARN


def test_status_level_accepts_every_shape():
    assert cv.status_level(DiagnosticStatus(level=b"\x02")) == 2
    assert cv.status_level(dds_msgs.DiagnosticStatus(level=3)) == 3
    assert cv.status_level(b"\x01") == 1
    assert cv.status_level(bytearray(b"\x00")) == 0
    assert cv.status_level(2) == 2
    assert cv.status_level(DiagnosticStatus.ERROR) == cv.ERROR
    with pytest.raises(ValueError):
        cv.status_level(b"\x01\x02")
    with pytest.raises(ValueError):
        cv.diagnostic_status(300, "x", "y")
    assert cv.LEVEL_NAMES[cv.STALE] == "STALE"


def test_key_value_formatting(backend_messages):
    assert cv.key_value("e", 1e-7).value == "1e-07"
    assert cv.key_value("n", float("nan")).value == "nan"
    assert cv.key_value(3, "x").key == "3"
