"""REP 2011 type hashes: the computation, against the Jazzy values in DESIGN §5."""

from __future__ import annotations

import hashlib
import json

import pytest

from nao_com_ik_ros.ros import type_hash as th
from nao_com_ik_ros.ros.dds import msg_types as m
from nao_com_ik_ros.ros.dds.type_support import (
    descriptions_reachable_from, individual_description_of, type_support_for,
)

from ros_testing import JAZZY_TYPE_HASHES


@pytest.mark.parametrize("msg_type", list(JAZZY_TYPE_HASHES), ids=lambda t: t.__name__)
def test_computed_hash_equals_jazzy(msg_type):
    assert type_support_for(msg_type).type_hash == JAZZY_TYPE_HASHES[msg_type]


def test_hashed_text_is_rosidl_json_for_time():
    # The exact canonical text, written out: default values are not part of it.
    expected = (
        '{"type_description": {"type_name": "builtin_interfaces/msg/Time", "fields": ['
        '{"name": "sec", "type": {"type_id": 6, "capacity": 0, "string_capacity": 0, '
        '"nested_type_name": ""}}, '
        '{"name": "nanosec", "type": {"type_id": 7, "capacity": 0, "string_capacity": 0, '
        '"nested_type_name": ""}}]}, "referenced_type_descriptions": []}'
    )
    descriptions = descriptions_reachable_from(m.Time)
    assert th.hashable_type_description_json("builtin_interfaces/msg/Time", descriptions) == expected
    assert th.compute_type_hash("builtin_interfaces/msg/Time", descriptions) == \
        "RIHS01_" + hashlib.sha256(expected.encode()).hexdigest()


def test_field_type_ids_follow_field_type_msg():
    joint_state = individual_description_of(m.JointState)
    ids = {f.name: (f.type.type_id, f.type.nested_type_name) for f in joint_state.fields}
    assert ids == {
        "header": (1, "std_msgs/msg/Header"),   # NESTED_TYPE
        "name": (161, ""),                      # STRING_UNBOUNDED_SEQUENCE
        "position": (155, ""),                  # DOUBLE_UNBOUNDED_SEQUENCE
        "velocity": (155, ""),
        "effort": (155, ""),
    }
    status = {f.name: f.type for f in individual_description_of(m.DiagnosticStatus).fields}
    assert status["level"].type_id == th.FIELD_TYPE_BYTE
    assert status["values"].type_id == 145 and status["values"].nested_type_name == \
        "diagnostic_msgs/msg/KeyValue"
    gid = individual_description_of(m.Gid).fields[0].type
    assert (gid.type_id, gid.capacity) == (51, 16)   # UINT8_ARRAY of 16
    node_info = {f.name: f.type for f in individual_description_of(m.NodeEntitiesInfo).fields}
    assert (node_info["node_name"].type_id, node_info["node_name"].string_capacity) == (21, 256)


def test_references_are_sorted_and_transitive():
    descriptions = descriptions_reachable_from(m.DiagnosticArray)
    assert th.referenced_type_names("diagnostic_msgs/msg/DiagnosticArray", descriptions) == [
        "builtin_interfaces/msg/Time",
        "diagnostic_msgs/msg/DiagnosticStatus",
        "diagnostic_msgs/msg/KeyValue",
        "std_msgs/msg/Header",
    ]
    text = th.hashable_type_description_json("diagnostic_msgs/msg/DiagnosticArray", descriptions)
    document = json.loads(text)
    assert [d["type_name"] for d in document["referenced_type_descriptions"]] == sorted(
        d["type_name"] for d in document["referenced_type_descriptions"])


def test_field_type_shapes():
    assert th.field_type(th.FIELD_TYPE_DOUBLE) == th.FieldType(11)
    assert th.field_type(th.FIELD_TYPE_DOUBLE, array_size=3) == th.FieldType(59, 3)
    assert th.field_type(th.FIELD_TYPE_INT32, sequence_bound=7) == th.FieldType(102, 7)
    assert th.field_type(th.FIELD_TYPE_STRING, unbounded_sequence=True).type_id == 161
    with pytest.raises(ValueError):
        th.field_type(th.FIELD_TYPE_DOUBLE, array_size=3, unbounded_sequence=True)


def test_missing_reference_is_reported():
    alone = {"a/msg/A": th.IndividualTypeDescription(
        "a/msg/A", (th.Field("b", th.FieldType(1, nested_type_name="a/msg/B")),))}
    with pytest.raises(KeyError, match="a/msg/B"):
        th.compute_type_hash("a/msg/A", alone)


def test_user_data_encoding_round_trip():
    value = JAZZY_TYPE_HASHES[m.JointState]
    encoded = th.user_data_for_type_hash(value)
    assert encoded == f"typehash={value};".encode()
    assert th.type_hash_from_user_data(encoded) == value
    assert th.type_hash_from_user_data(b"enclave=/;typehash=" + value.encode() + b";x=y;") == value
    assert th.type_hash_from_user_data(b"enclave=/;") == ""
