"""The motion generator (motion/): quintic profile, ZMP bound, joint speeds, re-plans, T*."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES
from nao_com_ik_ros.motion import MotionLimits, MotionRefused, ReferenceState, plan_com_segment
from nao_com_ik_ros.motion.cart_table import PolygonBounds
from nao_com_ik_ros.motion.com_planner import stance_polygon
from nao_com_ik_ros.motion.path_ik import solve_samples, velocity_limits
from nao_com_ik_ros.motion.quintic import Quintic
from nao_com_ik_ros.motion.support_sequence import plan_stance_change
from nao_com_ik_ros.sim.servo_model import STAND_POSTURE
from nao_com_ik_ros.solver.stance_spec import StanceSpec

UPPER = {n: STAND_POSTURE.get(n, 0.0) for n in UPPER_BODY_JOINT_NAMES}
DOUBLE = StanceSpec("planted", "double", (0.0, -0.1, 0.0), 0.0)


@pytest.fixture(scope="module")
def solver():
    return ComIkSolver(model="v50", tolerance=1e-5)


def test_quintic_meets_its_boundary_conditions():
    q = Quintic([0.0, 1.0], [0.3, -0.2], [1.0, 0.5], [0.05, 0.9], 0.7)
    p, v, a = q.evaluate([0.0, 0.7, 2.0])
    np.testing.assert_allclose(p[0], [0.0, 1.0]); np.testing.assert_allclose(v[0], [0.3, -0.2])
    np.testing.assert_allclose(a[0], [1.0, 0.5])
    np.testing.assert_allclose(p[1], [0.05, 0.9], atol=1e-12)
    np.testing.assert_allclose(v[1], 0.0, atol=1e-9); np.testing.assert_allclose(a[1], 0.0, atol=1e-8)
    np.testing.assert_allclose(p[2], [0.05, 0.9])  # held after the end
    rest = Quintic([0.0], [0.0], [0.0], [1.0], 1.0)
    _, v, a = rest.evaluate(np.linspace(0, 1, 2001))
    assert v.max() == pytest.approx(1.875, rel=1e-6)
    assert np.abs(a).max() == pytest.approx(10 / math.sqrt(3), rel=1e-4)


def _random_targets(n, seed):
    rng = np.random.default_rng(seed)
    return [((rng.uniform(-0.02, 0.05), rng.uniform(-0.08, -0.02), rng.uniform(0.175, 0.225)),
             (rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.15))) for _ in range(n)]


def test_zmp_and_joint_speeds_stay_bounded_on_the_samples(solver):
    """Rest-to-rest moves between random targets: on 1 kHz samples the ZMP (as checked, with
    its excursion allowance) stays zmp_margin inside the polygon, and on IK solutions at
    100 Hz every leg joint stays under velocity_fraction of its limit (2 % for sampling)."""
    limits = MotionLimits()
    bounds = PolygonBounds(stance_polygon(DOUBLE, "v50"))
    vlimits = velocity_limits(solver.model)
    state, result = ReferenceState.at_rest((0.012, -0.05, 0.22)), None
    for target, rpy in _random_targets(6, 7):
        segment = plan_com_segment(solver, state, target, rpy, DOUBLE, limits, result, UPPER)
        times = np.arange(0.0, segment.duration + 1e-3, 1e-3)
        p, v, a = segment.com_profile.evaluate(times)
        zmp = segment.zmp_at(times, p, a)
        checked = p[:, :2] + limits.zmp_excursion_factor * (zmp - p[:, :2])
        assert bounds.margins(checked).min() >= segment.report["zmp_margin_used"] - 1e-6
        assert segment.report["zmp_margin_used"] == pytest.approx(limits.zmp_margin)
        ticks = np.arange(0.0, segment.duration + 0.01, 0.01)
        samples = segment.sample(ticks)
        results = solve_samples(solver, samples.com, samples.torso_rpy, samples.other_ankle, DOUBLE,
                                result, UPPER)
        q = np.array([[r.joint_positions[n] for n in LEG_JOINT_NAMES] for r in results])
        speeds = np.abs(np.diff(q, axis=0)) / 0.01
        assert (speeds / vlimits).max() <= limits.velocity_fraction * 1.02
        assert all(r.converged for r in results)
        state, result = segment.end_state(), segment.report["end_result"]


def test_duration_is_within_the_stated_factor_of_the_time_optimal_bound(solver):
    """Where the ZMP binds, T ≤ 1.5·T* (the quintic's own factor is √(5.774/4) = 1.20)."""
    ratios = []
    limits = MotionLimits(velocity_fraction=1.0)  # let the ZMP bind
    for start, target in (((0.0, -0.05, 0.2), (0.05, -0.05, 0.2)), ((0.03, -0.03, 0.2), (-0.03, -0.07, 0.2)),
                          ((0.01, -0.08, 0.19), (0.01, -0.02, 0.19))):
        segment = plan_com_segment(solver, ReferenceState.at_rest(start), target, (0.0, 0.0), DOUBLE, limits,
                                   None, UPPER)
        if segment.report["binding"] == "zmp":
            ratios.append(segment.report["ratio_to_t_star"])
    assert ratios, "the ZMP bound bound nowhere"
    assert max(ratios) <= 1.5 and min(ratios) >= 1.0


def test_replanning_mid_motion_keeps_velocity_and_acceleration_continuous(solver):
    first = plan_com_segment(solver, ReferenceState.at_rest((0.01, -0.05, 0.21)), (0.04, -0.04, 0.2),
                             (0.05, 0.1), DOUBLE, upper_body=UPPER)
    t = 0.4 * first.duration
    state = first.state_at(t)
    assert np.linalg.norm(state.velocity) > 0.01
    second = plan_com_segment(solver, state, (0.0, -0.07, 0.19), (0.0, 0.0), DOUBLE, upper_body=UPPER)
    p1, v1, a1 = (x[0] for x in first.com_profile.evaluate(t))
    p2, v2, a2 = (x[0] for x in second.com_profile.evaluate(0.0))
    np.testing.assert_allclose(p2, p1, atol=1e-12)
    np.testing.assert_allclose(v2, v1, atol=1e-12)
    np.testing.assert_allclose(a2, a1, atol=1e-12)
    # the torso's rotation rate carries over too
    r1 = (first.rotation_at(t + 1e-4) - first.rotation_at(t - 1e-4)) / 2e-4
    r2 = (second.rotation_at(1e-4) - second.rotation_at(0.0)) / 1e-4
    np.testing.assert_allclose(r2, r1, atol=2e-3)
    # the second plan's ZMP keeps its bound too
    bounds = PolygonBounds(stance_polygon(DOUBLE, "v50"))
    times = np.linspace(0.0, second.duration, 500)
    p, _, a = second.com_profile.evaluate(times)
    assert bounds.margins(second.zmp_at(times, p, a)).min() > 0.0


def test_unreachable_target_goes_to_the_closest_feasible_com_and_unstable_target_is_refused(solver):
    start = ReferenceState.at_rest((0.01, -0.05, 0.2))
    segment = plan_com_segment(solver, start, (0.01, -0.05, 0.35), (0.0, 0.0), DOUBLE, upper_body=UPPER)
    assert segment.report["retargeted"]
    assert segment.target[2] < 0.26  # the legs' full stretch, not the target
    with pytest.raises(MotionRefused) as info:
        plan_com_segment(solver, start, (0.2, -0.05, 0.2), (0.0, 0.0), DOUBLE, upper_body=UPPER)
    assert info.value.field == "target_com" and "support polygon" in str(info.value)
    with pytest.raises(Exception) as info:
        MotionLimits(zmp_margin=-1.0).validate()
    assert info.value.field == "zmp_margin"


def test_support_change_is_weight_shift_then_lift_and_back_is_land_then_com(solver):
    left = StanceSpec("planted", "left", (0.0, -0.1, 0.02), 0.0)
    start = ReferenceState.at_rest((0.01, -0.05, 0.2))
    seq = plan_stance_change(solver, start, DOUBLE, left, (0.01, -0.05, 0.2), (0.0, 0.0), upper_body=UPPER)
    kinds = [(s.kind, s.stance.support) for s in seq.segments]
    assert kinds[0] == ("com", "double") and kinds[1] == ("swing", "left")
    shift = seq.segments[0].target
    foot = PolygonBounds(stance_polygon(StanceSpec("planted", "left", (0, -0.1, 0.02), 0.0), "v50"))
    assert foot.margins(shift[:2]) >= MotionLimits().zmp_margin + MotionLimits().min_support_margin - 1e-9
    assert seq.at(seq.duration).stance.other_ankle == pytest.approx((0.0, -0.1, 0.02))
    back = plan_stance_change(solver, seq.segments[-1].end_state(), left, DOUBLE, (0.01, -0.05, 0.2),
                              (0.0, 0.0), upper_body=UPPER)
    assert [(s.kind, s.stance.support) for s in back.segments] == [("swing", "left"), ("com", "double")]
    # right support: W moves to the right ankle
    right = StanceSpec("planted", "right", (0.0, 0.1, 0.02), 0.0)
    seq = plan_stance_change(solver, start, DOUBLE, right, (0.01, 0.05, 0.2), (0.0, 0.0), upper_body=UPPER)
    assert seq.segments[0].target[1] < -0.05  # over the right foot, in the double-support W
    assert seq.segments[1].start.com[1] == pytest.approx(seq.segments[0].target[1] + 0.1)
    # a wider stance while both feet bear weight is a step: shift, lift, move, land, COM
    wide = StanceSpec("planted", "double", (0.0, -0.14, 0.0), 0.0)
    seq = plan_stance_change(solver, start, DOUBLE, wide, (0.01, -0.07, 0.2), (0.0, 0.0), upper_body=UPPER)
    assert [s.kind for s in seq.segments] == ["com", "swing", "swing", "swing", "com"]
    assert max(s.end_other_ankle[2] for s in seq.segments) == pytest.approx(MotionLimits().swing_height)
    with pytest.raises(MotionRefused):
        plan_stance_change(solver, start, DOUBLE, wide, (0.01, -0.07, 0.2), (0.0, 0.0), upper_body=UPPER,
                           allow_steps=False)
