"""The DDS backend's Node / executor on real Cyclone DDS (each test on its own domain)."""

from __future__ import annotations

import textwrap
import threading
import time

import pytest

from nao_com_ik_ros.ros import dds
from nao_com_ik_ros.ros.dds import msg_types as m
from nao_com_ik_ros.ros.dds.exceptions import (
    InvalidParameterTypeException, ParameterAlreadyDeclaredException, ParameterNotDeclaredException,
    ParameterUninitializedException,
)

from ros_testing import DOMAIN_IDS, dds_context, spin_for, spin_until

QOS = dds.QoSProfile(depth=10)


class Recorder:
    """Collects messages and the thread each callback ran on."""

    def __init__(self) -> None:
        self.messages: list = []
        self.threads: set = set()

    def __call__(self, msg) -> None:
        self.messages.append(msg)
        self.threads.add(threading.get_ident())


def test_round_trip_between_two_nodes_in_one_executor():
    with dds_context("round_trip") as context:
        talker = dds.Node("talker", context=context)
        listener = dds.Node("listener", context=context)
        received = Recorder()
        listener.create_subscription(m.JointState, "joint_states", received, QOS)
        publisher = talker.create_publisher(m.JointState, "/joint_states", QOS)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(talker)
        executor.add_node(listener)
        sent = m.JointState(header=m.Header(stamp=m.Time(sec=3, nanosec=4), frame_id="f"),
                            name=["a", "b"], position=[0.5, -0.25], velocity=[1.0, 2.0], effort=[])
        for _ in range(5):
            publisher.publish(sent)
        assert spin_until(executor, lambda: len(received.messages) == 5)
        assert received.messages[0] == sent
        assert received.threads == {threading.get_ident()}   # callbacks on the spinning thread
        assert not hasattr(received.messages[0], "sample_info")
        assert publisher.get_subscription_count() == 1
        assert sorted(executor.get_nodes(), key=id) == sorted([talker, listener], key=id)


def test_sensor_data_qos_round_trip():
    with dds_context("sensor_qos") as context:
        node = dds.Node("sensor", context=context)
        received = Recorder()
        node.create_subscription(m.Float64, "imu", received, dds.qos_profile_sensor_data)
        publisher = node.create_publisher(m.Float64, "imu", dds.qos_profile_sensor_data)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        for i in range(3):
            publisher.publish(m.Float64(data=float(i)))
        assert spin_until(executor, lambda: len(received.messages) == 3)
        assert [msg.data for msg in received.messages] == [0.0, 1.0, 2.0]


def test_reliable_subscription_refuses_best_effort_publisher():
    with dds_context("qos_mismatch") as context:
        node = dds.Node("qos", context=context)
        reliable_received = Recorder()
        best_effort_received = Recorder()
        reliable_sub = node.create_subscription(m.Float64, "a", reliable_received, QOS)
        node.create_subscription(m.Float64, "b", best_effort_received, dds.qos_profile_sensor_data)
        best_effort_pub = node.create_publisher(m.Float64, "a", dds.qos_profile_sensor_data)
        reliable_pub = node.create_publisher(m.Float64, "b", QOS)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        best_effort_pub.publish(m.Float64(data=1.0))
        reliable_pub.publish(m.Float64(data=2.0))
        assert spin_until(executor, lambda: len(best_effort_received.messages) == 1)
        spin_for(executor, 0.1)
        assert reliable_received.messages == []           # incompatible QoS: never matched
        assert reliable_sub.get_publisher_count() == 0
        assert best_effort_pub.get_subscription_count() == 0


def test_timers_fire_at_their_period():
    with dds_context("timers") as context:
        node = dds.Node("clock", context=context)
        fast_calls: list = []
        slow_calls: list = []
        node.create_timer(0.02, lambda: fast_calls.append(time.monotonic()))
        node.create_timer(0.1, lambda: slow_calls.append(time.monotonic()))
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        start = time.monotonic()
        spin_for(executor, 0.5)
        assert 20 <= len(fast_calls) <= 26   # 25 periods in 0.5 s; a loaded CI may lose one or two
        assert 4 <= len(slow_calls) <= 5
        assert fast_calls[0] - start == pytest.approx(0.02, abs=0.015)
        gaps = [b - a for a, b in zip(fast_calls, fast_calls[1:])]
        assert sum(gaps) / len(gaps) == pytest.approx(0.02, rel=0.15)


def test_timer_cancel_reset_and_destroy():
    with dds_context("timer_cancel") as context:
        node = dds.Node("t", context=context)
        calls: list = []
        timer = node.create_timer(0.01, lambda: calls.append(1))
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        timer.cancel()
        assert timer.is_canceled()
        spin_for(executor, 0.05)
        assert calls == []
        timer.reset()
        assert spin_until(executor, lambda: len(calls) >= 2, timeout_sec=1.0)
        assert node.destroy_timer(timer) and not node.destroy_timer(timer)
        count = len(calls)
        spin_for(executor, 0.05)
        assert len(calls) == count
        assert timer.timer_period_ns == 10_000_000


def test_spin_once_waits_for_its_timeout_without_work():
    with dds_context("spin_once_timeout") as context:
        node = dds.Node("idle", context=context)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        start = time.monotonic()
        executor.spin_once(timeout_sec=0.15)
        assert 0.14 <= time.monotonic() - start < 0.5
        start = time.monotonic()
        executor.spin_once(timeout_sec=0)
        assert time.monotonic() - start < 0.05


def test_data_wakes_an_executor_spinning_in_another_thread():
    with dds_context("executor_wake") as context:
        node = dds.Node("woken", context=context)
        received = Recorder()
        node.create_subscription(m.Float64, "x", received, QOS)
        publisher = node.create_publisher(m.Float64, "x", QOS)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        time.sleep(0.05)
        sent_at = time.monotonic()
        publisher.publish(m.Float64(data=7.0))
        deadline = time.monotonic() + 2.0
        while not received.messages and time.monotonic() < deadline:
            time.sleep(0.001)
        latency = time.monotonic() - sent_at
        executor.shutdown()
        spinner.join(timeout=2.0)
        assert not spinner.is_alive()
        assert [msg.data for msg in received.messages] == [7.0]
        assert received.threads == {spinner.ident}
        assert latency < 0.2   # woken by the listener, not by a poll


def test_transient_local_late_subscriber_gets_last_message():
    with dds_context("transient_local") as context:
        latched = dds.QoSProfile(depth=1, durability=dds.DurabilityPolicy.TRANSIENT_LOCAL)
        node = dds.Node("latch", context=context)
        publisher = node.create_publisher(m.Float64, "config", latched)
        publisher.publish(m.Float64(data=1.0))
        publisher.publish(m.Float64(data=2.0))
        received = Recorder()
        node.create_subscription(m.Float64, "config", received, latched)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        assert spin_until(executor, lambda: received.messages, timeout_sec=2.0)
        spin_for(executor, 0.05)
        assert [msg.data for msg in received.messages] == [2.0]


def test_parameters_from_yaml_wildcard_and_node_keys(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            rate: 100.0
            model_version: V40
        com_ik:
          ros__parameters:
            rate: 50
            tolerance: 0.0005
            default_orientation_rpy: [0, 0, 0.1]
        /robot/nao_sim:
          ros__parameters:
            rate: 25.0
        """))
    with dds_context("yaml_params", ["prog", "--ros-args", "--params-file", str(params)]) as context:
        ik = dds.Node("com_ik", context=context)
        assert ik.declare_parameter("rate", 100.0).value == 50.0        # int override of a float
        assert isinstance(ik.get_parameter("rate").value, float)
        assert ik.declare_parameter("model_version", "V50").value == "V40"  # from /**
        assert ik.declare_parameter("tolerance", 1e-3).value == pytest.approx(5e-4)
        assert ik.declare_parameter("default_orientation_rpy", [0.0, 0.0, 0.0]).value == [0.0, 0.0, 0.1]
        assert ik.declare_parameter("not_in_file", 7).value == 7
        sim = dds.Node("nao_sim", namespace="robot", context=context)
        assert sim.declare_parameter("rate", 50.0).value == 25.0
        other = dds.Node("nao_sim", context=context)                     # /nao_sim: only /**
        assert other.declare_parameter("rate", 50.0).value == 100.0
        # Node-local --params-file / -p win over the global ones.
        local = dds.Node("com_ik", context=context, cli_args=["--ros-args", "-p", "rate:=10.0"])
        assert local.declare_parameter("rate", 1.0).value == 10.0


def test_parameters_from_ros_args_p():
    args = ["prog", "--ros-args", "-p", "rate:=50", "-p", "feedback:=false", "-p", "name:=nao",
            "-p", "gains:=[1, 2.5]", "-p", "count:=3"]
    with dds_context("cli_params", args) as context:
        node = dds.Node("n", context=context)
        assert node.declare_parameter("rate", 100.0).value == 50.0
        assert node.declare_parameter("feedback", True).value is False
        assert node.declare_parameter("name", "x").value == "nao"
        assert node.declare_parameter("gains", [0.0]).value == [1.0, 2.5]
        with pytest.raises(InvalidParameterTypeException):
            node.declare_parameter("count", "three")
        with pytest.raises(ParameterAlreadyDeclaredException):
            node.declare_parameter("rate", 1.0)
        with pytest.raises(ParameterNotDeclaredException):
            node.get_parameter("undeclared")
        assert node.get_parameter("use_sim_time").value is False
        declared = node.declare_parameters("limits", [("low", -1.0), ("high", 1.0)])
        assert [p.name for p in declared] == ["limits.low", "limits.high"]
        assert set(node.get_parameters_by_prefix("limits")) == {"low", "high"}
        assert node.has_parameter("limits.low") and not node.has_parameter("limits")
        typed = node.declare_parameter("required", dds.Parameter.Type.DOUBLE)
        assert typed.type_ == dds.Parameter.Type.DOUBLE
        with pytest.raises(ParameterUninitializedException):
            node.get_parameter("required")


def test_set_parameters_keeps_types_and_runs_callbacks():
    with dds_context("set_parameters") as context:
        node = dds.Node("p", context=context, parameter_overrides=[dds.Parameter("gain", value=3.0)])
        assert node.declare_parameter("gain", 1.0).value == 3.0       # constructor overrides
        seen: list = []

        def validate(parameters):
            seen.extend(p.name for p in parameters)
            bad = [p for p in parameters if p.name == "gain" and p.value < 0]
            return dds.SetParametersResult(successful=not bad, reason="gain must be >= 0" if bad else "")

        node.add_on_set_parameters_callback(validate)
        assert node.set_parameters([dds.Parameter("gain", value=2)])[0].successful   # int -> float
        assert node.get_parameter("gain").value == 2.0
        refused = node.set_parameters([dds.Parameter("gain", value=-1.0)])[0]
        assert not refused.successful and "gain" in refused.reason
        wrong_type = node.set_parameters([dds.Parameter("gain", value="high")])[0]
        assert not wrong_type.successful and "type" in wrong_type.reason
        assert node.get_parameter("gain").value == 2.0
        with pytest.raises(ParameterNotDeclaredException):
            node.set_parameters([dds.Parameter("nope", value=1)])
        ro = node.declare_parameter("fixed", 1, dds.ParameterDescriptor(read_only=True))
        assert ro.value == 1 and not node.set_parameters([dds.Parameter("fixed", value=2)])[0].successful
        assert "gain" in seen


def test_namespace_remap_and_private_names():
    with dds_context("namespace_remap", ["--ros-args", "-r", "__ns:=/robot"]) as context:
        node = dds.Node("com_ik", context=context)
        assert node.get_namespace() == "/robot"
        assert node.get_fully_qualified_name() == "/robot/com_ik"
        absolute = node.create_publisher(m.Float64, "/joint_commands", QOS)
        relative = node.create_publisher(m.Float64, "joint_commands", QOS)
        private = node.create_publisher(m.PointStamped, "~/com", QOS)
        assert absolute.topic_name == "/joint_commands"
        assert relative.topic_name == "/robot/joint_commands"
        assert private.topic_name == "/robot/com_ik/com"
        assert node.get_logger().name == "robot.com_ik"


def test_node_name_remap():
    with dds_context("node_remap", ["--ros-args", "-r", "__node:=ik_left"]) as context:
        node = dds.Node("com_ik", namespace="/legs", context=context)
        assert node.get_name() == "ik_left"
        assert node.get_fully_qualified_name() == "/legs/ik_left"
        assert node.create_subscription(m.Float64, "~/ankle_distance", lambda _: None,
                                        QOS).topic_name == "/legs/ik_left/ankle_distance"
        # A node-local rule wins over the global one.
        local = dds.Node("com_ik", context=context, cli_args=["--ros-args", "-r", "__node:=ik_right"])
        assert local.get_name() == "ik_right"


def test_topic_remaps_reach_the_remapped_dds_topic():
    args = ["--ros-args", "-r", "joint_states:=/measured/joint_states", "-r", "~/com:=com_estimate",
            "-r", "nao_sim:joint_commands:=/sim/commands"]
    with dds_context("topic_remap", args) as context:
        sim = dds.Node("nao_sim", context=context)
        ik = dds.Node("com_ik", context=context)
        states = sim.create_publisher(m.JointState, "joint_states", QOS)
        com = sim.create_publisher(m.PointStamped, "~/com", QOS)
        sim_commands = sim.create_subscription(m.JointState, "joint_commands", lambda _: None, QOS)
        ik_commands = ik.create_publisher(m.JointState, "joint_commands", QOS)
        assert states.topic_name == "/measured/joint_states"
        assert com.topic_name == "/com_estimate"
        assert sim_commands.topic_name == "/sim/commands"       # node-targeted rule
        assert ik_commands.topic_name == "/joint_commands"      # ... not for com_ik
        # A plain subscription on the remapped name hears the remapped publisher.
        received = Recorder()
        ik.create_subscription(m.JointState, "/measured/joint_states", received, QOS)
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(sim)
        executor.add_node(ik)
        states.publish(m.JointState(name=["x"], position=[1.0]))
        assert spin_until(executor, lambda: received.messages)
        assert ik.resolve_topic_name("joint_states") == "/measured/joint_states"
        assert ik.resolve_topic_name("joint_states", only_expand=True) == "/joint_states"


def test_destroyed_entities_and_nodes():
    with dds_context("destroy") as context:
        node = dds.Node("d", context=context)
        publisher = node.create_publisher(m.Float64, "x", QOS)
        subscription = node.create_subscription(m.Float64, "x", lambda _: None, QOS)
        assert node.destroy_publisher(publisher) and not node.destroy_publisher(publisher)
        with pytest.raises(RuntimeError, match="destroyed"):
            publisher.publish(m.Float64())
        assert node.destroy_subscription(subscription)
        assert list(node.publishers) == [] and list(node.subscriptions) == []
        with pytest.raises(TypeError):
            node.create_publisher(int, "x", QOS)
        other = node.create_publisher(m.Float64, "y", QOS)
        with pytest.raises(TypeError):
            other.publish(m.JointState())
        node.destroy_node()
        node.destroy_node()   # twice is fine
        with pytest.raises(RuntimeError):
            node.create_publisher(m.Float64, "z", QOS)


def test_publish_serialized_bytes():
    with dds_context("publish_bytes") as context:
        node = dds.Node("raw", context=context)
        received = Recorder()
        node.create_subscription(m.Float64, "x", received, QOS)
        node.create_publisher(m.Float64, "x", QOS).publish(m.Float64(data=4.5).serialize())
        executor = dds.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        assert spin_until(executor, lambda: received.messages)
        assert received.messages[0].data == 4.5


def test_default_context_init_spin_and_shutdown():
    dds.init(args=["prog"], domain_id=DOMAIN_IDS["default_context"])
    try:
        assert dds.ok()
        with pytest.raises(RuntimeError):
            dds.init(args=["prog"])
        node = dds.Node("main")
        ticks: list = []

        def tick() -> None:
            ticks.append(node.get_clock().now())
            if len(ticks) == 3:
                dds.shutdown()   # from a callback: spin returns when it comes back

        node.create_timer(0.01, tick)
        dds.spin(node)
        assert len(ticks) == 3 and not dds.ok()
        stamp = ticks[0].to_msg()
        assert abs(stamp.sec + stamp.nanosec * 1e-9 - time.time()) < 5.0
        node.destroy_node()    # after shutdown: still fine, as node mains do in `finally`
        dds.try_shutdown()     # ... and so is this
        # A fresh init after shutdown works (a new default context), as in rclpy.
        dds.init(args=[], domain_id=DOMAIN_IDS["default_context"])
        again = dds.Node("again")
        stopper = threading.Timer(0.1, dds.shutdown)
        stopper.start()
        with pytest.raises(dds.ExternalShutdownException):
            dds.spin(again)    # shut down from elsewhere while waiting
        stopper.join()
        with pytest.raises(dds.NotInitializedException):
            dds.Node("late")
    finally:
        dds.try_shutdown()


def test_logger_filters(capsys):
    with dds_context("logging") as context:
        logger = dds.Node("talk", namespace="/ns", context=context).get_logger()
        for _ in range(3):
            logger.info("every time")
            logger.warning("just once", once=True)
            logger.error("not the first", skip_first=True)
            logger.warn("throttled", throttle_duration_sec=10.0)
        logger.debug("hidden at INFO")
        lines = capsys.readouterr().err.splitlines()
        assert sum("every time" in line for line in lines) == 3
        assert sum("just once" in line for line in lines) == 1
        assert sum("not the first" in line for line in lines) == 2
        assert sum("throttled" in line for line in lines) == 1
        assert not any("hidden" in line for line in lines)
        first = next(line for line in lines if "just once" in line)
        assert first.startswith("[WARN] [") and first.endswith("] [ns.talk]: just once")
        logger.set_level(dds.LoggingSeverity.DEBUG)
        assert logger.debug("now shown")
        assert "now shown" in capsys.readouterr().err
