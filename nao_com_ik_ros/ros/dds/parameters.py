"""Parameters as rclpy has them, and parameter overrides from ``--ros-args`` and YAML files.

``Parameter`` / ``Parameter.Type`` / ``ParameterDescriptor`` / ``SetParametersResult`` mirror
rclpy and rcl_interfaces. ``ParameterOverrides`` mirrors rcl's ``rcl_params_t``: entries keyed
by node-name pattern (``/**``, ``/ns/node``, ``node``) in first-seen order, later values for
the same pattern and name replacing earlier ones; a node gets every matching entry's
values applied in that order.
"""

from __future__ import annotations

import array
import re
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, Dict, Iterator, List, Optional, Tuple

import yaml


class _RosYamlLoader(yaml.SafeLoader):
    """YAML as rcl reads parameter values: also ``1e-3`` (no dot) is a double."""


_ROS_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_RosYamlLoader.add_implicit_resolver("tag:yaml.org,2002:float", _ROS_FLOAT, list("-+0123456789."))


def parse_yaml_value(text: str) -> Any:
    """Type a ``-p name:=value`` value as ROS does: YAML (``5`` int, ``5.0`` double, ``true`` bool,
    ``[1, 2]`` list, anything else a string)."""
    if not text.strip():
        return text  # "-p name:=" is an empty string
    try:
        value = yaml.load(text, Loader=_RosYamlLoader)
    except yaml.YAMLError:
        return text
    if value is None and text.strip() not in ("~", "null", "Null", "NULL"):
        return text
    if isinstance(value, dict):
        return text  # a mapping is not a parameter value; keep what the user wrote
    return value


class Parameter:
    """A named, typed parameter value, as ``rclpy.parameter.Parameter``."""

    class Type(IntEnum):
        NOT_SET = 0
        BOOL = 1
        INTEGER = 2
        DOUBLE = 3
        STRING = 4
        BYTE_ARRAY = 5
        BOOL_ARRAY = 6
        INTEGER_ARRAY = 7
        DOUBLE_ARRAY = 8
        STRING_ARRAY = 9

        @classmethod
        def from_parameter_value(cls, parameter_value: Any) -> "Parameter.Type":
            """The type rclpy infers for a Python value (TypeError when there is none)."""
            if parameter_value is None:
                return cls.NOT_SET
            if isinstance(parameter_value, bool):
                return cls.BOOL
            if isinstance(parameter_value, int):
                return cls.INTEGER
            if isinstance(parameter_value, float):
                return cls.DOUBLE
            if isinstance(parameter_value, str):
                return cls.STRING
            if isinstance(parameter_value, (bytes, bytearray)):
                return cls.BYTE_ARRAY
            if isinstance(parameter_value, (list, tuple, array.array)):
                items = list(parameter_value)
                if all(isinstance(v, bytes) for v in items):
                    return cls.BYTE_ARRAY  # rclpy's rule: an empty list is a byte array
                if all(isinstance(v, bool) for v in items):
                    return cls.BOOL_ARRAY
                if all(isinstance(v, int) and not isinstance(v, bool) for v in items):
                    return cls.INTEGER_ARRAY
                if all(isinstance(v, float) for v in items):
                    return cls.DOUBLE_ARRAY
                if all(isinstance(v, str) for v in items):
                    return cls.STRING_ARRAY
                # Mixed ints and floats (YAML [0, 0.5]): a double array is what anyone means.
                if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
                    return cls.DOUBLE_ARRAY
            raise TypeError(f"The given value is not one of the allowed types '{parameter_value!r}'.")

        def check(self, parameter_value: Any) -> bool:
            """Whether ``parameter_value`` has exactly this type."""
            try:
                return Parameter.Type.from_parameter_value(parameter_value) == self
            except TypeError:
                return False

    def __init__(self, name: str, type_: Optional["Parameter.Type"] = None, value: Any = None) -> None:
        if type_ is None:
            type_ = Parameter.Type.from_parameter_value(value)
        type_ = Parameter.Type(type_)
        if value is not None and type_ != Parameter.Type.NOT_SET and not _value_fits(type_, value):
            raise ValueError(f"Type '{type_.name}' and value '{value!r}' do not agree")
        self._name = name
        self._type_ = type_
        self._value = _normalised_value(type_, value)

    @property
    def name(self) -> str:
        return self._name

    @property
    def type_(self) -> "Parameter.Type":
        return self._type_

    @property
    def value(self) -> Any:
        return self._value

    def get_parameter_value(self) -> "ParameterValue":
        return ParameterValue(type=int(self._type_), value=self._value)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Parameter) and self._name == other._name
                and self._type_ == other._type_ and self._value == other._value)

    def __repr__(self) -> str:
        return f"Parameter(name={self._name!r}, type_={self._type_.name}, value={self._value!r})"


def _value_fits(type_: Parameter.Type, value: Any) -> bool:
    try:
        inferred = Parameter.Type.from_parameter_value(value)
    except TypeError:
        return False
    if inferred == type_:
        return True
    # An empty list fits every array type.
    return isinstance(value, (list, tuple, array.array)) and len(value) == 0 and type_ in _ARRAY_TYPES


_ARRAY_TYPES = (Parameter.Type.BYTE_ARRAY, Parameter.Type.BOOL_ARRAY, Parameter.Type.INTEGER_ARRAY,
                Parameter.Type.DOUBLE_ARRAY, Parameter.Type.STRING_ARRAY)


def _normalised_value(type_: Parameter.Type, value: Any) -> Any:
    if value is None:
        return None
    if type_ == Parameter.Type.DOUBLE_ARRAY:
        return [float(v) for v in value]
    if type_ in (Parameter.Type.BOOL_ARRAY, Parameter.Type.INTEGER_ARRAY, Parameter.Type.STRING_ARRAY):
        return list(value)
    return value


def coerce_to_declared_type(declared: Parameter.Type, value: Any) -> Tuple[bool, Any]:
    """(accepted, value) for assigning ``value`` to a parameter declared with ``declared``.

    Exact types are accepted; so are ints for a DOUBLE and int lists for a DOUBLE_ARRAY
    (``-p rate:=50`` for a rate declared as 50.0) — ROS would refuse, which helps no one.
    """
    if declared == Parameter.Type.NOT_SET:
        return True, value
    if _value_fits(declared, value):
        return True, _normalised_value(declared, value)
    if declared == Parameter.Type.DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        return True, float(value)
    if declared == Parameter.Type.DOUBLE_ARRAY and isinstance(value, (list, tuple)) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return True, [float(v) for v in value]
    return False, value


@dataclass
class ParameterValue:
    """rcl_interfaces/ParameterValue, reduced to (type, python value)."""

    type: int = 0
    value: Any = None


@dataclass
class FloatingPointRange:
    from_value: float = 0.0
    to_value: float = 0.0
    step: float = 0.0


@dataclass
class IntegerRange:
    from_value: int = 0
    to_value: int = 0
    step: int = 0


@dataclass
class ParameterDescriptor:
    """rcl_interfaces/ParameterDescriptor (ranges hold at most one element, as in ROS)."""

    name: str = ""
    type: int = 0
    description: str = ""
    additional_constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False
    floating_point_range: List[FloatingPointRange] = field(default_factory=list)
    integer_range: List[IntegerRange] = field(default_factory=list)


@dataclass
class SetParametersResult:
    """rcl_interfaces/SetParametersResult."""

    successful: bool = False
    reason: str = ""


def node_pattern_matches(pattern: str, node_fqn: str) -> bool:
    """Whether a params-file node key (``/**``, ``/*/node``, ``/ns/node``, ``node``) names this node.

    ``*`` stands for one name token, ``**`` for any number of tokens (rcl's wildcards).
    """
    if not pattern.startswith("/"):
        pattern = "/" + pattern
    regex = ""
    for token in pattern[1:].split("/"):
        if token == "**":
            regex += r"(?:/[^/]+)*"
        elif token == "*":
            regex += r"/[^/]+"
        else:
            regex += "/" + re.escape(token)
    return re.fullmatch(regex, node_fqn) is not None


def _flatten_parameters(values: Any, prefix: str, out: Dict[str, Any], source: str) -> None:
    if not isinstance(values, dict):
        raise ValueError(f"{source}: 'ros__parameters' must hold a mapping of parameter names")
    for key, value in values.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            _flatten_parameters(value, name, out, source)  # nested keys are dotted names
        else:
            out[name] = value


class ParameterOverrides:
    """Parameter values by node pattern, in the order rcl keeps them."""

    WILDCARD = "/**"

    def __init__(self) -> None:
        self._by_pattern: Dict[str, Dict[str, Any]] = {}

    def set(self, node_pattern: str, name: str, value: Any) -> None:
        if not node_pattern.startswith("/"):
            node_pattern = "/" + node_pattern
        self._by_pattern.setdefault(node_pattern, {})[name] = value

    def add_command_line_value(self, assignment: str) -> None:
        """``name:=value`` from ``-p`` (applies to every node, as in rcl)."""
        name, sep, text = assignment.partition(":=")
        if not sep or not name:
            raise ValueError(f"-p expects name:=value, got {assignment!r}")
        self.set(self.WILDCARD, name, parse_yaml_value(text))

    def add_yaml_file(self, path: str) -> None:
        """Load a standard ``node: {ros__parameters: {...}}`` parameters file."""
        try:
            with open(path, "r", encoding="utf-8") as stream:
                document = yaml.load(stream, Loader=_RosYamlLoader)
        except OSError as error:
            raise ValueError(f"cannot read parameters file {path!r}: {error}") from error
        except yaml.YAMLError as error:
            raise ValueError(f"parameters file {path!r} is not valid YAML: {error}") from error
        self.add_yaml_document(document, source=path)

    def add_yaml_document(self, document: Any, *, source: str = "<yaml>") -> None:
        if document is None:
            return
        if not isinstance(document, dict):
            raise ValueError(f"{source}: expected a mapping of node names at the top level")
        found = self._walk_node_keys(document, [], source)
        if not found:
            raise ValueError(f"{source}: no 'ros__parameters' section found")

    def _walk_node_keys(self, mapping: Dict[Any, Any], path: List[str], source: str) -> bool:
        found = False
        for key, value in mapping.items():
            key = str(key)
            if key == "ros__parameters":
                if not path:
                    raise ValueError(f"{source}: 'ros__parameters' must be under a node name")
                pattern = "/" + "/".join(p.strip("/") for p in path)
                flat: Dict[str, Any] = {}
                _flatten_parameters(value or {}, "", flat, source)
                for name, parameter_value in flat.items():
                    self.set(pattern, name, parameter_value)
                found = True
            elif isinstance(value, dict):
                # Nested node keys spell a namespace: {ns: {node: {ros__parameters: ...}}}.
                found = self._walk_node_keys(value, path + [key], source) or found
        return found

    def for_node(self, node_fqn: str) -> Dict[str, Any]:
        """The override values that apply to the node ``/ns/name``, later entries winning."""
        merged: Dict[str, Any] = {}
        for pattern, values in self._by_pattern.items():
            if node_pattern_matches(pattern, node_fqn):
                merged.update(values)
        return merged

    def items(self) -> Iterator[Tuple[str, Dict[str, Any]]]:
        return iter(self._by_pattern.items())

    def __bool__(self) -> bool:
        return bool(self._by_pattern)
