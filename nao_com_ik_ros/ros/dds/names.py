"""ROS 2 name rules: validation, expansion of relative / private names, and remapping.

Follows rcl: ``~`` is the node's private namespace (``<ns>/<node>``), relative names are
resolved against the node namespace, ``{node}`` / ``{ns}`` / ``{namespace}`` are
substituted, and remap rules (``[node:]from:=to``) are matched after expansion, node-local
rules before global ones, first match wins.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterable, Optional

from .exceptions import InvalidNamespaceException, InvalidNodeNameException, InvalidTopicNameException

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_NODE_NAME = _TOKEN
MAX_NODE_NAME_LENGTH = 255


def validate_node_name(node_name: str) -> None:
    """Raise InvalidNodeNameException unless ``node_name`` is a valid ROS node name."""
    if not node_name:
        raise InvalidNodeNameException("node name must not be empty")
    if len(node_name) > MAX_NODE_NAME_LENGTH:
        raise InvalidNodeNameException(f"node name {node_name!r} is longer than 255 characters")
    if not _NODE_NAME.match(node_name):
        raise InvalidNodeNameException(
            f"node name {node_name!r} must contain only letters, digits and '_' "
            "and must not start with a digit")


def normalize_namespace(namespace: Optional[str]) -> str:
    """'' or None -> '/', 'ns' -> '/ns' (as rcl_node_init accepts), then validate."""
    namespace = namespace or "/"
    if not namespace.startswith("/"):
        namespace = "/" + namespace
    validate_namespace(namespace)
    return namespace


def validate_namespace(namespace: str) -> None:
    """Raise InvalidNamespaceException unless ``namespace`` is an absolute, valid namespace."""
    if namespace == "/":
        return
    if not namespace.startswith("/"):
        raise InvalidNamespaceException(f"namespace {namespace!r} must be absolute")
    if namespace.endswith("/"):
        raise InvalidNamespaceException(f"namespace {namespace!r} must not end with '/'")
    for token in namespace[1:].split("/"):
        if not _TOKEN.match(token):
            raise InvalidNamespaceException(
                f"namespace {namespace!r}: each part must be letters, digits, '_', not start "
                "with a digit, and parts are separated by single '/'")


def validate_topic_name(topic: str) -> None:
    """Validate a topic name as written by a user (may be relative or start with '~')."""
    if not topic:
        raise InvalidTopicNameException("topic name must not be empty")
    if topic.endswith("/"):
        raise InvalidTopicNameException(f"topic name {topic!r} must not end with '/'")
    if "~" in topic[1:] or (topic.startswith("~") and len(topic) > 1 and topic[1] != "/"):
        raise InvalidTopicNameException(f"topic name {topic!r}: '~' may only start the name, as '~/'")
    body = re.sub(r"\{[^}]*\}", "x", topic)  # substitutions are checked after expansion
    if not re.fullmatch(r"[A-Za-z0-9_/~]*", body):
        raise InvalidTopicNameException(
            f"topic name {topic!r} must contain only letters, digits, '_', '/', '~' and {{}}")
    if "//" in body:
        raise InvalidTopicNameException(f"topic name {topic!r} must not contain '//'")


def validate_full_topic_name(topic: str) -> None:
    """Validate an expanded (absolute) topic name."""
    if not topic.startswith("/"):
        raise InvalidTopicNameException(f"topic name {topic!r} is not absolute")
    if topic == "/":
        raise InvalidTopicNameException("topic name must not be '/'")
    if topic.endswith("/"):
        raise InvalidTopicNameException(f"topic name {topic!r} must not end with '/'")
    for token in topic[1:].split("/"):
        if not _TOKEN.match(token):
            raise InvalidTopicNameException(
                f"topic name {topic!r}: each part must be letters, digits, '_' and must "
                "not start with a digit")


def private_namespace(node_name: str, node_namespace: str) -> str:
    """The node's ``~``: ``/ns/node`` (or ``/node`` in the root namespace)."""
    return ("" if node_namespace == "/" else node_namespace) + "/" + node_name


def expand_topic_name(topic: str, node_name: str, node_namespace: str) -> str:
    """rcl_expand_topic_name: the absolute name ``topic`` denotes for this node."""
    validate_topic_name(topic)
    private = private_namespace(node_name, node_namespace)
    if topic == "~":
        expanded = private
    elif topic.startswith("~/"):
        expanded = private + topic[1:]
    else:
        expanded = topic
    expanded = (expanded.replace("{node}", node_name)
                .replace("{namespace}", node_namespace).replace("{ns}", node_namespace))
    if not expanded.startswith("/"):
        expanded = ("" if node_namespace == "/" else node_namespace) + "/" + expanded
    expanded = re.sub(r"/+", "/", expanded)
    validate_full_topic_name(expanded)
    return expanded


@dataclass(frozen=True)
class RemapRule:
    """One ``-r [node:]from:=to`` rule. ``match`` is ``__node``/``__name``/``__ns`` or a name."""

    match: str
    replacement: str
    node_name: Optional[str] = None  # only this node's names are remapped when set

    @property
    def is_node_name_rule(self) -> bool:
        return self.match in ("__node", "__name")

    @property
    def is_namespace_rule(self) -> bool:
        return self.match == "__ns"

    @property
    def is_name_rule(self) -> bool:
        return not (self.is_node_name_rule or self.is_namespace_rule)

    def applies_to_node(self, node_name: str) -> bool:
        return self.node_name is None or self.node_name == node_name


def remap_node_name(rules: Iterable[RemapRule], node_name: str) -> str:
    """The node name after the first ``__node:=`` rule that applies (or unchanged)."""
    for rule in rules:
        if rule.is_node_name_rule and rule.applies_to_node(node_name):
            validate_node_name(rule.replacement)
            return rule.replacement
    return node_name


def remap_namespace(rules: Iterable[RemapRule], node_name: str, node_namespace: str) -> str:
    """The namespace after the first ``__ns:=`` rule that applies (or unchanged)."""
    for rule in rules:
        if rule.is_namespace_rule and rule.applies_to_node(node_name):
            return normalize_namespace(rule.replacement)
    return node_namespace


def remap_topic_name(rules: Iterable[RemapRule], expanded_topic: str,
                     node_name: str, node_namespace: str) -> str:
    """Apply the first matching name rule to an already expanded topic name."""
    for rule in rules:
        if not (rule.is_name_rule and rule.applies_to_node(node_name)):
            continue
        if expand_topic_name(rule.match, node_name, node_namespace) == expanded_topic:
            return expand_topic_name(rule.replacement, node_name, node_namespace)
    return expanded_topic


def dds_topic_name(ros_topic: str, *, avoid_ros_namespace_conventions: bool = False) -> str:
    """DDS topic for a ROS topic: ``rt`` + absolute name (``/a/b`` -> ``rt/a/b``)."""
    return ros_topic if avoid_ros_namespace_conventions else "rt" + ros_topic
