"""The com_ik controller's unreachable verdict over several ticks (ROS-free): the cold solve
that gives it runs in slices of the per-tick budget; meanwhile the last posture is held; the
verdict and posture are solve()'s to the bit; a new command or parameter cancels it.

The solving slices are counted on an injected clock that moves on a fixed step each time it
is read, so the checks are structural (how far a tick got), never timings."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.bench import solver_benchmark as bench
from nao_com_ik_ros.kinematics.rotations import rpy_to_quaternion
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nodes.com_ik_controller import WARN, ComIkController, ComIkSettings

BUDGET = 1e-3  #: the default time_budget_per_tick (s)
STEP = 0.25e-3  #: s the solve clock moves on per reading: about four checkpoints per slice


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class StepClock:
    def __init__(self, step: float = STEP) -> None:
        self.t, self.step = 0.0, step

    def __call__(self) -> float:
        self.t += self.step
        return self.t


def _far_requests(count: int = 4):
    targets = bench.random_unreachable_targets(ComIkSolver("v50"), count, 11)
    return list(zip(targets.coms.tolist(), targets.torso_rpys.tolist(), targets.ankle_distances.tolist()))


def _controller(feet: str, solve_clock, **settings) -> ComIkController:
    # the margin check off: the closest postures of far targets leave the support polygon
    controller = ComIkController(ComIkSettings(feet=feet, min_support_margin=-1.0, motion="direct", **settings),
                                 clock=FakeClock(), solve_clock=solve_clock)
    for _ in range(10):  # the default command first: the far one is solved warm-started
        controller.tick()  # (one tick, unless the machine is so loaded its 1 ms runs out)
        if controller.solver_status == "converged":
            break
    assert controller.solver_status == "converged"
    return controller


def _command(controller: ComIkController, com, rpy, d) -> None:
    planted = controller.stance.feet == "planted"
    assert controller.command_ankle_distance(d) is None
    quaternion = rpy_to_quaternion(rpy[0], rpy[1], 0.0 if planted else rpy[2])
    assert controller.command_orientation("support", quaternion) is None
    assert controller.command_target("support", com) is None


def _reference(controller: ComIkController):
    """solve() of the request as the controller holds it."""
    s = controller.settings
    solver = ComIkSolver(model=s.model, tolerance=s.tolerance, hip_yaw_pitch=s.hip_yaw_pitch)
    if controller.stance.feet == "free":
        return solver.solve(controller.target, controller.torso_rpy, controller.ankle_distance)
    return solver.solve(controller.target, controller.torso_rpy[:2], feet="planted",
                        other_ankle=(0.0, -controller.ankle_distance, 0.0))


def _joints(positions) -> list[float]:
    return [positions[n] for n in LEG_JOINT_NAMES]


@pytest.mark.parametrize("feet", ["free", "planted"])
@pytest.mark.parametrize("index", range(4))
def test_verdict_over_slices_is_solves_and_no_tick_runs_past_its_slice(feet, index):
    clock = StepClock()
    controller = _controller(feet, clock)
    _command(controller, *_far_requests()[index])
    reference = _reference(controller)
    assert str(reference.status) == "unreachable"
    spent, pending = [], 0
    held = _joints(controller.joint_positions)
    for _ in range(80):
        before = clock.t
        out = controller.tick()
        spent.append(clock.t - before)
        if controller.pending_ticks:
            pending += 1
            # the last posture held, reported as not yet converged against the new target
            assert out.result is None and _joints(out.joint_positions) == held
            values = dict(out.status.values)
            assert out.status.level == WARN and "solving on" in out.status.message
            assert values["status"] == "max_iterations" and int(values["pending_ticks"]) >= 1
            assert values["binding_joint"] == ""
            np.testing.assert_allclose(float(values["com_error_mm"]),
                                       1000.0 * np.linalg.norm(controller.target - out.com), atol=1e-3)
        held = _joints(controller.joint_positions)
        if controller.solver_status == "unreachable":
            break
    assert controller.solver_status == "unreachable", controller.status()
    assert _joints(out.joint_positions) == _joints(reference.joint_positions)
    np.testing.assert_array_equal(out.com, reference.com)
    assert pending >= 1  # the cold solve took more than what was left of one tick
    # a tick stops solving at the first checkpoint past its budget: a few clock readings on
    # (the tick's own, the handover's, that checkpoint's)
    assert max(spent) <= BUDGET + 5 * STEP, spent
    controller.close()


@pytest.mark.parametrize("feet", ["free", "planted"])
def test_a_new_command_cancels_the_pending_verdict_and_is_served(feet):
    clock = StepClock()
    controller = _controller(feet, clock)
    _command(controller, *_far_requests()[0])
    for _ in range(40):
        controller.tick()
        if controller.pending_ticks:
            break
    assert controller.pending_ticks and controller._runner.busy
    pending_job = controller._job
    # the COM of the closest feasible posture: reachable in this stance
    reachable = _reference(controller).com.tolist()
    assert controller.command_target("support", reachable) is None
    out = controller.tick()
    assert controller._job is not pending_job  # dropped, its thread unwound
    for _ in range(20):
        if controller.solver_status == "converged":
            break
        out = controller.tick()
    assert controller.solver_status == "converged" and dict(out.status.values)["status"] == "converged"
    assert np.linalg.norm(out.com - np.array(reachable)) <= controller.settings.tolerance
    assert not controller._runner.busy
    controller.close()


def test_a_parameter_change_cancels_the_pending_verdict():
    clock = StepClock()
    controller = _controller("planted", clock)
    _command(controller, *_far_requests()[1])
    for _ in range(40):
        controller.tick()
        if controller.pending_ticks:
            break
    assert controller._runner.busy
    settings = replace(controller.settings, tolerance=2e-4)
    controller.check_settings(settings)
    controller.apply_settings(settings)
    assert controller._job is None and not controller._runner.busy
    for _ in range(80):
        out = controller.tick()
        if controller.solver_status == "unreachable":
            break
    assert controller.solver_status == "unreachable"
    assert _joints(out.joint_positions) == _joints(_reference(controller).joint_positions)
    controller.close()


def test_close_ends_the_solver_thread():
    controller = _controller("free", StepClock())
    _command(controller, *_far_requests()[2])
    for _ in range(40):
        controller.tick()
        if controller.pending_ticks:
            break
    thread = controller._runner._shared.thread
    assert controller.pending_ticks and thread.is_alive()
    controller.close()  # with the cold solve paused
    assert not thread.is_alive()


@pytest.mark.parametrize("feet", ["free", "planted"])
def test_a_first_command_without_warm_start_is_served_at_once_and_gets_solves_verdict(feet):
    controller = ComIkController(ComIkSettings(feet=feet, feedback=False, min_support_margin=-1.0, motion="direct"),
                                 clock=FakeClock(), solve_clock=StepClock())
    _command(controller, *_far_requests()[3])
    out = controller.tick()  # nothing to start from: the budgeted cold answer is served at once
    assert out.joint_positions is not None
    for _ in range(80):
        if controller.solver_status == "unreachable":
            break
        out = controller.tick()
    assert controller.solver_status == "unreachable"
    assert _joints(out.joint_positions) == _joints(_reference(controller).joint_positions)
    controller.close()
