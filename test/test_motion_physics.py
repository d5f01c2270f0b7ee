"""Planned motions judged by MuJoCo (PhysicsNao, ROS-free, 100 Hz ticks as com_ik's).

Random step targets reached along planned motions and held; the 39 mm rise direct and
smooth; a support change (weight shift, lift, land). Simulated time only.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.model import UPPER_BODY_JOINT_NAMES
from nao_com_ik_ros.motion import ReferenceState
from nao_com_ik_ros.motion.path_ik import solver_request
from nao_com_ik_ros.motion.sequence import MotionSequence
from nao_com_ik_ros.motion.support_sequence import plan_stance_change
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE
from nao_com_ik_ros.solver.stance_spec import StanceSpec

pytest.importorskip("mujoco")
from nao_com_ik_ros.sim.physics_nao import PhysicsNao, PhysicsSettings  # noqa: E402
from nao_com_ik_ros.solver.support_polygon import planted_stance_polygon, signed_distance  # noqa: E402

TICK = 0.01
UPPER = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
DOUBLE = StanceSpec("planted", "double", (0.0, -0.1, 0.0), 0.0)


class Watch:
    """Worst CoP margin against the stance's own polygon, and lifted weight-bearing feet."""

    def __init__(self):
        self.cop_margin, self.lifted = math.inf, set()

    def __call__(self, sim, stance):
        cop = sim.cop()
        polygon = planted_stance_polygon(stance.support, stance.other_ankle, 0.0, "v50")
        self.cop_margin = min(self.cop_margin, -math.inf if cop is None else signed_distance(cop[:2], polygon))
        self.lifted.update(sim.lifted_feet())


def play(sim, solver, motion: MotionSequence, hold: float, result, watch: Watch):
    """Each tick: the reference one tick on, its IK warm-started, the posture commanded."""
    support = None
    for k in range(1, int(math.ceil((motion.duration + hold) / TICK)) + 1):
        ref = motion.at(k * TICK)
        if ref.stance.support != support:
            support = ref.stance.support
            sim.set_support(support)
        result = solver.solve(com=tuple(ref.com), initial=result, upper_body=UPPER,
                              max_iterations=10, **solver_request(ref.stance, ref.torso_rpy))
        sim.set_targets(result.joint_positions)
        sim.step(TICK)
        watch(sim, ref.stance)
        if sim.fallen:
            break
    return result


@pytest.fixture(scope="module")
def solver():
    return ComIkSolver(model="v50", tolerance=1e-5)


def _settled(sim_settings=None):
    sim = PhysicsNao(sim_settings or PhysicsSettings(model="v50"))
    for _ in range(20):
        sim.step(TICK)
    return sim


def test_thirty_random_step_targets_along_planned_motions(solver):
    """The issue's distribution (planted, double, d = 0.1, V5.0): no fall, no weight-bearing
    foot lifts, the CoP inside the support polygon throughout, the measured COM within
    1 mm of each target by the end of its hold."""
    rng = np.random.default_rng(3)
    sim = _settled()
    state, result, watch = ReferenceState.at_rest(sim.measured_com()), None, Watch()
    errors = []
    for _ in range(30):
        target = np.array((rng.uniform(-0.02, 0.05), rng.uniform(-0.08, -0.02), rng.uniform(0.175, 0.225)))
        rpy = (rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.15))
        motion = plan_stance_change(solver, state, DOUBLE, DOUBLE, target, rpy, initial=result, upper_body=UPPER)
        result = play(sim, solver, motion, 0.6, result, watch)
        assert sim.fallen is None, sim.fallen
        errors.append(float(np.linalg.norm(sim.measured_com() - target)))
        state = motion.segments[-1].end_state()
    assert not watch.lifted
    assert watch.cop_margin > 0.0
    assert max(errors) < 1e-3


def _rise(sim, solver, smooth: bool, watch: Watch):
    low, high = (0.012, -0.05, 0.184), (0.012, -0.05, 0.223)
    result = solver.solve(com=low, upper_body=UPPER, **solver_request(DOUBLE, (0.0, 0.0)))
    motion = plan_stance_change(solver, ReferenceState.at_rest(sim.measured_com()), DOUBLE, DOUBLE, low,
                                (0.0, 0.0), initial=None, upper_body=UPPER)
    result = play(sim, solver, motion, 1.0, result, Watch())
    if smooth:
        motion = plan_stance_change(solver, ReferenceState.at_rest(low), DOUBLE, DOUBLE, high, (0.0, 0.0),
                                    initial=result, upper_body=UPPER)
        play(sim, solver, motion, 1.0, result, watch)
    else:
        sim.set_targets(solver.solve(com=high, upper_body=UPPER, **solver_request(DOUBLE, (0.0, 0.0))).joint_positions)
        for _ in range(100):
            sim.step(TICK)
            watch(sim, DOUBLE)
    return sim


def test_the_39_mm_rise_lifts_the_feet_directly_and_not_along_the_motion(solver):
    direct, smooth = Watch(), Watch()
    _rise(_settled(PhysicsSettings(model="v50", lift_time=0.02)), solver, False, direct)
    sim = _rise(_settled(PhysicsSettings(model="v50", lift_time=0.02)), solver, True, smooth)
    assert direct.lifted or direct.cop_margin == -math.inf  # the feet leave the floor
    assert not smooth.lifted and smooth.cop_margin > 0.02
    assert sim.fallen is None
    assert np.linalg.norm(sim.measured_com() - (0.012, -0.05, 0.223)) < 1e-3


def test_support_change_weight_shift_lift_and_landing(solver):
    sim = _settled()
    left = StanceSpec("planted", "left", (0.0, -0.1, 0.02), 0.0)
    watch, state = Watch(), ReferenceState.at_rest(sim.measured_com())
    motion = plan_stance_change(solver, state, DOUBLE, left, (0.01, -0.01, 0.2), (0.0, 0.0), upper_body=UPPER)
    result = play(sim, solver, motion, 0.5, None, watch)
    left_force, right_force = sim.foot_forces()
    assert right_force == 0.0 and left_force > 0.95 * sim.weight  # the right foot is off the floor
    back = plan_stance_change(solver, motion.segments[-1].end_state(), left, DOUBLE, (0.01, -0.05, 0.2),
                              (0.0, 0.0), initial=result, upper_body=UPPER)
    play(sim, solver, back, 0.8, result, watch)
    assert sim.fallen is None and not watch.lifted and not sim.slips
    left_force, right_force = sim.foot_forces()
    assert min(left_force, right_force) > 0.3 * sim.weight  # both feet bear weight again
    assert np.linalg.norm(sim.measured_com() - (0.01, -0.05, 0.2)) < 1e-3
