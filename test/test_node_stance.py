"""The com_ik controller's stance commands (ROS-free): planted feet, weight shift, lifting a
foot, switching the support foot, and the static stability margin check."""
from __future__ import annotations

import numpy as np
import pytest

from nao_com_ik_ros.nodes.com_ik_controller import ERROR, OK, WARN, ComIkController, ComIkSettings


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def settle(controller: ComIkController, ticks: int = 30):
    out = None
    for _ in range(ticks):
        out = controller.tick()
        if controller._final_key is not None and controller._final_key == controller._command_key():
            break
    return out


def values(controller) -> dict:
    return dict(controller.status().values)


@pytest.fixture
def controller():
    c = ComIkController(ComIkSettings(motion="direct"), clock=FakeClock())
    settle(c)
    return c


def test_planted_by_default_with_solved_yaw_and_margin(controller):
    v = values(controller)
    assert v["feet"] == "planted" and v["support"] == "double" and v["status"] == "converged"
    assert float(v["support_margin_mm"]) > 20.0  # the stand is well inside both soles
    assert len(v["solved_torso_rpy"].split(",")) == 3
    assert controller.status().level == OK


def test_weight_shift_lift_and_put_down(controller):
    assert controller.command_target("support", (0.01, -0.01, 0.22)) is None  # over the left sole
    settle(controller)
    assert values(controller)["status"] == "converged"
    assert controller.command_support("left") is None
    settle(controller)
    assert values(controller)["support"] == "left"
    assert controller.command_other_ankle("support", (0.0, -0.1, 0.02)) is None  # lift 2 cm
    out = settle(controller)
    assert values(controller)["status"] == "converged", controller.solver_reason
    assert float(values(controller)["support_margin_mm"]) > 0.0
    assert out.joint_positions is not None
    # back to double support only once the foot is down
    rejection = controller.command_support("double")
    assert rejection is not None and "put it down" in rejection.message
    assert controller.command_other_ankle("support", (0.0, -0.1, 0.0)) is None
    assert controller.command_support("double") is None
    settle(controller)
    assert values(controller)["support"] == "double" and values(controller)["status"] == "converged"


def test_switching_to_right_support_keeps_the_com_where_it_is(controller):
    before = controller.target.copy()
    assert controller.command_support("right") is None
    np.testing.assert_allclose(controller.target, before - np.array([0.0, -0.1, 0.0]))
    assert controller.stance.other_ankle == pytest.approx((0.0, 0.1, 0.0))


def test_target_outside_the_support_polygon_refused_last_good_kept(controller):
    good = dict(controller.joint_positions)
    good_target = controller.target.copy()
    assert controller.command_target("support", (0.0, -0.05, 0.21)) is None  # between the feet
    settle(controller)
    good, good_target = dict(controller.joint_positions), controller.target.copy()
    assert controller.command_support("left") is None  # the COM is not over the left sole
    out = settle(controller)
    st = controller.status()
    assert st.level == ERROR and "min_support_margin" in st.message, st.message
    assert out.joint_positions == good
    np.testing.assert_allclose(controller.target, good_target)
    assert controller.stance.support == "double"  # the support command was refused


def test_margin_check_off_reports_statically_unstable():
    c = ComIkController(ComIkSettings(min_support_margin=-1.0, motion="direct"), clock=FakeClock())
    settle(c)
    assert c.command_target("support", (-0.075, -0.05, 0.20)) is None  # behind the heels
    settle(c)
    st = c.status()
    assert st.level == WARN and st.message.startswith("statically unstable: COM projection"), st.message
    assert float(dict(st.values)["support_margin_mm"]) < 0.0


def test_bad_stance_commands_name_their_field(controller):
    assert controller.command_other_ankle("support", (0.0, -0.1, 0.02)).field == "other_ankle.point.z"
    assert controller.command_other_ankle("map", (0.0, -0.1, 0.0)).field == "other_ankle.header.frame_id"
    assert controller.command_other_ankle("support", (0.0, float("nan"), 0.0)).field == "other_ankle.point.y"
    assert controller.command_support("both").field == "support.data"
    assert controller.stance.support == "double" and controller.stance.other_ankle == (0.0, -0.1, 0.0)


@pytest.mark.parametrize("feet, other_ankle, rpy", [("planted", (0.04, -0.1, 0.0), (0.0, 0.0)),
                                                    ("planted", (0.0, -0.12, 0.0), (0.0, 0.15)),
                                                    ("free", (0.04, -0.1, 0.0), (0.0, 0.1, 0.1))])
def test_kinematic_sim_measures_step_stances_in_w(feet, other_ankle, rpy):
    from nao_com_ik_ros import ComIkSolver
    from nao_com_ik_ros.model import UPPER_BODY_JOINT_NAMES
    from nao_com_ik_ros.nodes.simulated_nao import SimSettings, SimulatedNao
    from nao_com_ik_ros.sim.servo_model import STAND_POSTURE

    sim = SimulatedNao(SimSettings(physics=False, time_constant=0.0, velocity_scale=100.0))
    arms = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
    r = ComIkSolver(model="v50").solve((0.03, -0.05, 0.21), rpy, feet=feet, other_ankle=other_ankle,
                                       upper_body=arms)
    from nao_com_ik_ros.nodes.stance_command import StanceCommand

    sim.follow_stance(StanceCommand(feet, "double", other_ankle))
    names = list(r.joint_positions)
    assert sim.command(names, [r.joint_positions[n] for n in names]) is None
    sim.step(1.0)
    np.testing.assert_allclose(sim.measured_com(), r.com, atol=1e-6)
