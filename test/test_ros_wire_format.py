"""Serialized bytes of the DDS backend's messages equal ROS 2 CDR built from the CDR rules."""

from __future__ import annotations

import struct

import pytest

from nao_com_ik_ros.ros.dds import msg_types as m
from nao_com_ik_ros.ros.dds.type_support import type_support_for

from ros_testing import CdrWriter


def stamp(sec: int = 1_700_000_000, nanosec: int = 123_456_789) -> m.Time:
    return m.Time(sec=sec, nanosec=nanosec)


def test_float64_bytes_written_out():
    # Header 00 01 00 00 (CDR little endian, XCDR1), then the double at payload offset 0.
    assert m.Float64(data=1.5).serialize() == bytes.fromhex("00010000" "000000000000f83f")


def test_point_stamped_bytes_written_out():
    msg = m.PointStamped(header=m.Header(stamp=m.Time(sec=2, nanosec=3), frame_id="support"),
                         point=m.Point(x=0.25, y=-0.5, z=1.0))
    expected = bytes.fromhex(
        "00010000"                  # encapsulation: CDR_LE
        "02000000" "03000000"       # stamp.sec int32, stamp.nanosec uint32
        "08000000" "737570706f727400"  # frame_id: length 8 incl. NUL, "support\0"
        "00000000"                  # payload offset 20 -> pad to 24 for the first double
        "000000000000d03f" "000000000000e0bf" "000000000000f03f")
    assert msg.serialize() == expected


def test_joint_state_bytes():
    msg = m.JointState(header=m.Header(stamp=stamp(), frame_id=""),
                       name=["LHipRoll", "RKneePitch", "x"],
                       position=[0.1, -0.2, 3.0], velocity=[], effort=[1.0, 2.0, 4.5])
    expected = (CdrWriter().header(1_700_000_000, 123_456_789, "")
                .string_sequence(["LHipRoll", "RKneePitch", "x"])
                .float64_sequence([0.1, -0.2, 3.0]).float64_sequence([]).float64_sequence([1.0, 2.0, 4.5])
                .bytes())
    assert msg.serialize() == expected


def test_joint_state_alignment_padding_is_relative_to_payload():
    # frame_id "ab" -> 4+4+4+3 = 15 bytes, name count at 16, "j\0" ends at 26, position
    # count at 28..32 -> the first double starts at 32 (no padding); with "abc" it moves.
    for frame in ("ab", "abc", "abcd", "abcdefg"):
        msg = m.JointState(header=m.Header(stamp=m.Time(), frame_id=frame), name=["j"], position=[2.0])
        expected = (CdrWriter().header(0, 0, frame).string_sequence(["j"]).float64_sequence([2.0])
                    .float64_sequence([]).float64_sequence([]).bytes())
        assert msg.serialize() == expected, frame
        payload = msg.serialize()[4:]
        double_at = payload.index(struct.pack("<d", 2.0))
        assert double_at % 8 == 0


def test_quaternion_stamped_bytes():
    msg = m.QuaternionStamped(header=m.Header(stamp=stamp(5, 6), frame_id="support"),
                              quaternion=m.Quaternion(x=0.0, y=0.1, z=0.2, w=0.97))
    expected = (CdrWriter().header(5, 6, "support").float64(0.0).float64(0.1).float64(0.2)
                .float64(0.97).bytes())
    assert msg.serialize() == expected


def test_diagnostic_array_bytes():
    msg = m.DiagnosticArray(
        header=m.Header(stamp=stamp(7, 8), frame_id=""),
        status=[
            m.DiagnosticStatus(level=m.DiagnosticStatus.WARN, name="com_ik: solver",
                               message="not converged", hardware_id="nao",
                               values=[m.KeyValue(key="error_m", value="0.0012"),
                                       m.KeyValue(key="passes", value="4")]),
            m.DiagnosticStatus(level=m.DiagnosticStatus.OK, name="b", message="", hardware_id="",
                               values=[]),
        ])
    w = CdrWriter().header(7, 8, "").uint32(2)
    w.octet(1).string("com_ik: solver").string("not converged").string("nao")
    w.uint32(2).string("error_m").string("0.0012").string("passes").string("4")
    w.octet(0).string("b").string("").string("").uint32(0)
    assert msg.serialize() == w.bytes()


def test_participant_entities_info_bytes():
    gid = bytes(range(16))
    msg = m.ParticipantEntitiesInfo(
        gid=m.Gid(data=gid),
        node_entities_info_seq=[m.NodeEntitiesInfo(node_namespace="/", node_name="nao_sim",
                                                   reader_gid_seq=[m.Gid(data=gid)], writer_gid_seq=[])])
    w = CdrWriter()
    w.payload += gid                          # uint8[16]: no length, no alignment
    w.uint32(1).string("/").string("nao_sim")
    w.uint32(1)
    w.payload += gid
    w.uint32(0)
    assert msg.serialize() == w.bytes()


@pytest.mark.parametrize("msg_type", m.ALL_MESSAGE_TYPES, ids=lambda t: t.__name__)
def test_every_type_is_final_xcdr1_and_round_trips(msg_type):
    annotations = msg_type.__idl_annotations__
    assert annotations.get("extensibility") == "final"
    assert annotations.get("xcdrv2") is False      # @cdrv0: XCDR1 only
    data = msg_type().serialize()
    assert data[:2] == b"\x00\x01"                 # CDR_LE, never XCDR2 (0x0007 / 0x0009 ...)
    assert msg_type.deserialize(data) == msg_type()


@pytest.mark.parametrize("msg_type, dds_name", [
    (m.JointState, "sensor_msgs::msg::dds_::JointState_"),
    (m.PointStamped, "geometry_msgs::msg::dds_::PointStamped_"),
    (m.QuaternionStamped, "geometry_msgs::msg::dds_::QuaternionStamped_"),
    (m.Float64, "std_msgs::msg::dds_::Float64_"),
    (m.DiagnosticArray, "diagnostic_msgs::msg::dds_::DiagnosticArray_"),
    (m.ParticipantEntitiesInfo, "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"),
])
def test_dds_type_names(msg_type, dds_name):
    support = type_support_for(msg_type)
    assert support.dds_type_name == dds_name
    assert support.ros_type_name == dds_name.replace("::msg::dds_::", "/msg/")[:-1]


def test_messages_construct_like_rclpy():
    js = m.JointState()
    assert (js.name, js.position, js.velocity, js.effort) == ([], [], [], [])
    assert js.header.stamp.sec == 0 and js.header.stamp.nanosec == 0 and js.header.frame_id == ""
    js2 = m.JointState(name=["a"], position=[1.0])
    assert js2.name == ["a"] and m.JointState().name == []   # no shared mutable defaults
    assert m.Quaternion().w == 1.0                            # ROS 2 default: identity
    assert (m.DiagnosticStatus.OK, m.DiagnosticStatus.WARN, m.DiagnosticStatus.ERROR,
            m.DiagnosticStatus.STALE) == (0, 1, 2, 3)
    with pytest.raises(TypeError):
        m.Float64(value=1.0)
