"""QoS profiles with rclpy's defaults, and their exact Cyclone DDS mapping."""

from __future__ import annotations

import pytest
from cyclonedds.core import Policy
from cyclonedds.util import duration

from nao_com_ik_ros.ros.dds import qos as q
from nao_com_ik_ros.ros.dds.clock import Duration
from nao_com_ik_ros.ros.dds.exceptions import InvalidQoSProfileException

INFINITE = duration(infinite=True)


def test_profile_defaults_like_rclpy():
    profile = q.QoSProfile(depth=7)
    assert profile.history == q.HistoryPolicy.KEEP_LAST and profile.depth == 7
    assert profile.reliability == q.ReliabilityPolicy.RELIABLE
    assert profile.durability == q.DurabilityPolicy.VOLATILE
    assert profile.liveliness == q.LivelinessPolicy.SYSTEM_DEFAULT
    with pytest.raises(InvalidQoSProfileException):
        q.QoSProfile()
    with pytest.raises(InvalidQoSProfileException):
        q.QoSProfile(history=q.HistoryPolicy.KEEP_LAST)
    assert q.QoSProfile(history=q.HistoryPolicy.KEEP_ALL).history == q.HistoryPolicy.KEEP_ALL
    assert q.QoSProfile(depth=1, reliability=2).reliability == q.ReliabilityPolicy.BEST_EFFORT


def test_enum_values_are_rmw_values():
    assert [int(v) for v in (q.ReliabilityPolicy.RELIABLE, q.ReliabilityPolicy.BEST_EFFORT)] == [1, 2]
    assert [int(v) for v in (q.DurabilityPolicy.TRANSIENT_LOCAL, q.DurabilityPolicy.VOLATILE)] == [1, 2]
    assert [int(v) for v in (q.HistoryPolicy.KEEP_LAST, q.HistoryPolicy.KEEP_ALL)] == [1, 2]


def test_sensor_data_profile():
    p = q.qos_profile_sensor_data
    assert (p.history, p.depth, p.reliability, p.durability) == (
        q.HistoryPolicy.KEEP_LAST, 5, q.ReliabilityPolicy.BEST_EFFORT, q.DurabilityPolicy.VOLATILE)
    assert q.QoSPresetProfiles.get_from_short_key("sensor_data") == p


def test_default_profile_maps_to_reliable_volatile_keep_last():
    cyclone = q.to_cyclone_qos(q.QoSProfile(depth=10), is_writer=True, user_data=b"typehash=X;")
    assert cyclone[Policy.Reliability] == Policy.Reliability.Reliable(max_blocking_time=INFINITE)
    assert cyclone[Policy.Durability] == Policy.Durability.Volatile
    assert cyclone[Policy.History] == Policy.History.KeepLast(depth=10)
    assert cyclone[Policy.DataRepresentation] == Policy.DataRepresentation(use_cdrv0_representation=True)
    assert cyclone[Policy.Userdata] == Policy.Userdata(data=b"typehash=X;")
    assert cyclone[Policy.Liveliness] is None   # SYSTEM_DEFAULT: Cyclone's automatic, infinite


def test_sensor_data_maps_to_best_effort_keep_last_5():
    cyclone = q.to_cyclone_qos(q.qos_profile_sensor_data, is_writer=False)
    assert cyclone[Policy.Reliability] == Policy.Reliability.BestEffort
    assert cyclone[Policy.History] == Policy.History.KeepLast(depth=5)
    assert cyclone[Policy.Durability] == Policy.Durability.Volatile


def test_transient_local_keep_all_and_durations():
    profile = q.QoSProfile(history=q.HistoryPolicy.KEEP_ALL,
                           durability=q.DurabilityPolicy.TRANSIENT_LOCAL,
                           deadline=Duration(seconds=0.5), lifespan=Duration(seconds=2),
                           liveliness=q.LivelinessPolicy.MANUAL_BY_TOPIC,
                           liveliness_lease_duration=Duration(seconds=3))
    cyclone = q.to_cyclone_qos(profile, is_writer=True)
    assert cyclone[Policy.History] == Policy.History.KeepAll
    assert cyclone[Policy.Durability] == Policy.Durability.TransientLocal
    assert cyclone[Policy.Deadline] == Policy.Deadline(deadline=500_000_000)
    assert cyclone[Policy.Lifespan] == Policy.Lifespan(lifespan=2_000_000_000)
    assert cyclone[Policy.Liveliness] == Policy.Liveliness.ManualByTopic(lease_duration=3_000_000_000)


def test_system_default_leaves_policies_to_cyclone():
    cyclone = q.to_cyclone_qos(q.qos_profile_system_default, is_writer=False)
    assert Policy.Reliability not in cyclone and Policy.Durability not in cyclone
    assert Policy.History not in cyclone


def test_best_available_picks_the_compatible_side():
    profile = q.QoSProfile(depth=3, reliability=q.ReliabilityPolicy.BEST_AVAILABLE,
                           durability=q.DurabilityPolicy.BEST_AVAILABLE)
    reader = q.to_cyclone_qos(profile, is_writer=False)
    writer = q.to_cyclone_qos(profile, is_writer=True)
    assert reader[Policy.Reliability] == Policy.Reliability.BestEffort
    assert reader[Policy.Durability] == Policy.Durability.Volatile
    assert writer[Policy.Reliability] == Policy.Reliability.Reliable(max_blocking_time=INFINITE)
    assert writer[Policy.Durability] == Policy.Durability.TransientLocal


def test_int_depth_accepted_like_rclpy():
    assert q.as_qos_profile(4) == q.QoSProfile(depth=4)
    with pytest.raises(TypeError):
        q.as_qos_profile("10")
