"""PhysicsSimulatedNao (nodes/simulated_nao_physics.py): the nao_sim node logic on physics."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros.model import ALL_JOINT_NAMES
from nao_com_ik_ros.nodes.simulated_nao import ERROR, OK, WARN, SimSettings, SimulatedNao

pytest.importorskip("mujoco")

from nao_com_ik_ros.nodes.simulated_nao_physics import (MUJOCO_MISSING, PhysicsSimulatedNao,  # noqa: E402
                                                        make_simulated_nao)


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_factory_picks_physics_and_falls_back_without_mujoco(monkeypatch):
    sim, note = make_simulated_nao(SimSettings(model="v40"), physics=True)
    assert isinstance(sim, PhysicsSimulatedNao) and note is None
    assert sim.physics.settings.model == "v40" and sim.hardware_id == "nao_v40_mujoco"
    sim, note = make_simulated_nao(SimSettings(), physics=False)
    assert type(sim) is SimulatedNao and note is None
    import nao_com_ik_ros.sim.physics_nao as physics_nao

    monkeypatch.setattr(physics_nao, "mujoco_available", lambda: False)
    sim, note = make_simulated_nao(SimSettings(), physics=True)
    assert type(sim) is SimulatedNao and note == MUJOCO_MISSING
    assert "pip install 'mujoco>=4.0,<5'" in note


def test_commands_go_to_the_physics_and_joint_states_are_measured():
    clock = FakeClock()
    sim = PhysicsSimulatedNao(SimSettings(), clock=clock)
    assert sim.joint_names() == ALL_JOINT_NAMES
    problem = sim.command(["HeadYaw", "HeadPitch"], [0.3, math.nan])
    assert problem is not None and problem.rejected  # NaN: rejected whole, as kinematically
    assert sim.command(["HeadYaw", "Nose"], [0.3, 0.0]).field == "joint_commands.name"
    for _ in range(100):
        sim.step(0.01)
    q = dict(zip(sim.joint_names(), sim.servos.positions))
    assert q["HeadYaw"] == pytest.approx(0.3, abs=2e-3)
    np.testing.assert_array_equal(sim.servos.positions, sim.physics.joint_positions())
    np.testing.assert_array_equal(sim.servos.velocities, sim.physics.joint_velocities())
    assert sim.sim_time == pytest.approx(1.0)
    level, message, values = sim.status()
    values = dict(values)
    assert level == WARN and "unknown joints" in message  # the ignored name, held 2 s
    assert values["physics"] == "mujoco" and float(values["left_normal_force_n"]) > 10
    clock.t = 10.0
    level, message, _ = sim.status()
    assert level == OK and message == "standing (physics)"
    com, cop = sim.measured_com(), sim.cop()
    np.testing.assert_allclose(cop[:2], com[:2], atol=1e-3)
    assert sum(sim.foot_forces()) == pytest.approx(sim.physics.weight, rel=1e-2)


def test_a_fall_is_an_error_and_reset_clears_it():
    sim = PhysicsSimulatedNao(SimSettings(), clock=FakeClock())
    # knees straight, ankles pitched forward: the robot topples backwards
    sim.command(["LAnklePitch", "RAnklePitch", "LKneePitch", "RKneePitch"], [0.9, 0.9, 0.0, 0.0])
    for _ in range(300):
        sim.step(0.01)
    level, message, _ = sim.status()
    assert level == ERROR and message.startswith("fallen"), message
    sim.reset()
    level, message, _ = sim.status()
    assert level == OK, message
    from nao_com_ik_ros.nodes.stance_command import StanceCommand

    sim.follow_stance(StanceCommand("planted", "left", (0.0, -0.1, 0.0)))
    assert dict(sim.status()[2])["support"] == "left" and sim.physics.support == "left"
