"""Impossible stances: the geometric proofs of ``stance_mode_feasibility`` never refuse a
planted stance that has a posture, a free-feet stance with a posture is solved, refusals
name the field the projections would have named, and a refused request raises
InfeasibleStanceError, a ValueError naming the field."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.kinematics.rotations import rpy_entries
from nao_com_ik_ros.solver.verdicts.stance_mode_feasibility import StanceGeometry
from nao_com_ik_ros.solver.stances.stance_postures import StancePostures
from nao_com_ik_ros.solver.stances.stance_spec import stance_spec

from helpers_solver import soles_overlap_in

SOLVER = ComIkSolver(model="v40")
MODES = SOLVER.stance_modes
SM = MODES.sm
STANCE_FIELDS = {"other_ankle", "ankle_distance", "torso_rpy", "other_foot_yaw"}


def _random_postures(rng: np.random.Generator, count: int):
    """Stances built around postures that exist, by the closed form run backwards: a random
    torso orientation and HipYawPitch, each leg's hip roll, knee and hip pitch (often at a
    limit), the flat sole's ankle roll and pitch from those (kept when inside their limits),
    the ankles where that puts them; planted, the feet's yaws there are the stance's (free
    feet: HipYawPitch the solver's, 0)."""
    found = 0
    legs = SM.legs
    while found < count:
        planted = bool(rng.random() < 0.6)
        roll, pitch = (rng.uniform(-math.pi, math.pi, 2) if rng.random() < 0.5 else rng.normal(0.0, 0.4, 2)).tolist()
        psi = float(rng.uniform(-math.pi, math.pi))
        h = float(rng.uniform(SM.hyp_lower, SM.hyp_upper)) if planted else SOLVER.hip_yaw_pitch
        probe = StancePostures(SM, roll, pitch, ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), (0.0, 0.0),
                               SM.fixed_moment(None), (0.0, 0.0, 0.0))
        frames, _ = probe._frames(rpy_entries(roll, pitch, psi), h)  # both ankles at W's origin
        places = []
        for leg, frame in zip(legs, frames):
            hip = [-v for v in frame.q]  # the hip in P: the ankle at W's origin is at q = −hip
            lo, hi = leg.lower, leg.upper

            def pick(j: int) -> float:
                low = max(lo[j], 0.0) if j == 2 else lo[j]
                u = rng.random()
                return low + 1e-7 if u < 0.15 else hi[j] - 1e-7 if u < 0.3 else float(rng.uniform(low, hi[j]))

            r, k, b = pick(0), pick(2), pick(1)
            n0, n1, n2 = frame.n
            ankle_roll = -math.asin(max(-1.0, min(1.0, math.cos(r) * n1 + math.sin(r) * n2)))
            ankle_pitch = math.atan2(n0, -math.sin(r) * n1 + math.cos(r) * n2) - b - k
            l1, l2 = leg.thigh, leg.tibia
            s = math.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * math.cos(k))
            alpha = b + math.atan2(l2 * math.sin(k), l1 + l2 * math.cos(k))
            if not (lo[4] < ankle_roll < hi[4] and lo[3] < ankle_pitch < hi[3] and math.cos(alpha) > 0.0):
                break
            rho = s * math.cos(alpha)
            v = np.array([-s * math.sin(alpha) + hip[0], rho * math.sin(r) + hip[1], -rho * math.cos(r) + hip[2]])
            places.append(np.array(frame.m).reshape(3, 3).T @ v)  # the ankle from the torso origin, in W
        else:
            p = -places[0]
            ankles = ((0.0, 0.0, 0.0), tuple((p + places[1]).tolist()))
            ps = StancePostures(SM, roll, pitch, ankles, (0.0, 0.0), SM.fixed_moment(None), (0.0, 0.0, 0.0))
            ev = ps.evaluate(tuple(p.tolist()) + (psi, h))
            if ev.feasible:
                found += 1
                yield roll, pitch, ankles, planted, psi, h, ev.yaw


def free_stance_request(roll: float, pitch: float, ankles, psi: float) -> tuple:
    """A free-feet stance of ``_random_postures`` as a request's (torso_rpy, stance keywords):
    W's origin at the left ankle, or at the right one where the left is the higher."""
    left, right = np.array(ankles[0]), np.array(ankles[1])
    if right[2] == left[2]:
        kw = dict(support="double", other_ankle=tuple((right - left).tolist()))
    elif right[2] > left[2]:
        kw = dict(support="left", other_ankle=tuple((right - left).tolist()))
    else:
        kw = dict(support="right", other_ankle=tuple((left - right).tolist()))
    return (roll, pitch, psi), dict(feet="free", **kw)


def test_no_stance_with_a_posture_is_refused() -> None:
    """Planted: the geometry's proofs never refuse the stance; free feet: a solve for the
    posture's own COM does not refuse it either (unless its soles overlap)."""
    geometry = StanceGeometry(SM)
    refused, free = [], 0
    for roll, pitch, ankles, planted, psi, h, yaws in _random_postures(np.random.default_rng(4), 3000):
        if planted:
            if geometry.impossible(roll, pitch, ankles, yaws) is not None:
                refused.append((roll, pitch, ankles, yaws))
            continue
        rpy, kw = free_stance_request(roll, pitch, ankles, psi)
        try:
            if soles_overlap_in(rpy, kw):
                continue
        except InvalidInputError:  # the ankles on top of each other: not a stance at all
            continue
        free += 1
        try:
            SOLVER.solve((0.0, 0.0, 0.2), rpy, **kw)
        except InfeasibleStanceError as error:
            refused.append((rpy, kw, str(error)))
    assert refused == []
    assert free > 500


def _requests(rng: np.random.Generator, count: int):
    """Random stance-mode requests, many absurd: roll/pitch ±π, ankles 1 mm–1 m apart,
    other_ankle offsets (lifted in single support), other_foot_yaw, planted and free feet."""
    out = []
    while len(out) < count:
        feet = "planted" if rng.random() < 0.6 else "free"
        support = str(rng.choice(["double", "left", "right"]))
        d = float(np.exp(rng.uniform(math.log(1e-3), 0.0)))
        sign = 1.0 if support == "right" else -1.0
        kw = {"feet": feet, "support": support}
        if rng.random() < 0.5 and not (feet == "free" and support == "double"):
            kw["ankle_distance"] = d
        else:
            angle = float(rng.normal(0.0, 0.5))
            z = float(rng.uniform(0.0, 0.2)) if support != "double" and rng.random() < 0.6 else 0.0
            kw["other_ankle"] = (d * math.sin(angle) + (0.01 if support == "double" and feet == "free" else 0.0),
                                 sign * d * math.cos(angle), z)
        if feet == "planted" and rng.random() < 0.5:
            kw["other_foot_yaw"] = float(rng.uniform(-math.pi, math.pi))
        rpy = tuple(rng.uniform(-math.pi, math.pi, 2).tolist())
        if feet == "free":
            rpy += (float(rng.normal(0.0, 0.3)),)
        out.append(((0.0, sign * d / 2.0, 0.2), rpy, kw))
    return out


def _verdict(com, rpy, kw):
    try:
        result = SOLVER.solve(com, rpy, **kw)
    except InfeasibleStanceError as error:
        assert isinstance(error, ValueError)
        assert error.field in STANCE_FIELDS
        return error.field, None
    return "posture", result


def test_proved_verdicts_name_the_field_the_projections_name(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every request answered both ways: with the geometric proofs and the sampled check, and
    with every refusal before the projections switched off (witnesses and projections alone
    decide): the same verdict and field."""
    requests = _requests(np.random.default_rng(12), 150)
    with_proofs = [_verdict(*r)[0] for r in requests]
    monkeypatch.setattr(MODES.verdicts, "proofs", False)
    without = [_verdict(*r)[0] for r in requests]
    assert with_proofs == without
    assert sum(v != "posture" for v in with_proofs) >= 70  # mostly impossible: the proofs were exercised


def test_proved_impossible_stances_raise_naming_the_field() -> None:
    cases = [  # (request, field): each refused by the geometry, before any projection
        (((0.0, -0.2, 0.2), (0.0, 0.1), dict(feet="planted", ankle_distance=0.4)), "ankle_distance"),
        (((0.0, -0.2, 0.2), (0.3, 0.0), dict(feet="planted", other_ankle=(0.05, -0.45, 0.0))), "other_ankle"),
        (((0.0, -0.05, 0.2), (1.5, 0.0), dict(feet="planted", ankle_distance=0.1)), "torso_rpy"),
        (((0.0, -0.05, 0.2), (0.0, 0.0, 0.0), dict(feet="free", support="left",
                                                    other_ankle=(0.0, -0.1, 0.45))), "other_ankle"),
        (((0.0, -0.05, 0.2), (1.4, 0.0, 0.0), dict(feet="free", support="left", ankle_distance=0.1)), "torso_rpy"),
    ]
    for (com, rpy, kw), field in cases:
        spec = stance_spec(kw["feet"], kw.get("support", "double"), kw.get("ankle_distance"), kw.get("other_ankle"))
        if spec.feet == "planted":  # free feet: the paper's mode's sampled check refuses them
            assert MODES.geometry.impossible(rpy[0], rpy[1], spec.ankles, spec.foot_yaw_targets) is not None, (kw, rpy)
        with pytest.raises(InfeasibleStanceError) as info:
            SOLVER.solve(com, rpy, **kw)
        assert isinstance(info.value, ValueError)
        assert info.value.field == field, (kw, rpy, str(info.value))


def test_random_requests_give_a_posture_or_the_error() -> None:
    """Any random request: a feasible posture without NaN, or InfeasibleStanceError."""
    for com, rpy, kw in _requests(np.random.default_rng(5), 40):
        verdict, result = _verdict(com, rpy, kw)
        if result is not None:
            values = list(result.joint_positions.values())
            assert all(math.isfinite(v) for v in values)
            assert math.isfinite(result.com_error)
