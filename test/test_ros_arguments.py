"""Name resolution, remap rules, ``--ros-args`` parsing and parameter files (no DDS needed)."""

from __future__ import annotations

import textwrap

import pytest

from nao_com_ik_ros.ros.dds import names
from nao_com_ik_ros.ros.dds.arguments import parse_remap_rule, parse_ros_arguments, remove_ros_args
from nao_com_ik_ros.ros.dds.exceptions import (
    InvalidNamespaceException, InvalidNodeNameException, InvalidTopicNameException,
    UnknownROSArgsError,
)
from nao_com_ik_ros.ros.dds.parameters import (
    Parameter, ParameterOverrides, coerce_to_declared_type, node_pattern_matches, parse_yaml_value,
)


# --- names ----------------------------------------------------------------------------------
@pytest.mark.parametrize("topic, ns, expected", [
    ("joint_states", "/", "/joint_states"),
    ("joint_states", "/robot", "/robot/joint_states"),
    ("/joint_states", "/robot", "/joint_states"),
    ("~/target_com", "/", "/com_ik/target_com"),
    ("~/target_com", "/robot/left", "/robot/left/com_ik/target_com"),
    ("~", "/robot", "/robot/com_ik"),
    ("{node}/x", "/robot", "/robot/com_ik/x"),
    ("a/b", "/ns", "/ns/a/b"),
])
def test_expand_topic_name(topic, ns, expected):
    assert names.expand_topic_name(topic, "com_ik", ns) == expected


@pytest.mark.parametrize("bad", ["", "a//b", "a/", "~x", "a/~/b", "a b", "1abc", "/a/2b"])
def test_invalid_topic_names(bad):
    with pytest.raises(InvalidTopicNameException):
        names.expand_topic_name(bad, "node", "/")


def test_node_name_and_namespace_validation():
    names.validate_node_name("nao_sim")
    for bad in ("", "2x", "a-b", "a/b"):
        with pytest.raises(InvalidNodeNameException):
            names.validate_node_name(bad)
    assert names.normalize_namespace(None) == "/"
    assert names.normalize_namespace("") == "/"
    assert names.normalize_namespace("robot") == "/robot"
    for bad in ("/a/", "/a//b", "/1a"):
        with pytest.raises(InvalidNamespaceException):
            names.normalize_namespace(bad)


def test_dds_topic_name_prefix():
    assert names.dds_topic_name("/joint_commands") == "rt/joint_commands"
    assert names.dds_topic_name("/a/b/c") == "rt/a/b/c"
    assert names.dds_topic_name("/raw", avoid_ros_namespace_conventions=True) == "/raw"


def test_remap_rules_apply_after_expansion_first_match_wins():
    rules = [parse_remap_rule("joint_states:=/robot/measured"),
             parse_remap_rule("~/com:=com_out"),
             parse_remap_rule("/joint_states:=/never")]
    assert names.remap_topic_name(rules, "/joint_states", "nao_sim", "/") == "/robot/measured"
    assert names.remap_topic_name(rules, "/ns/nao_sim/com", "nao_sim", "/ns") == "/ns/com_out"
    assert names.remap_topic_name(rules, "/other", "nao_sim", "/") == "/other"


def test_node_targeted_rules():
    rules = [parse_remap_rule("nao_sim:joint_states:=/sim_states"),
             parse_remap_rule("com_ik:__node:=ik2"), parse_remap_rule("__ns:=/robot")]
    assert rules[0].node_name == "nao_sim" and rules[0].match == "joint_states"
    assert names.remap_topic_name(rules, "/joint_states", "nao_sim", "/") == "/sim_states"
    assert names.remap_topic_name(rules, "/joint_states", "com_ik", "/") == "/joint_states"
    assert names.remap_node_name(rules, "com_ik") == "ik2"
    assert names.remap_node_name(rules, "nao_sim") == "nao_sim"
    assert names.remap_namespace(rules, "nao_sim", "/") == "/robot"


def test_bad_remap_rule():
    with pytest.raises(UnknownROSArgsError):
        parse_remap_rule("no_assignment")


# --- --ros-args -----------------------------------------------------------------------------
def test_parse_ros_arguments_sections(tmp_path):
    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters:\n    rate: 20.0\n")
    args = parse_ros_arguments([
        "prog", "--user-flag", "--ros-args", "-r", "__ns:=/robot", "--remap", "a:=b",
        "-p", "rate:=50", "--param", "name:=hello", "--params-file", str(params),
        "--log-level", "debug", "--log-level", "robot.com_ik:=warn", "--disable-rosout-logs",
        "--", "tail", "--ros-args", "-p", "x:=1"])
    assert args.non_ros_args == ["prog", "--user-flag", "tail"]
    assert [(r.match, r.replacement) for r in args.remap_rules] == [("__ns", "/robot"), ("a", "b")]
    # -p then the file: both on /**, the later file value replaces the -p value (rcl order).
    assert args.parameter_overrides.for_node("/robot/com_ik") == {"rate": 20.0, "name": "hello", "x": 1}
    assert args.log_levels == {None: "debug", "robot.com_ik": "warn"}


def test_unknown_ros_argument_is_an_error():
    with pytest.raises(UnknownROSArgsError, match="--bogus"):
        parse_ros_arguments(["--ros-args", "--bogus"])
    with pytest.raises(UnknownROSArgsError):
        parse_ros_arguments(["--ros-args", "-p"])
    # Outside --ros-args anything goes.
    assert parse_ros_arguments(["--bogus"]).non_ros_args == ["--bogus"]


def test_remove_ros_args():
    assert remove_ros_args(["prog", "--once", "--ros-args", "-p", "a:=1", "--", "--plot", "x"]) == [
        "prog", "--once", "--plot", "x"]
    assert remove_ros_args(["prog", "--ros-args", "-r", "a:=b"]) == ["prog"]


# --- parameter values and files ------------------------------------------------------------
@pytest.mark.parametrize("text, value", [
    ("50", 50), ("50.0", 50.0), ("1e-3", 1e-3), ("-2.5E2", -250.0), ("true", True),
    ("False", False), ("hello", "hello"), ("'50'", "50"), ("[1, 2]", [1, 2]),
    ("[0.0, 0.5]", [0.0, 0.5]), ("[a, b]", ["a", "b"]), ("V40", "V40"), ("", ""),
])
def test_command_line_values_are_yaml_typed(text, value):
    parsed = parse_yaml_value(text)
    assert parsed == value and type(parsed) is type(value)


def test_params_file_wildcards_and_node_keys(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            rate: 100.0
            model: V40
        com_ik:
          ros__parameters:
            rate: 50.0
            gains: {kp: 2, kd: 0.5}
        /robot/nao_sim:
          ros__parameters:
            rate: 25.0
        robot:
          other:
            ros__parameters:
              nested_ns: true
        /**/nao_sim:
          ros__parameters:
            anywhere: 1
        """))
    overrides = ParameterOverrides()
    overrides.add_yaml_file(str(path))
    assert overrides.for_node("/com_ik") == {"rate": 50.0, "model": "V40", "gains.kp": 2, "gains.kd": 0.5}
    assert overrides.for_node("/robot/com_ik") == {"rate": 100.0, "model": "V40"}
    assert overrides.for_node("/robot/nao_sim") == {"rate": 25.0, "model": "V40", "anywhere": 1}
    assert overrides.for_node("/robot/other") == {"rate": 100.0, "model": "V40", "nested_ns": True}
    assert overrides.for_node("/nao_sim") == {"rate": 100.0, "model": "V40", "anywhere": 1}


def test_params_file_errors(tmp_path):
    overrides = ParameterOverrides()
    with pytest.raises(ValueError, match="cannot read"):
        overrides.add_yaml_file(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("com_ik:\n  rate: 5\n")
    with pytest.raises(ValueError, match="ros__parameters"):
        overrides.add_yaml_file(str(bad))


@pytest.mark.parametrize("pattern, fqn, matches", [
    ("/**", "/a", True), ("/**", "/x/y/a", True), ("/*", "/a", True), ("/*", "/x/a", False),
    ("/x/*", "/x/a", True), ("a", "/a", True), ("/a", "/x/a", False), ("/**/a", "/x/y/a", True),
    ("/**/a", "/a", True), ("/**/a", "/x/b", False),
])
def test_node_pattern_matching(pattern, fqn, matches):
    assert node_pattern_matches(pattern, fqn) is matches


def test_parameter_types_like_rclpy():
    T = Parameter.Type
    assert T.from_parameter_value(True) == T.BOOL
    assert T.from_parameter_value(3) == T.INTEGER
    assert T.from_parameter_value(3.0) == T.DOUBLE
    assert T.from_parameter_value("x") == T.STRING
    assert T.from_parameter_value([1, 2]) == T.INTEGER_ARRAY
    assert T.from_parameter_value([1.0, 2]) == T.DOUBLE_ARRAY
    assert T.from_parameter_value(["a"]) == T.STRING_ARRAY
    assert T.from_parameter_value([]) == T.BYTE_ARRAY
    assert T.from_parameter_value(None) == T.NOT_SET
    with pytest.raises(TypeError):
        T.from_parameter_value({"a": 1})
    p = Parameter("rate", value=50.0)
    assert (p.name, p.value, p.type_) == ("rate", 50.0, T.DOUBLE)
    with pytest.raises(ValueError):
        Parameter("rate", T.DOUBLE, "fast")


def test_int_accepted_for_double_but_not_the_reverse():
    T = Parameter.Type
    assert coerce_to_declared_type(T.DOUBLE, 50) == (True, 50.0)
    assert coerce_to_declared_type(T.DOUBLE_ARRAY, [0, 1]) == (True, [0.0, 1.0])
    assert coerce_to_declared_type(T.DOUBLE_ARRAY, []) == (True, [])
    assert coerce_to_declared_type(T.INTEGER, 5.5)[0] is False
    assert coerce_to_declared_type(T.DOUBLE, True)[0] is False
    assert coerce_to_declared_type(T.STRING, 3)[0] is False
