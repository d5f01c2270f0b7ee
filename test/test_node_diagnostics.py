"""/diagnostics and the explicit start, on rclpy: both nodes' statuses at their rates (a change
of level at once, no message per partly-ignored command), and nothing commanded before
com_ik's ~/enable."""
from __future__ import annotations

import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from helpers_node_ros import Probe, new_context, shutdown_nodes, sim_follows
from nao_com_ik_ros.com_ik_node import ComIkNode
from nao_com_ik_ros.nao_sim_driver import NaoSimDriver

OK, WARN, ERROR = 0, 1, 2


def test_nothing_before_enable_then_diagnostics_at_their_rates():
    context = new_context()
    executor = SingleThreadedExecutor(context=context)
    ik = ComIkNode(context=context)  # status_rate 10 Hz
    sim = NaoSimDriver(context=context, cli_args=sim_follows(),
                       parameter_overrides=[Parameter("physics", value=False)])  # status_rate 1 Hz
    for n in (ik, sim):
        executor.add_node(n)
    p = Probe(executor, context=context)
    try:
        assert p.spin_until(lambda: p.measured and p.ik_status, 10.0)
        p.spin(1.5)
        # disabled: joint_commands, ~/com and ~/stance silent; the status says why
        assert not p.commands and not p.ik_com and not p.stances
        st = p.ik_status[-1]
        assert st.level == OK and st.message.startswith("disabled") and "/com_ik/enable" in st.message
        assert st.name == "com_ik: solver" and st.hardware_id == "nao_v50"
        assert p.sim_status[-1].name == "nao_sim: servos" and p.sim_status[-1].hardware_id == "nao_v50"

        assert p.enable().startswith("enabled: commanding from the measured posture's COM")
        assert p.spin_until(lambda: p.commands and p.stances and p.ik_com, 3.0)
        assert p.enable() == "already enabled"

        # the rates: com_ik 10 Hz, nao_sim 1 Hz (steady timers; level changes come on top)
        p.diagnostics_times.clear()
        p.spin(3.0)
        ik_count, sim_count = len(p.diagnostics_times["com_ik"]), len(p.diagnostics_times["nao_sim"])
        assert 24 <= ik_count <= 36 and 2 <= sim_count <= 5, (ik_count, sim_count)

        # a partly-ignored command flood: the WARN goes out at once, not one message per command
        p.diagnostics_times.clear()
        seen = len(p.sim_status)
        flood_start = time.monotonic()
        bad = p.joint_state(["HeadYaw", "Antenna"], [0.0, 1.0])
        for _ in range(200):
            p.pub_commands.publish(bad)
            p.spin(0.005)
        first_warn = next((s for s in p.sim_status[seen:] if s.level == WARN), None)
        assert first_warn is not None and "Antenna" in first_warn.message
        assert p.diagnostics_times["nao_sim"][0] - flood_start < 0.5  # at once, not at 1 Hz
        assert len(p.diagnostics_times["nao_sim"]) <= 4, len(p.diagnostics_times["nao_sim"])

        # an input error: ERROR at once, and back to OK after its hold without a new command
        seen = len(p.ik_status)
        p.pub_target.publish(p.target((0.0, -0.05, 0.2), "map"))
        assert p.spin_until(lambda: any(s.level == ERROR for s in p.ik_status[seen:]), 1.0)
        assert p.spin_until(lambda: p.ik_status[-1].level == OK, 3.0), p.ik_status[-1]

        # disabled again: joint_commands stop
        assert p.enable(False).startswith("disabled")
        p.spin(0.2)
        p.commands.clear()
        p.spin(0.5)
        assert not p.commands and p.ik_status[-1].message.startswith("disabled")
    finally:
        shutdown_nodes(p, ik, sim, context=context)
