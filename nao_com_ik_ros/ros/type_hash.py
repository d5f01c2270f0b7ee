"""ROS 2 interface type hashes (REP 2011, version RIHS01), computed from type descriptions.

A type hash is the SHA-256 of a canonical JSON rendering of the type's description: the
type itself plus every type it references (recursively), sorted by name, each as a list
of fields with a numeric field type id (``type_description_interfaces/msg/FieldType``),
an array capacity, a string capacity and the nested type's name. Default values are not
part of the hash. The JSON uses Python's ``json.dumps`` with ``', '`` / ``': '`` separators,
no indentation and keys in the order written here, exactly as ``rosidl`` generates it.

This module knows nothing about DDS or rclpy; the DDS backend builds descriptions from its
IDL structs (``nao_com_ik_ros.ros.dds.type_support``).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Dict, Iterable, List, Mapping, Optional, Tuple

RIHS01_PREFIX = "RIHS01_"

# Base field type ids from type_description_interfaces/msg/FieldType.msg.
FIELD_TYPE_NOT_SET = 0
FIELD_TYPE_NESTED_TYPE = 1
FIELD_TYPE_INT8 = 2
FIELD_TYPE_UINT8 = 3
FIELD_TYPE_INT16 = 4
FIELD_TYPE_UINT16 = 5
FIELD_TYPE_INT32 = 6
FIELD_TYPE_UINT32 = 7
FIELD_TYPE_INT64 = 8
FIELD_TYPE_UINT64 = 9
FIELD_TYPE_FLOAT = 10
FIELD_TYPE_DOUBLE = 11
FIELD_TYPE_LONG_DOUBLE = 12
FIELD_TYPE_CHAR = 13
FIELD_TYPE_WCHAR = 14
FIELD_TYPE_BOOLEAN = 15
FIELD_TYPE_BYTE = 16
FIELD_TYPE_STRING = 17
FIELD_TYPE_WSTRING = 18
FIELD_TYPE_FIXED_STRING = 19
FIELD_TYPE_FIXED_WSTRING = 20
FIELD_TYPE_BOUNDED_STRING = 21
FIELD_TYPE_BOUNDED_WSTRING = 22

# A collection of a base type adds one of these offsets to the base id (e.g. double[] = 11 + 144).
ARRAY_OFFSET = 48
BOUNDED_SEQUENCE_OFFSET = 96
UNBOUNDED_SEQUENCE_OFFSET = 144


@dataclass(frozen=True)
class FieldType:
    """The type of one field: REP 2011 type id, array capacity, string bound, nested type name."""

    type_id: int
    capacity: int = 0
    string_capacity: int = 0
    nested_type_name: str = ""


@dataclass(frozen=True)
class Field:
    """One field of a message: its name and type."""

    name: str
    type: FieldType


@dataclass(frozen=True)
class IndividualTypeDescription:
    """A message type without its references: ``pkg/msg/Name`` and its fields in .msg order."""

    type_name: str
    fields: Tuple[Field, ...]

    def nested_type_names(self) -> List[str]:
        """Names of the types this one refers to directly, in field order."""
        return [f.type.nested_type_name for f in self.fields if f.type.nested_type_name]


def field_type(
    base_type_id: int,
    *,
    array_size: Optional[int] = None,
    sequence_bound: Optional[int] = None,
    unbounded_sequence: bool = False,
    string_capacity: int = 0,
    nested_type_name: str = "",
) -> FieldType:
    """Build a ``FieldType`` from a base type id and the collection shape around it.

    ``array_size`` for ``T[N]``, ``sequence_bound`` for ``T[<=N]``, ``unbounded_sequence``
    for ``T[]``; at most one of them. ``string_capacity`` for ``string<=N`` elements.
    """
    shapes = sum([array_size is not None, sequence_bound is not None, unbounded_sequence])
    if shapes > 1:
        raise ValueError("a field is at most one of array, bounded sequence, unbounded sequence")
    type_id, capacity = base_type_id, 0
    if array_size is not None:
        type_id, capacity = base_type_id + ARRAY_OFFSET, array_size
    elif sequence_bound is not None:
        type_id, capacity = base_type_id + BOUNDED_SEQUENCE_OFFSET, sequence_bound
    elif unbounded_sequence:
        type_id = base_type_id + UNBOUNDED_SEQUENCE_OFFSET
    return FieldType(type_id, capacity, string_capacity, nested_type_name)


def _individual_to_json_dict(description: IndividualTypeDescription) -> Dict[str, object]:
    # Key order matters: it is part of the hashed text.
    return {
        "type_name": description.type_name,
        "fields": [
            {
                "name": f.name,
                "type": {
                    "type_id": f.type.type_id,
                    "capacity": f.type.capacity,
                    "string_capacity": f.type.string_capacity,
                    "nested_type_name": f.type.nested_type_name,
                },
            }
            for f in description.fields
        ],
    }


def referenced_type_names(
    type_name: str, descriptions: Mapping[str, IndividualTypeDescription]
) -> List[str]:
    """All types reachable from ``type_name`` (not itself), sorted by name as REP 2011 wants."""
    seen: set = set()
    pending = list(descriptions[type_name].nested_type_names())
    while pending:
        name = pending.pop()
        if name in seen:
            continue
        if name not in descriptions:
            raise KeyError(f"type description of {name!r} (referenced from {type_name!r}) is missing")
        seen.add(name)
        pending.extend(descriptions[name].nested_type_names())
    return sorted(seen)


def hashable_type_description_json(
    type_name: str, descriptions: Mapping[str, IndividualTypeDescription]
) -> str:
    """The exact text REP 2011 hashes for ``type_name`` (default values already left out)."""
    document = {
        "type_description": _individual_to_json_dict(descriptions[type_name]),
        "referenced_type_descriptions": [
            _individual_to_json_dict(descriptions[name])
            for name in referenced_type_names(type_name, descriptions)
        ],
    }
    return json.dumps(
        document,
        skipkeys=False,
        ensure_ascii=True,
        check_circular=True,
        allow_nan=False,
        indent=None,
        separators=(", ", ": "),
        sort_keys=False,
    )


def compute_type_hash(
    type_name: str, descriptions: Mapping[str, IndividualTypeDescription]
) -> str:
    """The RIHS01 type hash string (``RIHS01_<64 hex>``) of ``type_name``.

    ``descriptions`` maps ``pkg/msg/Name`` to individual descriptions and must contain the
    type and everything it references.
    """
    text = hashable_type_description_json(type_name, descriptions)
    return RIHS01_PREFIX + hashlib.sha256(text.encode("utf-8")).hexdigest()


def index_descriptions(
    descriptions: Iterable[IndividualTypeDescription],
) -> Dict[str, IndividualTypeDescription]:
    """Map a collection of descriptions by type name (later duplicates must be identical)."""
    index: Dict[str, IndividualTypeDescription] = {}
    for description in descriptions:
        known = index.get(description.type_name)
        if known is not None and known != description:
            raise ValueError(f"two different descriptions of {description.type_name!r}")
        index[description.type_name] = description
    return index


def user_data_for_type_hash(type_hash: str) -> bytes:
    """The endpoint USER_DATA QoS value ROS 2 Jazzy uses to announce a type hash."""
    return f"typehash={type_hash};".encode("ascii")


def type_hash_from_user_data(user_data: bytes) -> str:
    """Extract ``RIHS01_...`` from an endpoint's USER_DATA, or ``""`` when there is none."""
    for part in user_data.decode("utf-8", "replace").split(";"):
        key, sep, value = part.strip().partition("=")
        if sep and key == "typehash":
            return value
    return ""
