"""Graph presence as real ROS 2 tools see it, read back with plain cyclonedds entities.

``ros_discovery_info`` contents, endpoint USER_DATA type hashes, participant user data,
and a node in another process talking to this one over the loopback config.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from nao_com_ik_ros.ros import dds
from nao_com_ik_ros.ros.dds import msg_types as m
from nao_com_ik_ros.ros.dds.entities import delete_entity
from nao_com_ik_ros.ros.type_hash import type_hash_from_user_data

from ros_testing import DOMAIN_IDS, JAZZY_TYPE_HASHES, LOOPBACK_CONFIG, ROOT, dds_context, spin_until

QOS = dds.QoSProfile(depth=10)
RELIABLE = Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1))


def discovery_reader(participant: DomainParticipant) -> DataReader:
    """A reader like rmw's own: reliable, transient local, keep last 1 (per writer)."""
    topic = Topic(participant, "ros_discovery_info", m.ParticipantEntitiesInfo)
    return DataReader(participant, topic, qos=Qos(RELIABLE, Policy.Durability.TransientLocal,
                                                  Policy.History.KeepLast(1)))


def latest_info_for(reader: DataReader, participant_guid, timeout_sec: float = 3.0,
                    predicate=lambda info: True):
    """The newest ParticipantEntitiesInfo of ``participant_guid`` that satisfies ``predicate``."""
    deadline = time.monotonic() + timeout_sec
    latest = None
    while time.monotonic() < deadline:
        for sample in reader.take(N=50):
            if getattr(sample, "gid", None) is not None and bytes(sample.gid.data) == participant_guid.bytes:
                latest = sample
        if latest is not None and predicate(latest):
            return latest
        time.sleep(0.01)
    return latest


def nodes_of(info) -> dict:
    return {(n.node_namespace, n.node_name): n for n in info.node_entities_info_seq}


def gids(seq) -> set:
    return {bytes(g.data) for g in seq}


def test_ros_discovery_info_lists_nodes_and_endpoint_guids():
    with dds_context("discovery") as context:
        sim = dds.Node("nao_sim", context=context)
        ik = dds.Node("com_ik", namespace="/robot", context=context)
        states = sim.create_publisher(m.JointState, "joint_states", QOS)
        commands = sim.create_subscription(m.JointState, "joint_commands", lambda _: None, QOS)
        target = ik.create_subscription(m.PointStamped, "~/target_com", lambda _: None, QOS)
        status = ik.create_publisher(m.DiagnosticArray, "~/status", QOS)

        observer = DomainParticipant(DOMAIN_IDS["discovery"])
        try:
            reader = discovery_reader(observer)
            ours = context.participant().guid
            info = latest_info_for(reader, ours, predicate=lambda i: len(i.node_entities_info_seq) == 2)
            assert info is not None, "no ros_discovery_info from our participant"
            nodes = nodes_of(info)
            assert set(nodes) == {("/", "nao_sim"), ("/robot", "com_ik")}
            assert gids(nodes[("/", "nao_sim")].writer_gid_seq) == {states.guid.bytes}
            assert gids(nodes[("/", "nao_sim")].reader_gid_seq) == {commands.guid.bytes}
            assert gids(nodes[("/robot", "com_ik")].writer_gid_seq) == {status.guid.bytes}
            assert gids(nodes[("/robot", "com_ik")].reader_gid_seq) == {target.guid.bytes}
            # Endpoint GUIDs share the participant's GUID prefix (first 12 bytes).
            assert states.guid.bytes[:12] == ours.bytes[:12]

            # The writer has rmw's QoS and announces the ParticipantEntitiesInfo type hash.
            writer_qos = context.graph_presence.writer.get_qos()
            assert writer_qos[Policy.Durability] == Policy.Durability.TransientLocal
            assert writer_qos[Policy.History] == Policy.History.KeepLast(depth=1)
            assert isinstance(writer_qos[Policy.Reliability], Policy.Reliability.Reliable)
            assert type_hash_from_user_data(writer_qos[Policy.Userdata].data) == \
                JAZZY_TYPE_HASHES[m.ParticipantEntitiesInfo]

            # Changes are republished: a node leaves, an endpoint goes.
            sim.destroy_node()
            ik.destroy_publisher(status)
            info = latest_info_for(reader, ours, predicate=lambda i: len(i.node_entities_info_seq) == 1
                                   and not i.node_entities_info_seq[0].writer_gid_seq)
            assert set(nodes_of(info)) == {("/robot", "com_ik")}
            assert gids(nodes_of(info)[("/robot", "com_ik")].writer_gid_seq) == set()
        finally:
            delete_entity(observer)


def test_endpoints_carry_the_jazzy_type_hash_in_user_data():
    with dds_context("type_hash_user_data") as context:
        node = dds.Node("hashes", context=context)
        for msg_type in (m.JointState, m.PointStamped, m.QuaternionStamped, m.Float64, m.DiagnosticArray):
            node.create_publisher(msg_type, f"pub_{msg_type.__name__}", QOS)
            node.create_subscription(msg_type, f"sub_{msg_type.__name__}", lambda _: None, QOS)

        observer = DomainParticipant(DOMAIN_IDS["type_hash_user_data"])
        try:
            for msg_type in (m.JointState, m.PointStamped, m.QuaternionStamped, m.Float64, m.DiagnosticArray):
                # A remote reader sees our writer's USER_DATA, a remote writer our reader's.
                reader = DataReader(observer, Topic(observer, f"rt/pub_{msg_type.__name__}", msg_type),
                                    qos=Qos(RELIABLE))
                writer = DataWriter(observer, Topic(observer, f"rt/sub_{msg_type.__name__}", msg_type),
                                    qos=Qos(RELIABLE))
                deadline = time.monotonic() + 3.0
                while time.monotonic() < deadline and not (
                        reader.get_matched_publications() and writer.get_matched_subscriptions()):
                    time.sleep(0.01)
                publication = reader.get_matched_publication_data(reader.get_matched_publications()[0])
                subscription = writer.get_matched_subscription_data(writer.get_matched_subscriptions()[0])
                expected = JAZZY_TYPE_HASHES[msg_type]
                for endpoint, kind in ((publication, "writer"), (subscription, "reader")):
                    assert endpoint.type_name == msg_type.__idl_typename__, kind
                    user_data = endpoint.qos[Policy.Userdata].data
                    assert user_data == f"typehash={expected};".encode(), (msg_type.__name__, kind)
                    assert endpoint.qos[Policy.DataRepresentation] == Policy.DataRepresentation(
                        use_cdrv0_representation=True)
        finally:
            delete_entity(observer)


def test_participant_user_data_names_the_enclave():
    with dds_context("participant_user_data") as context:
        dds.Node("n", context=context)
        qos = context.participant().get_qos()
        assert qos[Policy.Userdata] == Policy.Userdata(data=b"enclave=/;")


NODE_PROCESS = textwrap.dedent("""
    import sys
    from nao_com_ik_ros.ros import dds as rclpy
    from nao_com_ik_ros.ros.dds.msg_types import Float64

    rclpy.init(args=sys.argv)
    node = rclpy.Node("talker")
    counter = [0]
    publisher = node.create_publisher(Float64, "~/value", rclpy.QoSProfile(depth=10))
    replies = []
    node.create_subscription(Float64, "echo", lambda msg: replies.append(msg.data), 10)

    def tick():
        counter[0] += 1
        publisher.publish(Float64(data=float(counter[0])))
        if replies:
            node.get_logger().info(f"heard {replies[-1]}", once=True)

    node.create_timer(0.02, tick)
    print("ready", flush=True)
    try:
        rclpy.spin(node)   # returns, or raises one of these, depending on when the signal lands
    except (KeyboardInterrupt, rclpy.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print("stopped cleanly", flush=True)
""")


def test_node_in_another_process_over_loopback():
    domain = DOMAIN_IDS["two_process"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), CYCLONEDDS_URI=LOOPBACK_CONFIG.as_uri(),
               NAO_COM_IK_BACKEND="dds",
               PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    process = subprocess.Popen(
        [sys.executable, "-c", NODE_PROCESS, "--ros-args", "-r", "__ns:=/remote"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "ready"
        with dds_context("two_process") as context:
            node = dds.Node("listener", context=context)
            values: list = []
            node.create_subscription(m.Float64, "/remote/talker/value", lambda msg: values.append(msg.data), QOS)
            echo = node.create_publisher(m.Float64, "/remote/echo", QOS)
            executor = dds.SingleThreadedExecutor(context=context)
            executor.add_node(node)
            assert spin_until(executor, lambda: len(values) >= 5, timeout_sec=5.0)
            assert values == sorted(values)   # reliable, in order
            observer = DomainParticipant(domain)
            try:
                reader = discovery_reader(observer)
                deadline = time.monotonic() + 3.0
                remote_nodes: set = set()
                while time.monotonic() < deadline and ("/remote", "talker") not in remote_nodes:
                    for info in reader.take(N=20):
                        remote_nodes |= set(nodes_of(info))
                    time.sleep(0.01)
                assert ("/remote", "talker") in remote_nodes
            finally:
                delete_entity(observer)
            assert spin_until(executor, lambda: echo.get_subscription_count() == 1, timeout_sec=3.0)
            echo.publish(m.Float64(data=42.0))
            executor.spin_once(timeout_sec=0.1)
        time.sleep(0.2)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=10)
        assert process.returncode == 0, err
        assert "stopped cleanly" in out
        assert "heard 42.0" in err
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()


def test_sigterm_stops_a_spinning_node_cleanly():
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_IDS["signal_shutdown"]),
               CYCLONEDDS_URI=LOOPBACK_CONFIG.as_uri(), NAO_COM_IK_BACKEND="dds",
               PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
    process = subprocess.Popen([sys.executable, "-c", NODE_PROCESS], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().strip() == "ready"
        time.sleep(0.1)   # inside spin, with timer callbacks publishing
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=10)
        assert process.returncode == 0, err
        assert "stopped cleanly" in out
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
