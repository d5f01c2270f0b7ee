"""The nodes in the ROS graph: names, endpoints and the QoS of each."""
from __future__ import annotations

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

from helpers_node_ros import Probe, new_context, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

RELIABLE, BEST_EFFORT = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
VOLATILE, TRANSIENT_LOCAL = DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL

# (topic, node, "pub"/"sub", type, reliability[, durability: volatile unless given])
ENDPOINTS = [
    ("/joint_commands", "com_ik", "pub", "sensor_msgs/msg/JointState", RELIABLE),
    ("/com_ik/com", "com_ik", "pub", "geometry_msgs/msg/PointStamped", RELIABLE),
    ("/diagnostics", "com_ik", "pub", "diagnostic_msgs/msg/DiagnosticArray", RELIABLE),
    ("/com_ik/stance", "com_ik", "pub", "std_msgs/msg/String", RELIABLE, TRANSIENT_LOCAL),
    ("/com_ik/support", "com_ik", "sub", "std_msgs/msg/String", RELIABLE),
    ("/com_ik/other_ankle", "com_ik", "sub", "geometry_msgs/msg/PointStamped", RELIABLE),
    ("/com_ik/target_com", "com_ik", "sub", "geometry_msgs/msg/PointStamped", RELIABLE),
    ("/com_ik/body_orientation", "com_ik", "sub", "geometry_msgs/msg/QuaternionStamped", RELIABLE),
    ("/com_ik/ankle_distance", "com_ik", "sub", "std_msgs/msg/Float64", RELIABLE),
    ("/joint_states", "com_ik", "sub", "sensor_msgs/msg/JointState", BEST_EFFORT),
    ("/joint_states", "nao_sim", "pub", "sensor_msgs/msg/JointState", RELIABLE),
    ("/nao_sim/com", "nao_sim", "pub", "geometry_msgs/msg/PointStamped", RELIABLE),
    ("/diagnostics", "nao_sim", "pub", "diagnostic_msgs/msg/DiagnosticArray", RELIABLE),
    ("/nao_sim/cop", "nao_sim", "pub", "geometry_msgs/msg/PointStamped", RELIABLE),
    ("/joint_commands", "nao_sim", "sub", "sensor_msgs/msg/JointState", RELIABLE),
    # the stance com_ik accepted, by a remappable name (remapped as the launch file does)
    ("/com_ik/stance", "nao_sim", "sub", "std_msgs/msg/String", RELIABLE, TRANSIENT_LOCAL),
]


@pytest.fixture(scope="module")
def graph():
    context = new_context()
    executor = SingleThreadedExecutor(context=context)
    nodes = [ComIkNode(context=context), NaoSimDriver(context=context, cli_args=sim_follows())]
    for n in nodes:
        executor.add_node(n)
    probe = Probe(executor, context=context)
    assert probe.spin_until(lambda: probe.ik_status and probe.measured, 10.0)
    yield probe
    shutdown_nodes(probe, *nodes, context=context)


def test_node_names_in_the_graph(graph):
    names = set(graph.node.get_node_names_and_namespaces())
    assert {("com_ik", "/"), ("nao_sim", "/")} <= names


@pytest.mark.parametrize("topic, node, kind, type_name, reliability, durability",
                         [(*e, VOLATILE)[:6] for e in ENDPOINTS],
                         ids=[f"{e[1]}-{e[2]}-{e[0]}" for e in ENDPOINTS])
def test_endpoint_type_and_qos(graph, topic, node, kind, type_name, reliability, durability):
    query = graph.node.get_publishers_info_by_topic if kind == "pub" else \
        graph.node.get_subscriptions_info_by_topic
    mine = [e for e in query(topic) if e.node_name == node]
    assert len(mine) == 1, [(e.node_name, e.topic_type) for e in query(topic)]
    endpoint = mine[0]
    assert endpoint.topic_type == type_name
    qos = endpoint.qos_profile
    assert qos.reliability == reliability
    # commands volatile: a transient-local reader would refuse ros2 topic pub
    assert qos.durability == durability
    assert qos.history in (HistoryPolicy.KEEP_LAST, HistoryPolicy.UNKNOWN)  # rmw may not report it


def test_parameter_services_offered(graph):
    services = dict(graph.node.get_service_names_and_types_by_node("com_ik", "/"))
    for name in ("describe_parameters", "get_parameters", "list_parameters", "set_parameters"):
        assert f"/com_ik/{name}" in services
    assert services["/com_ik/enable"] == ["std_srvs/srv/SetBool"]
    sim_services = dict(graph.node.get_service_names_and_types_by_node("nao_sim", "/"))
    assert sim_services["/nao_sim/reset"] == ["std_srvs/srv/Trigger"]
