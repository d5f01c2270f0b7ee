"""Per-message-type facts the DDS backend needs: ROS name, DDS name, REP 2011 type hash.

The type description is read off the IDL struct itself (field names, order and types), so
the bytes on the wire and the announced hash come from one definition.
"""

from __future__ import annotations

import functools
import typing
from dataclasses import dataclass
from typing import Any, Dict, Tuple, Type

from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl_types

from .. import type_hash as th

# cyclonedds primitive annotation tag -> REP 2011 base field type id.
_PRIMITIVE_TYPE_IDS: Dict[str, int] = {
    "int8": th.FIELD_TYPE_INT8,
    "uint8": th.FIELD_TYPE_UINT8,
    "int16": th.FIELD_TYPE_INT16,
    "uint16": th.FIELD_TYPE_UINT16,
    "int32": th.FIELD_TYPE_INT32,
    "uint32": th.FIELD_TYPE_UINT32,
    "int64": th.FIELD_TYPE_INT64,
    "uint64": th.FIELD_TYPE_UINT64,
    "float32": th.FIELD_TYPE_FLOAT,
    "float64": th.FIELD_TYPE_DOUBLE,
    "byte": th.FIELD_TYPE_BYTE,
    "char": th.FIELD_TYPE_CHAR,
}
_PLAIN_PYTHON_TYPE_IDS: Dict[type, int] = {
    str: th.FIELD_TYPE_STRING,
    bool: th.FIELD_TYPE_BOOLEAN,
    float: th.FIELD_TYPE_DOUBLE,
    int: th.FIELD_TYPE_INT64,
}


def ros_type_name_of(msg_type: Type[IdlStruct]) -> str:
    """``sensor_msgs::msg::dds_::JointState_`` -> ``sensor_msgs/msg/JointState``."""
    dds_name = dds_type_name_of(msg_type)
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        raise TypeError(f"{dds_name!r} is not a ROS 2 DDS type name (pkg::msg::dds_::Name_)")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def dds_type_name_of(msg_type: Type[IdlStruct]) -> str:
    """The DDS type name carried in discovery, e.g. ``std_msgs::msg::dds_::Header_``."""
    name = getattr(msg_type, "__idl_typename__", None)
    if not isinstance(name, str):
        raise TypeError(f"{msg_type!r} is not a DDS message type of this backend")
    return name.replace(".", "::")


def _base_type_id(element: Any) -> Tuple[int, int, str]:
    """(base type id, string capacity, nested type name) of a non-collection element type."""
    if isinstance(element, type) and issubclass(element, IdlStruct):
        return th.FIELD_TYPE_NESTED_TYPE, 0, ros_type_name_of(element)
    if element in _PLAIN_PYTHON_TYPE_IDS:
        return _PLAIN_PYTHON_TYPE_IDS[element], 0, ""
    if typing.get_origin(element) is typing.Annotated:
        _, tag = typing.get_args(element)
        if isinstance(tag, str) and tag in _PRIMITIVE_TYPE_IDS:
            return _PRIMITIVE_TYPE_IDS[tag], 0, ""
        if isinstance(tag, idl_types.bounded_str):
            return th.FIELD_TYPE_BOUNDED_STRING, tag.max_length, ""
    raise TypeError(f"no REP 2011 field type for {element!r}")


def field_type_of(annotation: Any) -> th.FieldType:
    """REP 2011 ``FieldType`` of one IDL struct field annotation."""
    if typing.get_origin(annotation) is typing.Annotated:
        _, tag = typing.get_args(annotation)
        if isinstance(tag, idl_types.sequence):
            base, string_capacity, nested = _base_type_id(tag.subtype)
            if tag.max_length:
                return th.field_type(base, sequence_bound=tag.max_length,
                                     string_capacity=string_capacity, nested_type_name=nested)
            return th.field_type(base, unbounded_sequence=True,
                                 string_capacity=string_capacity, nested_type_name=nested)
        if isinstance(tag, idl_types.array):
            base, string_capacity, nested = _base_type_id(tag.subtype)
            return th.field_type(base, array_size=tag.length,
                                 string_capacity=string_capacity, nested_type_name=nested)
    base, string_capacity, nested = _base_type_id(annotation)
    return th.field_type(base, string_capacity=string_capacity, nested_type_name=nested)


def individual_description_of(msg_type: Type[IdlStruct]) -> th.IndividualTypeDescription:
    """The REP 2011 individual type description of an IDL struct (fields in declared order)."""
    fields = tuple(
        th.Field(name, field_type_of(annotation))
        for name, annotation in msg_type.__annotations__.items()
    )
    return th.IndividualTypeDescription(ros_type_name_of(msg_type), fields)


def _nested_struct_types(msg_type: Type[IdlStruct]) -> list:
    nested = []
    for annotation in msg_type.__annotations__.values():
        candidate = annotation
        if typing.get_origin(annotation) is typing.Annotated:
            _, tag = typing.get_args(annotation)
            if isinstance(tag, (idl_types.sequence, idl_types.array)):
                candidate = tag.subtype
        if isinstance(candidate, type) and issubclass(candidate, IdlStruct):
            nested.append(candidate)
    return nested


def descriptions_reachable_from(msg_type: Type[IdlStruct]) -> Dict[str, th.IndividualTypeDescription]:
    """Individual descriptions of ``msg_type`` and every struct it (transitively) contains."""
    found: Dict[str, th.IndividualTypeDescription] = {}
    pending = [msg_type]
    while pending:
        current = pending.pop()
        name = ros_type_name_of(current)
        if name in found:
            continue
        found[name] = individual_description_of(current)
        pending.extend(_nested_struct_types(current))
    return found


@dataclass(frozen=True)
class TypeSupport:
    """What discovery and matching need to know about one message type."""

    msg_type: type
    ros_type_name: str   # sensor_msgs/msg/JointState
    dds_type_name: str   # sensor_msgs::msg::dds_::JointState_
    type_hash: str       # RIHS01_<64 hex>


@functools.lru_cache(maxsize=None)
def type_support_for(msg_type: type) -> TypeSupport:
    """Type support of a DDS-backend message class; TypeError for anything else."""
    if not (isinstance(msg_type, type) and issubclass(msg_type, IdlStruct)):
        raise TypeError(
            f"{msg_type!r} is not a message type of the DDS backend; "
            "use the classes in nao_com_ik_ros.ros.messages"
        )
    ros_name = ros_type_name_of(msg_type)
    return TypeSupport(
        msg_type=msg_type,
        ros_type_name=ros_name,
        dds_type_name=dds_type_name_of(msg_type),
        type_hash=th.compute_type_hash(ros_name, descriptions_reachable_from(msg_type)),
    )
