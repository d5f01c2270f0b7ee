"""Parameters like any ROS 2 node: descriptors, and changes through the parameter services.

com_ik and nao_sim run in one executor with a client node that talks to them through
rclpy's AsyncParameterClient, the same services ``ros2 param`` uses.
"""
from __future__ import annotations

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from helpers_node_ros import Probe, new_context, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver
from nao_com_ik_ros.nodes.com_ik_controller import ComIkSettings
from nao_com_ik_ros.nodes.parameter_spec import parameter_specs
from nao_com_ik_ros.nodes.simulated_nao import SimSettings

OK, WARN, ERROR = 0, 1, 2
RUNTIME_COM_IK = {"tolerance", "max_passes_per_tick", "time_budget_per_tick", "feedback", "status_rate",
                  "feet", "other_foot_yaw", "min_support_margin", "min_ankle_distance",
                  "max_ankle_distance", "quaternion_tolerance",
                  "motion", "zmp_margin", "velocity_fraction", "max_com_speed", "com_path_bounds"}
#: the start-up command: read-only, the command topics change the command in force
INITIAL_COM_IK = {"initial_ankle_distance", "initial_body_roll", "initial_body_pitch", "initial_body_yaw",
                  "initial_target_com_x", "initial_target_com_y", "initial_target_com_z",
                  "initial_support"}


class Graph:
    def __init__(self):
        self.context = new_context()
        self.executor = SingleThreadedExecutor(context=self.context)
        self.ik = ComIkNode(context=self.context)
        self.sim = NaoSimDriver(context=self.context, cli_args=sim_follows())
        self.executor.add_node(self.ik)
        self.executor.add_node(self.sim)
        self.probe = Probe(self.executor, context=self.context)
        self.clients = {name: AsyncParameterClient(self.probe.node, name) for name in ("com_ik", "nao_sim")}

    def call(self, future, timeout=5.0):
        assert self.probe.spin_until(future.done, timeout), "no answer from the parameter service"
        return future.result()

    def set(self, node, name, value):
        return self.call(self.clients[node].set_parameters([Parameter(name, value=value)])).results[0]

    def close(self):
        shutdown_nodes(self.probe, self.ik, self.sim, context=self.context)


@pytest.fixture(scope="module")
def graph():
    g = Graph()
    for client in g.clients.values():
        assert g.probe.spin_until(client.services_are_ready, 10.0)
    assert g.probe.spin_until(lambda: g.probe.ik_status and g.probe.measured, 10.0)
    g.probe.enable()
    yield g
    g.close()


@pytest.mark.parametrize("settings_class, node", [(ComIkSettings, "com_ik"), (SimSettings, "nao_sim")])
def test_every_parameter_is_listed_and_described(graph, settings_class, node):
    client = graph.clients[node]
    names = set(graph.call(client.list_parameters()).result.names)
    specs = {name: (default, spec) for name, default, spec in parameter_specs(settings_class)}
    assert set(specs) <= names and "use_sim_time" in names
    described = graph.call(client.describe_parameters(sorted(specs))).descriptors
    for d in described:
        default, spec = specs[d.name]
        assert d.description == spec.description and d.description
        assert d.read_only == spec.read_only
        expected_type = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
                         float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
        assert d.type == expected_type[type(default)]
        if isinstance(default, float) and spec.minimum is not None:
            assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == \
                (spec.minimum, spec.maximum)
        if type(default) is int and spec.minimum is not None:
            assert d.integer_range[0].from_value == spec.minimum
    values = graph.call(client.get_parameters(sorted(specs))).values
    assert [v.type for v in values] == [d.type for d in described]


def test_read_only_exactly_where_a_change_needs_a_restart(graph):
    read_only = {name for name, _, spec in parameter_specs(ComIkSettings) if spec.read_only}
    assert RUNTIME_COM_IK.isdisjoint(read_only) and {"model", "rate", "autostart"} | INITIAL_COM_IK <= read_only
    assert RUNTIME_COM_IK | INITIAL_COM_IK | read_only == {n for n, _, _ in parameter_specs(ComIkSettings)}
    assert {name for name, _, spec in parameter_specs(SimSettings) if not spec.read_only} >= \
        {"time_constant", "status_rate"}
    result = graph.set("com_ik", "model", "v40")
    assert not result.successful and "read-only" in result.reason
    assert graph.ik.settings.model == "v50"


@pytest.mark.parametrize("node, name, value, words", [
    ("com_ik", "tolerance", -1.0, "tolerance"),              # outside the descriptor's range
    ("com_ik", "tolerance", 1, "type"),                      # integer for a double
    ("com_ik", "max_passes_per_tick", 0, "max_passes_per_tick"),
    ("com_ik", "initial_ankle_distance", 0.12, "read-only"),  # the start-up command
    ("com_ik", "initial_target_com_y", -0.06, "read-only"),
    ("com_ik", "min_ankle_distance", 0.5, "min_ankle_distance"),  # above max_ankle_distance
    ("com_ik", "other_foot_yaw", 0.9, "other_foot_yaw"),     # toes in: the soles would overlap
    ("nao_sim", "time_constant", -0.1, "time_constant"),
])
def test_invalid_values_refused_with_the_reason_old_value_kept(graph, node, name, value, words):
    target = graph.ik if node == "com_ik" else graph.sim
    before = getattr(target.settings, name)
    result = graph.set(node, name, value)
    assert not result.successful and words in result.reason, result.reason
    assert getattr(target.settings, name) == before
    assert target.get_parameter(name).value == before


def test_runtime_changes_take_effect_at_the_next_tick(graph):
    p = graph.probe
    assert graph.set("com_ik", "tolerance", 0.0003).successful
    assert p.spin_until(lambda: p.ik_status[-1].values.get("tolerance_mm") == "0.3000", 3.0)
    assert graph.ik.get_parameter("tolerance").value == 0.0003

    assert graph.set("com_ik", "other_foot_yaw", 0.05).successful  # the stance in force changes
    assert p.spin_until(lambda: p.stances and p.stances[-1]["other_foot_yaw"] == 0.05, 3.0), p.stances[-1:]
    assert p.spin_until(lambda: p.ik_status[-1].values["status"] == "converged", 3.0)
    assert graph.set("com_ik", "other_foot_yaw", 0.0).successful

    # the simulation's pace: simulated seconds per wall-clock second
    import time

    def pace() -> float:
        p.spin(0.2)
        started, sim_started = time.monotonic(), graph.sim.sim_time
        p.spin(1.0)
        return (graph.sim.sim_time - sim_started) / (time.monotonic() - started)

    real_time = pace()
    assert graph.set("nao_sim", "real_time_factor", 2.0).successful
    doubled = pace()
    assert graph.set("nao_sim", "real_time_factor", 1.0).successful
    # relative to the pace at 1.0 measured the same way (a loaded machine slows both)
    assert doubled > 1.3 * real_time, (real_time, doubled)
    assert graph.set("nao_sim", "time_constant", 0.05).successful
    assert graph.sim.sim.servos.time_constant == 0.05
    assert graph.set("com_ik", "status_rate", 20.0).successful and graph.ik.settings.status_rate == 20.0
    assert graph.set("com_ik", "feedback", False).successful
    assert p.spin_until(lambda: "tracking_error_rad" not in p.ik_status[-1].values, 3.0)
