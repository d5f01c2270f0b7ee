"""``--ros-args`` command-line parsing, as rcl does it for what users of these nodes need.

Understood inside ``--ros-args ... [--]`` (several sections allowed):
  ``-r/--remap [node:]from:=to`` (incl. ``__node:=``, ``__name:=``, ``__ns:=``),
  ``-p/--param name:=value``, ``--params-file FILE``, ``--log-level [logger:=]level``,
  ``-e/--enclave X``; the rosout / stdout / external-lib log switches are accepted and
  have no effect here. Anything else inside a ROS section is an error, as in rcl.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

from .exceptions import UnknownROSArgsError
from .names import RemapRule
from .parameters import ParameterOverrides

ROS_ARGS_FLAG = "--ros-args"
END_OF_ROS_ARGS = "--"

_FLAGS_WITHOUT_VALUE = {
    "--enable-rosout-logs", "--disable-rosout-logs",
    "--enable-stdout-logs", "--disable-stdout-logs",
    "--enable-external-lib-logs", "--disable-external-lib-logs",
}
_FLAGS_WITH_IGNORED_VALUE = {"--log-config-file", "--log-file-name"}
LOG_LEVELS = ("debug", "info", "warn", "warning", "error", "fatal", "unset")


@dataclass
class RosArguments:
    """What one argument vector asks of ROS."""

    remap_rules: List[RemapRule] = field(default_factory=list)
    parameter_overrides: ParameterOverrides = field(default_factory=ParameterOverrides)
    log_levels: Dict[Optional[str], str] = field(default_factory=dict)  # None = default level
    enclave: Optional[str] = None
    non_ros_args: List[str] = field(default_factory=list)


def parse_remap_rule(text: str) -> RemapRule:
    """``[node:]from:=to`` -> RemapRule (node-prefix only when the part before ':' is a name)."""
    lhs, sep, rhs = text.partition(":=")
    if not sep or not lhs or not rhs:
        raise UnknownROSArgsError(f"remap rule {text!r} must look like 'from:=to'")
    node_name: Optional[str] = None
    if ":" in lhs:
        prefix, _, rest = lhs.partition(":")
        # 'rostopic://x' style URL prefixes are not node names.
        if prefix and not rest.startswith("//"):
            node_name, lhs = prefix, rest
    return RemapRule(match=lhs, replacement=rhs, node_name=node_name)


def _parse_log_level(text: str, into: Dict[Optional[str], str]) -> None:
    logger, sep, level = text.rpartition(":=")
    if not sep:
        logger, level = "", text
    if level.lower() not in LOG_LEVELS:
        raise UnknownROSArgsError(f"--log-level {text!r}: level must be one of {', '.join(LOG_LEVELS)}")
    into[logger or None] = level.lower()


def parse_ros_arguments(argv: Optional[Sequence[str]]) -> RosArguments:
    """Parse an argument vector (``sys.argv``-like, program name included or not)."""
    result = RosArguments()
    args = list(argv or [])
    in_ros_section = False
    index = 0

    def value_of(flag: str) -> str:
        nonlocal index
        if index + 1 >= len(args):
            raise UnknownROSArgsError(f"{flag} needs a value")
        index += 1
        return args[index]

    while index < len(args):
        arg = args[index]
        if not in_ros_section:
            if arg == ROS_ARGS_FLAG:
                in_ros_section = True
            else:
                result.non_ros_args.append(arg)
        elif arg == ROS_ARGS_FLAG:
            pass
        elif arg == END_OF_ROS_ARGS:
            in_ros_section = False
        elif arg in ("-r", "--remap"):
            result.remap_rules.append(parse_remap_rule(value_of(arg)))
        elif arg in ("-p", "--param"):
            try:
                result.parameter_overrides.add_command_line_value(value_of(arg))
            except ValueError as error:
                raise UnknownROSArgsError(str(error)) from error
        elif arg == "--params-file":
            result.parameter_overrides.add_yaml_file(value_of(arg))
        elif arg == "--log-level":
            _parse_log_level(value_of(arg), result.log_levels)
        elif arg in ("-e", "--enclave"):
            result.enclave = value_of(arg)
        elif arg in _FLAGS_WITHOUT_VALUE:
            pass
        elif arg in _FLAGS_WITH_IGNORED_VALUE:
            value_of(arg)
        else:
            raise UnknownROSArgsError(f"Found unknown ROS arguments: [{arg!r}]")
        index += 1
    return result


def remove_ros_args(args: Optional[Sequence[str]] = None) -> List[str]:
    """The arguments with every ``--ros-args ... [--]`` section removed (rclpy.utilities)."""
    import sys

    if args is None:
        args = sys.argv
    kept: List[str] = []
    in_ros_section = False
    for arg in args:
        if not in_ros_section:
            if arg == ROS_ARGS_FLAG:
                in_ros_section = True
            else:
                kept.append(arg)
        elif arg == END_OF_ROS_ARGS:
            in_ros_section = False
    return kept
