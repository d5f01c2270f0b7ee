"""The com_ik node's unreachable verdict is the solver's: same status, same posture as a
cold ``ComIkSolver.solve()`` of the same request, reached within some ticks and without
a separate confirmation solve (ROS-free: ``ComIkController`` only). The cold solve that
gives it runs in slices of the per-tick budget (test_node_sliced_verdict.py), so the
number of ticks depends on the machine: the bound here is loose."""
from __future__ import annotations

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nodes.com_ik_controller import WARN, ComIkController, ComIkSettings
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _requests():
    out = [paper_to_w(PAPER_CASES[name]) for name in "DE"]
    rng = np.random.default_rng(4)
    for _ in range(4):  # a standing posture's COM moved 5–40 cm: unreachable, stance fine
        rpy = tuple(rng.uniform(-0.2, 0.2, 3).tolist())
        direction = rng.normal(size=3)
        com = np.array([0.0, -0.05, 0.2]) + direction / np.linalg.norm(direction) * rng.uniform(0.05, 0.4)
        out.append((tuple(com.tolist()), rpy, float(rng.uniform(0.09, 0.15))))
    return out


@pytest.mark.parametrize("feet", ["free", "planted"])
@pytest.mark.parametrize("feedback", [False, True])
@pytest.mark.parametrize("request_index", range(6))
def test_node_unreachable_verdict_equals_solve(request_index, feedback, feet):
    com, rpy, d = _requests()[request_index]
    # the margin check off: the closest postures of far targets leave the support polygon
    settings = ComIkSettings(feedback=feedback, feet=feet, min_support_margin=-1.0, motion="direct")
    controller = ComIkController(settings, clock=FakeClock())
    controller.tick()  # the default command first: the new one is solved warm-started
    assert controller.command_ankle_distance(d) is None
    assert controller.command_orientation("support", rpy_to_quaternion(*rpy)) is None
    assert controller.command_target("support", com) is None
    # the request as the controller holds it (the orientation came through a quaternion)
    stance = ({} if feet == "free" else
              {"feet": "planted", "other_ankle": (0.0, -controller.ankle_distance, 0.0)})
    reference = ComIkSolver(model=settings.model, tolerance=settings.tolerance,
                            hip_yaw_pitch=settings.hip_yaw_pitch).solve(
        controller.target, controller.torso_rpy if feet == "free" else controller.torso_rpy[:2],
        controller.ankle_distance if feet == "free" else None, **stance)
    assert str(reference.status) == "unreachable", reference.reason
    for tick in range(1, 61):
        out = controller.tick()
        controller._clock.t += 0.01
        if controller.solver_status == "unreachable":
            break
    assert controller.solver_status == "unreachable", controller.solver_reason
    assert out.status.level == WARN
    assert tick <= 40, f"verdict after {tick} ticks"
    np.testing.assert_allclose([out.joint_positions[n] for n in LEG_JOINT_NAMES],
                               [reference.joint_positions[n] for n in LEG_JOINT_NAMES], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.com, reference.com, rtol=0, atol=1e-12)


@pytest.mark.parametrize("passes_per_tick", [2, 3, 4])
def test_node_verdict_after_a_crawl_cut_short_by_the_tick_budget(passes_per_tick):
    """A far planted target whose constrained search crawls along a curved limit, a few
    passes per tick: each tick still gains a little, but the crawl that gains under
    STALL_GAIN over STALL_TICKS ticks is solved cold — the verdict comes, and it is solve()'s."""
    com, rpy, d = (-0.3258, 1.1592, 0.9146), (0.0091, 0.0209), 0.1320
    settings = ComIkSettings(model="v50", feet="planted", min_support_margin=-1.0, motion="direct",
                             max_passes_per_tick=passes_per_tick, time_budget_per_tick=1.0)
    controller = ComIkController(settings, clock=FakeClock())
    controller.tick()
    assert controller.command_ankle_distance(d) is None
    assert controller.command_orientation("support", rpy_to_quaternion(*rpy, 0.0)) is None
    assert controller.command_target("support", com) is None
    errors = []
    for tick in range(1, 41):
        out = controller.tick()
        controller._clock.t += 0.01
        errors.append(float(controller.last_result.com_error))
        if controller.solver_status == "unreachable":
            break
    assert controller.solver_status == "unreachable", (errors[-8:], controller.solver_reason)
    assert tick <= 20, f"verdict after {tick} ticks"
    reference = ComIkSolver(model="v50", tolerance=settings.tolerance).solve(
        controller.target, controller.torso_rpy[:2], None, feet="planted",
        other_ankle=(0.0, -controller.ankle_distance, 0.0))
    assert str(reference.status) == "unreachable"
    np.testing.assert_allclose([out.joint_positions[n] for n in LEG_JOINT_NAMES],
                               [reference.joint_positions[n] for n in LEG_JOINT_NAMES], rtol=0, atol=1e-12)
