"""Unit tests of the simulated servos and the simulated NAO (no ROS)."""
import math

import numpy as np
import pytest

from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support
from nao_com_ik_ros.model import ALL_JOINT_NAMES, load_model
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE, ServoModel
from nao_com_ik_ros.nodes.simulated_nao import ERROR, OK, WARN, SimSettings, SimulatedNao

MODEL = load_model("v50")


def test_first_order_response_without_rate_limit():
    servo = ServoModel(MODEL, time_constant=0.05, velocity_scale=1000.0)
    servo.command({"HeadYaw": 0.1})
    servo.step(0.05)
    i = servo.index["HeadYaw"]
    assert servo.positions[i] == pytest.approx(0.1 * (1 - math.exp(-1.0)))
    assert servo.velocities[i] == pytest.approx(servo.positions[i] / 0.05)
    for _ in range(100):
        servo.step(0.01)
    assert servo.positions[i] == pytest.approx(0.1, abs=1e-6)


def test_rate_limited_by_model_velocity():
    servo = ServoModel(MODEL, time_constant=0.0)
    servo.command({"LKneePitch": 2.0})
    servo.step(0.01)
    i = servo.index["LKneePitch"]
    assert servo.positions[i] == pytest.approx(MODEL.joints["LKneePitch"].velocity * 0.01)
    assert abs(servo.velocities[i]) <= MODEL.joints["LKneePitch"].velocity + 1e-12


def test_commands_clamped_to_limits():
    servo = ServoModel(MODEL, time_constant=0.0, velocity_scale=1e6)
    outcome = servo.command({"LAnkleRoll": -3.0, "HeadPitch": 3.0})
    assert set(outcome.clamped) == {"LAnkleRoll", "HeadPitch"}
    servo.step(0.01)
    assert servo.positions[servo.index["LAnkleRoll"]] == MODEL.joints["LAnkleRoll"].lower
    assert servo.positions[servo.index["HeadPitch"]] == MODEL.joints["HeadPitch"].upper
    assert np.all(servo.positions >= servo.lower) and np.all(servo.positions <= servo.upper)


@pytest.mark.parametrize("command, expected, conflict", [
    ({"LHipYawPitch": -0.2}, -0.2, False),
    ({"RHipYawPitch": -0.3}, -0.3, False),
    ({"LHipYawPitch": -0.1, "RHipYawPitch": -0.4}, -0.1, True),  # LHipYawPitch wins, as on NAO
])
def test_hip_yaw_pitch_is_one_motor(command, expected, conflict):
    servo = ServoModel(MODEL, time_constant=0.0, velocity_scale=1e6)
    outcome = servo.command(command)
    servo.step(0.01)
    assert servo.positions[servo.index["LHipYawPitch"]] == pytest.approx(expected)
    assert servo.positions[servo.index["RHipYawPitch"]] == pytest.approx(expected)
    assert outcome.hip_yaw_pitch_conflict is conflict


def test_bad_servo_parameters():
    with pytest.raises(InvalidInputError, match="time_constant"):
        ServoModel(MODEL, time_constant=-1.0)
    with pytest.raises(InvalidInputError, match="velocity_scale"):
        ServoModel(MODEL, velocity_scale=0.0)


def test_stand_posture_is_a_flat_double_support():
    servo = ServoModel(MODEL, initial=STAND_POSTURE)
    com = com_in_support(MODEL, servo.position_dict())
    assert com[1] == pytest.approx(-0.05, abs=1e-9)  # symmetric stance, ankles 0.1 m apart
    assert 0.18 < com[2] < 0.26 and abs(com[0]) < 0.03


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_simulated_nao_commands_and_problems():
    clock = FakeClock()
    sim = SimulatedNao(SimSettings(time_constant=0.0, velocity_scale=1e6), clock=clock)
    assert sim.status()[0] == OK
    assert sim.command(["LKneePitch", "Bogus"], [1.0, 0.0]).rejected is False
    sim.step(0.01)
    assert sim.servos.position_dict()["LKneePitch"] == pytest.approx(1.0)
    level, message, values = sim.status()
    assert level == WARN and "Bogus" in message and dict(values)["ignored_joint_names"] == "Bogus"
    problem = sim.command(["LKneePitch", "RKneePitch"], [0.3])
    assert problem.rejected and problem.field == "joint_commands.position"
    sim.step(0.01)
    assert sim.servos.position_dict()["LKneePitch"] == pytest.approx(1.0)  # previous target kept
    assert sim.status()[0] == ERROR and sim.commands_rejected == 1
    assert sim.command(["LKneePitch"], [math.nan]).rejected
    clock.t = 10.0
    assert sim.status()[0] == OK  # problems fade after PROBLEM_HOLD


def test_simulated_nao_measured_com_tracks_posture():
    sim = SimulatedNao(SimSettings(time_constant=0.0, velocity_scale=1e6))
    before = sim.measured_com()
    sim.command(["LShoulderPitch", "RShoulderPitch"], [-1.0, -1.0])  # arms up
    sim.step(0.01)
    after = sim.measured_com()
    assert after[2] > before[2]  # raised arms lift the COM
    assert len(sim.joint_names()) == len(ALL_JOINT_NAMES) == 26


def test_a_command_with_velocities_goes_on_to_the_step_time_for_up_to_the_extrapolation():
    sim = SimulatedNao(SimSettings(time_constant=0.0, velocity_scale=1e6, command_extrapolation=0.05))
    knee = lambda: sim.servos.position_dict()["LKneePitch"]  # noqa: E731
    assert sim.command(["LKneePitch", "RKneePitch"], [1.0, 0.5], [2.0, 0.0], due=10.0) is None
    sim.step(0.01, 9.99)  # before it is due: never carried back
    assert knee() == pytest.approx(1.0)
    sim.step(0.01, 10.02)  # the next command is late: on along the velocity
    assert knee() == pytest.approx(1.04) and sim.servos.position_dict()["RKneePitch"] == pytest.approx(0.5)
    sim.step(0.01, 10.5)  # far too late: held where the horizon ends
    assert knee() == pytest.approx(1.1)
    sim.command(["LKneePitch"], [0.7], [2.0])  # no due time: its positions as they came
    sim.step(0.01, 11.0)
    assert knee() == pytest.approx(0.7)
    sim.command(["LKneePitch"], [0.6], [0.0], due=11.0)  # a posture: held
    sim.step(0.01, 11.04)
    assert knee() == pytest.approx(0.6)
    sim.command(["LKneePitch"], [1.0], [2.0], due=12.0)
    sim.reset()  # a reset forgets the carried command
    sim.step(0.01, 12.04)
    assert knee() == pytest.approx(STAND_POSTURE["LKneePitch"])


def test_the_carried_command_never_leaves_the_joint_limits():
    sim = SimulatedNao(SimSettings(time_constant=0.0, velocity_scale=1e6, command_extrapolation=1.0))
    upper = MODEL.joints["LKneePitch"].upper
    sim.command(["LKneePitch"], [upper - 0.01], [5.0], due=0.0)
    sim.step(0.01, 1.0)
    assert sim.servos.position_dict()["LKneePitch"] == pytest.approx(upper)


@pytest.mark.parametrize("field, value", [("rate", 0.0), ("model", "v99"), ("time_constant", -0.1),
                                          ("command_extrapolation", -0.01), ("command_extrapolation", math.inf),
                                          ("initial_posture", "sit"), ("velocity_scale", math.nan)])
def test_sim_settings_validation(field, value):
    with pytest.raises(InvalidInputError) as info:
        SimSettings(**{field: value}).validate()
    assert info.value.field == field
