"""Unit tests of the nodes' input checks (no ROS)."""
import math

import numpy as np
import pytest

from nao_com_ik_ros.nodes.command_validation import (orientation_to_rpy, read_joint_state,
                                               target_in_support, validate_ankle_distance)
from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import ALL_JOINT_NAMES


@pytest.mark.parametrize("frame", ["", "support", "/support"])
def test_support_frames_accepted(frame):
    np.testing.assert_allclose(target_in_support(frame, (0.01, -0.05, 0.2), (0, -0.1, 0)), [0.01, -0.05, 0.2])


@pytest.mark.parametrize("support, other_ankle, expected", [
    ("double", (0.0, -0.12, 0.0), (0.0, -0.09, 0.2)),   # side by side: (0, -d, 0)
    ("double", (0.04, -0.1, 0.0), (0.04, -0.07, 0.2)),  # a step stance: the other ankle's x too
    ("left", (0.0, -0.1, 0.02), (0.0, -0.07, 0.22)),    # the lifted right ankle
    ("right", (0.0, 0.1, 0.0), (0.0, 0.03, 0.2)),       # right support: W's own origin
])
def test_right_ankle_frame_is_the_right_ankle_in_every_stance(support, other_ankle, expected):
    from nao_com_ik_ros.nodes.stance_command import StanceCommand

    stance = StanceCommand("planted", support, other_ankle)
    np.testing.assert_allclose(target_in_support("r_ankle_support", (0.0, 0.03, 0.2),
                                                 stance.right_ankle), expected, atol=1e-15)


@pytest.mark.parametrize("frame", ["map", "base_link", "odom", "r_ankle"])
def test_other_frames_rejected(frame):
    with pytest.raises(InvalidInputError) as info:
        target_in_support(frame, (0, 0, 0.2), (0, -0.1, 0))
    assert info.value.field == "target_com.header.frame_id"
    assert frame in str(info.value)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("axis", range(3))
def test_non_finite_targets_rejected(bad, axis):
    point = [0.0, -0.05, 0.2]
    point[axis] = bad
    with pytest.raises(InvalidInputError) as info:
        target_in_support("support", point, (0, -0.1, 0))
    assert info.value.field == f"target_com.point.{'xyz'[axis]}"


def test_quaternion_round_trip_and_small_deviation_normalised():
    rpy = (0.1, -0.3, 0.2)
    np.testing.assert_allclose(orientation_to_rpy("", rpy_to_quaternion(*rpy)), rpy, atol=1e-12)
    q = np.array(rpy_to_quaternion(*rpy)) * 1.004  # |q|^2 - 1 ≈ 0.008: rounding, normalised
    np.testing.assert_allclose(orientation_to_rpy("support", q), rpy, atol=1e-12)


@pytest.mark.parametrize("q, what", [((0, 0, 0, 0), "zero"), ((0, 0, 0, 1.1), "not normalised"),
                                     ((1, 1, 1, 1), "not normalised"),
                                     ((0, 0, 0, math.nan), "finite")])
def test_bad_quaternions_rejected(q, what):
    with pytest.raises(InvalidInputError) as info:
        orientation_to_rpy("", q)
    assert info.value.field.startswith("body_orientation.quaternion")
    assert what in str(info.value)


def test_orientation_frame_checked():
    with pytest.raises(InvalidInputError) as info:
        orientation_to_rpy("world", (0, 0, 0, 1))
    assert info.value.field == "body_orientation.header.frame_id"


@pytest.mark.parametrize("d, what", [(0.0, "> 0"), (-0.1, "> 0"), (math.nan, "finite"),
                                     (math.inf, "finite"), (0.01, "outside"), (0.5, "outside")])
def test_bad_ankle_distances(d, what):
    with pytest.raises(InvalidInputError) as info:
        validate_ankle_distance(d, 0.06, 0.3)
    assert info.value.field == "ankle_distance.data"
    assert what in str(info.value)


def test_joint_state_split_known_unknown():
    reading = read_joint_state(["HeadYaw", "Foo", "LKneePitch"], [0.1, 2.0, 0.5], [], [],
                               ALL_JOINT_NAMES)
    assert reading.positions == {"HeadYaw": 0.1, "LKneePitch": 0.5}
    assert reading.unknown_names == ("Foo",)


@pytest.mark.parametrize("names, pos, vel, eff, field", [
    (["HeadYaw", "HeadPitch"], [0.1], [], [], "joint_states.position"),
    (["HeadYaw"], [0.1, 0.2], [], [], "joint_states.position"),
    (["HeadYaw"], [0.1], [0.0, 0.0], [], "joint_states.velocity"),
    (["HeadYaw"], [0.1], [], [1.0, 2.0], "joint_states.effort"),
    (["HeadYaw", "HeadYaw"], [0.1, 0.2], [], [], "joint_states.name"),
    (["HeadYaw"], [math.nan], [], [], "joint_states.position[0] (HeadYaw)"),
])
def test_malformed_joint_states(names, pos, vel, eff, field):
    with pytest.raises(InvalidInputError) as info:
        read_joint_state(names, pos, vel, eff, ALL_JOINT_NAMES)
    assert info.value.field == field
