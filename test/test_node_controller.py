"""The com_ik node's logic without ROS: ticks, bad input, unreachable targets, feedback."""
import math
from dataclasses import replace

import numpy as np
import pytest

from nao_com_ik_ros.nodes.com_ik_commands import INPUT_ERROR_HOLD
from nao_com_ik_ros.nodes.com_ik_controller import ERROR, OK, WARN, ComIkController, ComIkSettings
from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES, load_model
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE, ServoModel
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w

MODEL = load_model("v50")
LOWER, UPPER = MODEL.limits(LEG_JOINT_NAMES)


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def check_command(q):
    values = np.array([q[n] for n in LEG_JOINT_NAMES])
    assert np.all(np.isfinite(values))
    assert np.all(values >= LOWER) and np.all(values <= UPPER)
    assert q["LHipYawPitch"] == q["RHipYawPitch"]


def run(controller, ticks, servos=None):
    out = None
    for _ in range(ticks):
        if servos is not None:
            pos = servos.position_dict()
            controller.measured_joint_state(list(pos), list(pos.values()))
        out = controller.tick()
        check_command(out.joint_positions)
        if servos is not None:
            servos.command(out.joint_positions)
            servos.step(0.01)
        controller._clock.t += 0.01 if isinstance(controller._clock, FakeClock) else 0.0
    return out


@pytest.fixture
def controller():
    return ComIkController(ComIkSettings(motion="direct"), clock=FakeClock())  # the solve as commanded


def test_default_command_stands_and_converges(controller):
    out = run(controller, 3)
    assert out.status.level == OK and "converged" in out.status.message
    np.testing.assert_allclose(out.com, controller.target, atol=1e-4)
    values = dict(out.status.values)
    for key in ("com_error_mm", "passes", "solve_time_ms", "status", "target", "binding_joint",
                "ankle_distance", "torso_rpy"):
        assert key in values
    assert values["status"] == "converged"


def test_closed_loop_with_servos_reaches_target(controller):
    servos = ServoModel(MODEL, initial=STAND_POSTURE)
    assert controller.command_target("support", (0.0, -0.04, 0.2)) is None
    run(controller, 80, servos)
    measured = com_in_support(MODEL, servos.position_dict())
    assert np.linalg.norm(measured - controller.target) < 0.5e-3


@pytest.mark.parametrize("name", ["A", "B", "C"])
def test_paper_reachable_cases(controller, name):
    com, rpy, d = paper_to_w(PAPER_CASES[name])
    assert controller.command_ankle_distance(d) is None
    assert controller.command_orientation("", rpy_to_quaternion(*rpy)) is None
    assert controller.command_target("", com) is None
    out = run(controller, 10)
    assert out.status.level == OK
    assert np.linalg.norm(out.com - np.array(com)) <= controller.settings.tolerance


@pytest.mark.parametrize("name", ["D", "E"])
def test_paper_unreachable_cases_warn_and_hold(controller, name):
    com, rpy, d = paper_to_w(PAPER_CASES[name])
    assert controller.command_ankle_distance(d) is None
    assert controller.command_orientation("", rpy_to_quaternion(*rpy)) is None
    assert controller.command_target("", com) is None
    out = run(controller, 30)
    assert out.status.level == WARN
    assert "unreachable" in out.status.message
    assert dict(out.status.values)["binding_joint"]
    held = dict(out.joint_positions)
    out = controller.tick()
    assert out.result is None and out.joint_positions == held  # held, not re-solved


def test_bad_inputs_keep_last_good_command(controller):
    good = dict(run(controller, 3).joint_positions)
    target = controller.target.copy()
    bad = [
        lambda: controller.command_target("map", (0, -0.05, 0.2)),
        lambda: controller.command_target("", (math.nan, -0.05, 0.2)),
        lambda: controller.command_target("", (0.0, math.inf, 0.2)),
        lambda: controller.command_orientation("", (0, 0, 0, 0)),
        lambda: controller.command_orientation("", (0, 0, 0.5, 0.5)),
        lambda: controller.command_orientation("odom", (0, 0, 0, 1)),
        lambda: controller.command_orientation("", rpy_to_quaternion(1.3, 0, 0)),  # infeasible stance
        lambda: controller.command_ankle_distance(0.0),
        lambda: controller.command_ankle_distance(-0.1),
        lambda: controller.command_ankle_distance(math.nan),
        lambda: controller.command_ankle_distance(1.0),
        lambda: controller.command_ankle_distance(0.29),  # in range but no posture exists
    ]
    for send in bad:
        rejection = send()
        assert rejection is not None
        out = run(controller, 2)
        assert out.status.level == ERROR
        assert rejection.field in out.status.message
        assert out.joint_positions == good
        np.testing.assert_array_equal(controller.target, target)
        assert controller.ankle_distance == 0.1 and controller.torso_rpy == (0.0, 0.0, 0.0)
    assert controller.command_target("", (0.0, -0.05, 0.21)) is None  # a good one is served
    out = run(controller, 5)
    np.testing.assert_allclose(out.com, (0.0, -0.05, 0.21), atol=1e-4)
    # the last refusal stays on the status for its hold time, not until the next good command
    assert out.status.level == ERROR and "ankle_distance.data" in out.status.message
    controller._clock.t += INPUT_ERROR_HOLD
    assert run(controller, 1).status.level == OK


def test_input_error_ends_after_its_hold_without_a_new_command(controller):
    run(controller, 3)
    assert controller.command_target("map", (0.0, -0.05, 0.2)) is not None
    assert controller.status_level() == ERROR
    controller._clock.t += INPUT_ERROR_HOLD / 2
    assert controller.tick().status.level == ERROR
    controller._clock.t += INPUT_ERROR_HOLD
    assert controller.status_level() == OK and controller.tick().status.level == OK


def test_right_ankle_frame(controller):
    assert controller.command_target("r_ankle_support", (0.0, 0.05, 0.2)) is None
    np.testing.assert_allclose(controller.target, (0.0, -0.05, 0.2))


def test_right_ankle_frame_in_right_support_is_w(controller):
    assert controller.command_target("support", (0.01, -0.09, 0.22)) is None  # over the right sole
    run(controller, 10)
    assert controller.command_support("right") is None
    # W's origin is now the right ankle: r_ankle_support and support are the same frame
    assert controller.command_target("r_ankle_support", (0.01, 0.01, 0.215)) is None
    np.testing.assert_allclose(controller.target, (0.01, 0.01, 0.215))
    assert controller.command_target("support", (0.01, 0.01, 0.215)) is None
    np.testing.assert_allclose(controller.target, (0.01, 0.01, 0.215))


def test_right_ankle_frame_in_a_step_stance_takes_the_other_ankle_x(controller):
    assert controller.command_other_ankle("support", (0.04, -0.1, 0.0)) is None
    assert controller.command_target("r_ankle_support", (-0.01, 0.05, 0.21)) is None
    np.testing.assert_allclose(controller.target, (0.03, -0.05, 0.21))
    out = run(controller, 10)
    np.testing.assert_allclose(out.com, (0.03, -0.05, 0.21), atol=1e-4)


@pytest.mark.parametrize("send, field", [
    (lambda c: c.command_other_ankle("support", (0.0, -0.02, 0.0)), "other_ankle.point"),
    (lambda c: c.command_other_ankle("support", (0.05, -0.06, 0.0)), "other_ankle.point"),
    (lambda c: c.command_ankle_distance(0.06), "ankle_distance.data"),
])
def test_overlapping_soles_refused_with_the_reason(controller, send, field):
    run(controller, 3)
    settings = ComIkSettings(min_ankle_distance=0.01)
    controller.check_settings(settings)
    controller.apply_settings(settings)  # only the sole test stands in the way
    rejection = send(controller)
    assert rejection is not None and rejection.field == field
    assert "soles would overlap" in rejection.message
    assert controller.stance.other_ankle == (0.0, -0.1, 0.0)


def test_overlap_through_the_other_foot_yaw_refused(controller):
    run(controller, 3)
    assert controller.command_ankle_distance(0.09) is None  # apart while parallel
    run(controller, 10)
    with pytest.raises(InvalidInputError) as info:
        controller.check_settings(ComIkSettings(other_foot_yaw=0.6))  # toes in: they meet
    assert info.value.field == "other_foot_yaw" and "overlap" in str(info.value)


def test_min_ankle_distance_default_keeps_parallel_soles_apart():
    from nao_com_ik_ros.kinematics.sole_outline import soles_overlap

    d = ComIkSettings().min_ankle_distance
    assert soles_overlap((0, 0, 0), 0.0, (0, -d, 0), 0.0) is None
    assert soles_overlap((0, 0, 0), 0.0, (0, -0.081, 0), 0.0) is not None


def test_start_takes_the_measured_posture_com():
    servos = ServoModel(MODEL, initial=STAND_POSTURE)
    c = ComIkController(ComIkSettings(), clock=FakeClock())
    pos = servos.position_dict()
    c.measured_joint_state(list(pos), list(pos.values()))
    assert "measured" in c.start()
    measured = com_in_support(MODEL, pos)
    np.testing.assert_allclose(c.target, measured, atol=1e-9)
    out = run(c, 10)
    np.testing.assert_allclose(out.com, measured, atol=1e-4)
    # the posture it serves is the measured one, near enough: enabling does not move the robot
    assert max(abs(out.joint_positions[n] - pos[n]) for n in LEG_JOINT_NAMES) < 0.02
    blind = ComIkController(ComIkSettings(), clock=FakeClock())
    assert "initial" in blind.start()
    np.testing.assert_allclose(blind.target, (0.01, -0.05, 0.22))


def test_malformed_joint_states_shown_for_a_while(controller):
    run(controller, 2)
    rejection, _ = controller.measured_joint_state(["HeadYaw", "HeadPitch"], [0.1])
    assert rejection.field == "joint_states.position"
    assert controller.tick().status.level == ERROR
    controller._clock.t += 5.0
    assert controller.tick().status.level == OK


def test_unknown_joint_names_ignored_and_upper_body_used(controller):
    run(controller, 3)
    before = controller.com.copy()
    rejection, unknown = controller.measured_joint_state(
        ["LShoulderPitch", "RShoulderPitch", "Tail"], [-1.2, -1.2, 0.3])
    assert rejection is None and unknown == ("Tail",)
    out = run(controller, 5)
    assert out.status.level == OK  # arms up: solved again, COM still on target
    np.testing.assert_allclose(out.com, before, atol=2e-4)
    assert dict(out.status.values)["ignored_joint_names"] == "Tail"


def test_feedback_warm_start_uses_measured_legs():
    servos = ServoModel(MODEL, initial=STAND_POSTURE)
    c = ComIkController(ComIkSettings(feedback=True), clock=FakeClock())
    pos = servos.position_dict()
    c.measured_joint_state(list(pos), list(pos.values()))
    out = c.tick()
    assert out.result is not None
    assert "tracking_error_rad" in dict(out.status.values)
    off = ComIkController(ComIkSettings(feedback=False), clock=FakeClock())
    off.measured_joint_state(list(pos), list(pos.values()))
    assert off.measured_legs and "tracking_error_rad" not in dict(off.tick().status.values)


@pytest.mark.parametrize("field, value", [
    ("rate", 0.0), ("rate", -5.0), ("tolerance", math.nan), ("model", "v6"),
    ("max_passes_per_tick", 0), ("max_passes_per_tick", 2.5), ("time_budget_per_tick", 0.0),
    ("initial_ankle_distance", 0.0), ("initial_ankle_distance", 0.5),
    ("initial_ankle_distance", 0.07), ("initial_target_com_z", math.inf),
    ("feedback", "yes"), ("quaternion_tolerance", -1.0),
])
def test_invalid_parameters_name_the_parameter(field, value):
    with pytest.raises(InvalidInputError) as info:
        ComIkController(ComIkSettings(**{field: value}))
    assert info.value.field == field


def test_infeasible_default_stance_refused():
    with pytest.raises(InvalidInputError) as info:
        ComIkController(ComIkSettings(initial_body_roll=1.3))
    assert "initial_body_roll" in info.value.field


def test_solver_failure_on_a_new_target_rejects_it(controller, monkeypatch):
    good = dict(run(controller, 3).joint_positions)
    real_solve = controller.solver.solve

    def failing(**kw):
        if kw["com"][2] > 1.0:
            raise OverflowError("math range error")
        return real_solve(**kw)

    monkeypatch.setattr(controller.solver, "solve", failing)
    assert controller.command_target("", (0.0, -0.05, 1e200)) is None  # finite: accepted at first
    out = controller.tick()
    assert out.status.level == ERROR and "target_com.point" in out.status.message
    assert out.joint_positions == good
    np.testing.assert_allclose(controller.target, (0.01, -0.05, 0.22))
    assert controller.command_target("", (0.0, -0.05, 0.21)) is None
    controller._clock.t += INPUT_ERROR_HOLD
    assert run(controller, 3).status.level == OK


def test_config_files_list_every_parameter_with_its_default():
    import pathlib

    import yaml

    from nao_com_ik_ros.nodes.output_settings import (CommandOutputSettings, MarkerSettings,
                                                      RobotDescriptionSettings)
    from nao_com_ik_ros.nodes.parameter_spec import parameter_specs
    from nao_com_ik_ros.nodes.simulated_nao import SimSettings

    def extra(*classes) -> dict:  # the visualisation / output parameters beside the main ones
        return {name: list(d) if isinstance(d, tuple) else d
                for c in classes for name, d, _ in parameter_specs(c)}

    config = pathlib.Path(__file__).resolve().parents[1] / "config"
    for file, node, settings, more in (
            ("com_ik.yaml", "com_ik", ComIkSettings, extra(MarkerSettings, CommandOutputSettings)),
            ("nao_sim.yaml", "nao_sim", SimSettings, extra(MarkerSettings, RobotDescriptionSettings))):
        # keyed /** so they apply to the node under any name and namespace
        params = yaml.safe_load((config / file).read_text())["/**"]["ros__parameters"]
        defaults = {**settings.parameter_defaults(), **more}
        assert params == defaults, file
        for name, value in params.items():  # ROS types are strict: 0.1 not 0, "v50" not v50
            assert type(value) is type(defaults[name]), name


def test_an_other_foot_yaw_whose_posture_the_tick_would_refuse_is_refused_at_once():
    # ankles 0.14 m apart, the COM out over the right foot's outer edge (its closest posture,
    # 76 mm inside the polygon): turning that foot by +0.3 rad brings an edge 3 mm closer,
    # -0.3 rad takes it away
    controller = ComIkController(ComIkSettings(initial_ankle_distance=0.14, motion="direct"), clock=FakeClock())
    assert controller.command_target("support", (0.02, -0.165, 0.21)) is None
    run(controller, 20)
    assert 0.074 < controller.served_margin < 0.078
    strict = ComIkSettings(initial_ankle_distance=0.14, min_support_margin=0.074, motion="direct")
    controller.check_settings(strict)
    controller.apply_settings(strict)
    with pytest.raises(InvalidInputError) as info:  # not a success the tick would then undo
        controller.check_settings(replace(strict, other_foot_yaw=0.3))
    assert info.value.field == "other_foot_yaw" and "min_support_margin" in str(info.value)
    controller.check_settings(replace(strict, other_foot_yaw=-0.3))
