"""Stance-mode verdicts without iterating: ``stance_verdict`` refuses only stances a
reference search written here cannot find a posture for either, never refuses a stance
built around a posture, and every witness it hands back is a posture of the stance."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError
from nao_com_ik_ros.kinematics.rotations import rpy_entries
from nao_com_ik_ros.solver.stances.planted_surface import YAW_TOLERANCE, PostureSurface
from nao_com_ik_ros.solver.stances.stance_postures import StancePostures
from nao_com_ik_ros.solver.stances.stance_spec import stance_spec
from nao_com_ik_ros.solver.verdicts.stance_feasibility import sample_postures
from nao_com_ik_ros.bench.stance_refusal_check import random_request

from helpers_solver import soles_overlap_in
from test_stance_impossible import _random_postures

SOLVER = ComIkSolver(model="v40")
MODES = SOLVER.stance_modes
SM = MODES.sm
VERDICTS = MODES.verdicts


def _spec(kw):
    return stance_spec(kw["feet"], kw.get("support", "double"), kw.get("ankle_distance"), kw.get("other_ankle"),
                       kw.get("other_foot_yaw"))


def _postures(com, rpy, kw) -> StancePostures:
    """The postures of a request's stance (planted; free feet: evaluated at the torso's yaw
    and the solver's HipYawPitch)."""
    spec = _spec(kw)
    return StancePostures(SM, rpy[0], rpy[1], spec.ankles, spec.foot_yaw_targets, SM.fixed_moment(None), com)


def _is_posture(ps: StancePostures, ev) -> bool:
    """Inside every limit, and both feet's yaws held."""
    if ev is None or not ev.feasible:
        return False
    joints = ps.joint_positions(ev)
    for name, value in joints.items():
        joint = SOLVER.model.joints[name]
        if not (joint.lower <= value <= joint.upper and math.isfinite(value)):
            return False
    return max(abs(e) for e in ps.yaw_error(ev)) <= YAW_TOLERANCE


def _reference_search(com, rpy, kw, rng: np.random.Generator, samples: int = 1500) -> bool:
    """Whether a posture of the request's stance exists, by brute force independent of the
    samplers under test: random joint angles of one leg inside its limits (the flat sole's
    ankle angles from them, as in ``test_stance_impossible._random_postures``; planted: at a
    random ψ and h) give a torso position; planted, ψ and h are completed there; then
    projection steps from the twelve least violating positions (free feet: the paper
    mode's ``TorsoSpace`` evaluates and projects)."""
    ps = _postures(com, rpy, kw)
    planted = kw["feet"] == "planted"
    surface = PostureSurface(ps)
    if not planted:
        space = SOLVER.paper.space
        stance = space.stance((0.0, 0.0, 0.0), rpy_entries(*rpy), _spec(kw).ankles, SOLVER.paper.zero_pose_moment)
    tried = []
    p0 = (0.0, 0.0, 0.25)
    for i in range(samples):
        side = i % 2
        leg = SM.legs[side]
        lo, hi = leg.lower, leg.upper
        if planted:
            psi = 0.5 * sum(ps.yaw_targets) + (float(rng.normal(0.0, 0.5)) if rng.random() < 0.7 else
                                               float(rng.uniform(-math.pi, math.pi)))
            h = float(rng.normal(0.0, 0.1)) if rng.random() < 0.6 else float(rng.uniform(SM.hyp_lower, SM.hyp_upper))
        else:
            psi, h = rpy[2], SOLVER.hip_yaw_pitch
        frame = ps.evaluate((*p0, psi, h)).frames[side]
        r, k = float(rng.uniform(lo[0], hi[0])), float(rng.uniform(max(lo[2], 0.0), hi[2]))
        n0, n1, n2 = frame.n
        if not lo[4] <= -math.asin(max(-1.0, min(1.0, math.cos(r) * n1 + math.sin(r) * n2))) <= hi[4]:
            continue
        phi = math.atan2(n0, -math.sin(r) * n1 + math.cos(r) * n2)
        b_lo, b_hi = max(lo[1], phi - k - hi[3]), min(hi[1], phi - k - lo[3])
        if b_lo > b_hi:
            continue
        b = float(rng.uniform(b_lo, b_hi))
        l1, l2 = leg.thigh, leg.tibia
        s_ = math.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(k))
        alpha = b + math.atan2(l2 * math.sin(k), l1 + l2 * math.cos(k))
        rho = s_ * math.cos(alpha)
        v = np.array([-s_ * math.sin(alpha), rho * math.sin(r), -rho * math.cos(r)])
        p = tuple((np.array(frame.m).reshape(3, 3).T @ (np.array(frame.q) - v)).tolist())
        ev = surface.at(p, guess=(psi, h)) if planted else space.evaluate(stance, p)
        if ev.feasible:
            return True
        if ev.violation != math.inf:
            tried.append((ev.violation, ev))
    tried.sort(key=lambda item: item[0])
    if not planted:
        return any(space.project(stance, ev.p, 30) is not None for _, ev in tried[:12])
    return any(MODES.project(surface, ev, 30) is not None for _, ev in tried[:12])


def test_refusals_are_cross_checked_by_a_reference_search() -> None:
    """Random requests, half absurd: every stance the verdict refuses (proved or by the
    sampled check) has no posture the reference search can find."""
    rng = np.random.default_rng(21)
    refused = 0
    for i in range(150):
        com, rpy, kw = random_request(rng, i % 2 == 1)
        if kw["feet"] == "free":  # the paper's mode's: test_solve_refusals_are_cross_checked_by_a_reference_search
            continue
        verdict = VERDICTS.decide(_postures(com, rpy, kw))
        if verdict.impossible is None:
            continue
        refused += 1
        assert not _reference_search(com, rpy, kw, rng, 400 if verdict.proved else 1500), (i, rpy, kw,
                                                                                              verdict.impossible)
    assert refused >= 25  # the refusals were exercised


def test_witnesses_are_postures_of_the_stance() -> None:
    rng = np.random.default_rng(22)
    found = 0
    for i in range(120):
        com, rpy, kw = random_request(rng, i % 3 == 0)
        if kw["feet"] == "free":  # the paper's mode's stances: no planted witness
            continue
        ps = _postures(com, rpy, kw)
        ev = VERDICTS.witness(ps)
        if ev is not None:
            found += 1
            assert _is_posture(ps, ev), (rpy, kw)
            assert ev.p != () and all(math.isfinite(v) for v in ev.com)
    assert found >= 40


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2 ** 32 - 1))
def test_a_stance_built_around_a_posture_is_never_refused(seed: int) -> None:
    """A stance made from a posture that exists (the closed form run backwards, joints often
    at a limit): neither the proofs nor the sampled check refuse it."""
    for roll, pitch, ankles, planted, psi, h, yaws in _random_postures(np.random.default_rng(seed), 4):
        if not planted:
            # free feet are the paper's mode's: a full solve refuses about 6 in 10,000 such
            # stances (a posture only in a sliver at the joints' limits), so random draws would
            # fail now and then; test_stance_impossible checks 1,000 of them on fixed seeds
            continue
        ps = StancePostures(SM, roll, pitch, ankles, yaws, SM.fixed_moment(None), (0.0, 0.0, 0.2))
        verdict = VERDICTS.decide(ps)
        assert verdict.impossible is None, (roll, pitch, ankles, planted, psi, h, yaws, verdict.impossible)
        if verdict.posture is not None:
            assert _is_posture(ps, verdict.posture)


def test_a_witnessed_stance_is_solved_not_refused() -> None:
    """Requests whose stance the sampler witnesses: solve() returns a feasible posture for them
    (before the witnesses some were refused when the projections from the nominal torso
    position failed)."""
    rng = np.random.default_rng(23)
    solved = 0
    for i in range(400):  # many witnessed random stances have soles overlapping
        com, rpy, kw = random_request(rng, True)
        if kw["feet"] == "free":  # the paper's mode's witnesses: its joint-space samples that fit both legs
            space = SOLVER.paper.space
            stance = space.stance(com, rpy_entries(*rpy), _spec(kw).ankles, SOLVER.paper.zero_pose_moment)
            witnessed = len(sample_postures(space, stance).p) > 0
        else:
            witnessed = VERDICTS.witness(_postures(com, rpy, kw)) is not None
        if not witnessed or soles_overlap_in(rpy, kw):  # overlapping soles are refused
            continue
        try:
            result = SOLVER.solve(com, rpy, **kw)
        except InfeasibleStanceError as error:  # pragma: no cover - the failure this test is for
            raise AssertionError(f"{rpy} {kw}: refused although a posture exists: {error}") from None
        solved += 1
        assert all(math.isfinite(v) for v in result.joint_positions.values())
    assert solved >= 10


def test_solve_refusals_are_cross_checked_by_a_reference_search() -> None:
    """The same through solve(): every InfeasibleStanceError, whichever way it was reached
    (proved, sampled, zoomed in, or the projections after an undecided verdict), is a
    stance the reference search cannot find a posture for either, and names a field."""
    rng = np.random.default_rng(31)
    refused = 0
    for i in range(60):
        com, rpy, kw = random_request(rng, i % 2 == 1)
        try:
            SOLVER.solve(com, rpy, **kw)
            continue
        except InfeasibleStanceError as error:
            assert error.field in {"other_ankle", "ankle_distance", "torso_rpy", "other_foot_yaw"}
            if soles_overlap_in(rpy, kw):  # refused for the soles alone, whatever the legs could do
                assert "soles overlap" in str(error) and error.field in {"other_ankle", "ankle_distance", "other_foot_yaw"}
                continue
        refused += 1
        assert not _reference_search(com, rpy, kw, rng, 800), (i, rpy, kw)
    assert refused >= 15
