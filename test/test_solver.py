"""ComIkSolver: the paper's cases, convergence on random reachable targets, feasibility of
every output, invalid input, warm starts, budgets, the upper body, model versions."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers_solver import (PAPER_INPUTS, assert_feasible_result, effective_upper_body,
                            paper_to_w_reference, random_reachable_targets)
from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError, SolveStatus
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support, com_in_torso
from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.solver.paper_cases import PAPER_CASES, paper_to_w

TOLERANCE = 5e-4


@pytest.fixture(scope="module")
def solver():
    return ComIkSolver("v50")


def paper(name):
    com, rpy, d = paper_to_w(PAPER_CASES[name])
    return np.asarray(com, dtype=float), tuple(rpy), float(d)


# --------------------------------------------------------------------------- the paper's cases

def test_paper_cases_map_into_w_as_design_says():
    assert set(PAPER_CASES) == set("ABCDE")
    for name, inputs in PAPER_INPUTS.items():
        assert tuple(PAPER_CASES[name]) == inputs
        com, rpy, d = paper(name)
        ref_com, ref_rpy, ref_d = paper_to_w_reference(*inputs)
        np.testing.assert_allclose(com, ref_com, atol=1e-15)
        assert rpy == pytest.approx(ref_rpy, abs=1e-15) and d == pytest.approx(ref_d)
    com, rpy, d = paper("D")
    np.testing.assert_allclose(com, [0.0, -0.15, 0.2], atol=1e-15)
    assert rpy == pytest.approx((0.0, -0.4, 0.2)) and d == pytest.approx(0.2)


@pytest.mark.parametrize("name", "ABC")
def test_paper_cases_a_to_c_converge_within_ten_passes(solver, name):
    com, rpy, d = paper(name)
    r = solver.solve(com, rpy, d)
    assert r.status == SolveStatus.CONVERGED and r.status == "converged" and r.converged
    assert r.com_error <= 0.5e-3 and r.iterations <= 10
    assert r.error_history[-1] == pytest.approx(r.com_error)
    assert r.binding_joint is None
    assert_feasible_result(solver, r, rpy, d)


def test_paper_cases_a_to_c_look_like_table_1(solver):
    """Qualitative only (the paper's masses differ): upright torso and a centred target give
    mirror-symmetric legs; knees within 10° of Table 1; hip and ankle pitch signs agree."""
    from nao_com_ik_ros.solver.paper_cases import PAPER_TABLE_1

    for name in "ABC":
        q = {k: math.degrees(v) for k, v in solver.solve(*paper(name)).joint_positions.items()}
        table = PAPER_TABLE_1[name]
        for side in "LR":
            assert q[side + "KneePitch"] == pytest.approx(table[side + "KneePitch"], abs=10.0)
            assert q[side + "HipPitch"] < 0 and q[side + "AnklePitch"] < 0
        for joint in ("HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"):
            assert q["L" + joint] == pytest.approx(q["R" + joint], abs=1e-6)  # a parallelogram
        assert q["LAnkleRoll"] == pytest.approx(-q["LHipRoll"], abs=1e-6)  # torso upright in roll
    b = solver.solve(*paper("B")).joint_positions
    assert b["LHipRoll"] < 0 < b["LAnkleRoll"]  # the COM moved to the robot's left: as Table 1


def test_paper_case_d_is_unreachable_at_the_ankle_roll_limit(solver):
    com, rpy, d = paper("D")
    r = solver.solve(com, rpy, d)
    assert r.status == SolveStatus.UNREACHABLE and r.status == "unreachable"
    assert r.binding_joint == "LAnkleRoll"
    assert "LAnkleRoll" in r.reason
    lower = solver.model.joints["LAnkleRoll"].lower
    assert r.joint_positions["LAnkleRoll"] == pytest.approx(lower, abs=1e-5)
    assert r.com_error > TOLERANCE
    assert_feasible_result(solver, r, rpy, d)


def test_paper_case_e_is_unreachable(solver):
    com, rpy, d = paper("E")
    r = solver.solve(com, rpy, d)
    assert r.status == "unreachable"
    assert r.binding_joint is not None
    assert r.binding_joint in r.reason or "leg" in r.reason
    assert r.com_error > 0.01
    assert_feasible_result(solver, r, rpy, d)


@pytest.mark.parametrize("version", ["v33", "v40", "v50"])
def test_every_model_version_solves_the_paper_cases(version):
    s = ComIkSolver(model=version)
    for name in "ABC":
        com, rpy, d = paper(name)
        r = s.solve(com, rpy, d)
        assert r.converged and r.iterations <= 10, (version, name, r.reason)
        assert r.model == version
        assert_feasible_result(s, r, rpy, d)
    for name in "DE":
        com, rpy, d = paper(name)
        r = s.solve(com, rpy, d)
        assert r.status == "unreachable", (version, name, r.reason)
        assert_feasible_result(s, r, rpy, d)


# --------------------------------------------------------------------------- random reachable

def test_converges_on_random_reachable_targets(solver):
    """≥ 99.5 % of 600 reachable targets (made by FK) converge to 0.5 mm from the default
    start; every output is feasible; few passes."""
    targets = random_reachable_targets(600, seed=2024)
    passes, failures = [], []
    for t in targets:
        r = solver.solve(t.com, t.torso_rpy, t.ankle_distance)
        assert_feasible_result(solver, r, t.torso_rpy, t.ankle_distance)
        passes.append(r.iterations)
        if not r.converged:
            failures.append((t.com.tolist(), t.torso_rpy, t.ankle_distance, str(r.status), r.com_error))
        else:
            assert r.com_error <= TOLERANCE
    rate = 1 - len(failures) / len(targets)
    print(f"\nconverged {rate:.2%}; passes median {np.median(passes)}, p95 {np.percentile(passes, 95)}, "
          f"max {max(passes)}")
    assert rate >= 0.995, failures[:5]
    assert np.median(passes) <= 4
    assert np.percentile(passes, 99) <= 10


@pytest.mark.parametrize("version", ["v33", "v40"])
def test_converges_on_random_reachable_targets_other_versions(version):
    s = ComIkSolver(version)
    targets = random_reachable_targets(150, seed=7, model=version)
    converged = 0
    for t in targets:
        r = s.solve(t.com, t.torso_rpy, t.ankle_distance)
        assert_feasible_result(s, r, t.torso_rpy, t.ankle_distance)
        converged += r.converged
    assert converged >= 0.99 * len(targets)


@pytest.mark.parametrize("hip_yaw_pitch", [-0.3, 0.2])
def test_converges_with_a_fixed_nonzero_hip_yaw_pitch(hip_yaw_pitch):
    s = ComIkSolver(hip_yaw_pitch=hip_yaw_pitch)
    targets = random_reachable_targets(150, seed=9, hip_yaw_pitch=hip_yaw_pitch)
    converged = 0
    for t in targets:
        r = s.solve(t.com, t.torso_rpy, t.ankle_distance)
        assert_feasible_result(s, r, t.torso_rpy, t.ankle_distance)
        assert r.joint_positions["LHipYawPitch"] == hip_yaw_pitch
        converged += r.converged
    assert converged >= 0.99 * len(targets)


def test_tighter_tolerance_is_met():
    s = ComIkSolver(tolerance=1e-6)
    for t in random_reachable_targets(30, seed=12):
        r = s.solve(t.com, t.torso_rpy, t.ankle_distance)
        assert r.converged and r.com_error <= 1e-6
        assert_feasible_result(s, r, t.torso_rpy, t.ankle_distance)


# --------------------------------------------------------------------------- unreachable

def test_unreachable_targets_give_feasible_postures(solver):
    rng = np.random.default_rng(5)
    statuses = set()
    for t in random_reachable_targets(40, seed=13):
        offset = rng.normal(size=3)
        offset *= 0.12 / np.linalg.norm(offset)
        r = solver.solve(t.com + offset, t.torso_rpy, t.ankle_distance)
        assert_feasible_result(solver, r, t.torso_rpy, t.ankle_distance)
        statuses.add(str(r.status))
        if r.status == "unreachable":
            assert r.com_error > TOLERANCE
    assert "unreachable" in statuses


def test_unreachable_result_is_no_farther_than_a_known_feasible_posture(solver):
    """an unreachable target gets "the feasible posture whose COM is closest". The
    posture a target was displaced from is feasible, so the result must be at least as close.
    (A local optimum is forgivable by a hair, not by centimetres.)"""
    rng = np.random.default_rng(0)
    worse = []
    for t in random_reachable_targets(300, seed=3):
        offset = rng.normal(size=3)
        offset *= rng.uniform(0.01, 0.15) / np.linalg.norm(offset)
        r = solver.solve(t.com + offset, t.torso_rpy, t.ankle_distance)
        known = float(np.linalg.norm(offset))
        if r.com_error > known + 1e-3:
            worse.append(((t.com + offset).round(6).tolist(), tuple(round(v, 6) for v in t.torso_rpy),
                          round(t.ankle_distance, 6), round(known, 4), round(r.com_error, 4)))
    assert not worse, f"{len(worse)} results farther than a known feasible posture: {worse[:3]}"


#: (com, torso_rpy, d, error of a known feasible posture): inputs the test above once caught
#: the solver on (results 7 cm farther than the known posture), kept as regressions.
CLOSEST_REGRESSIONS = [
    ((0.025041, 0.02503, 0.267564), (-0.17112, 0.250376, 0.077065), 0.100801, 0.0717),
    ((-0.013512, -0.039637, 0.292156), (0.163794, -0.098711, 0.268081), 0.084273, 0.0554),
]


@pytest.mark.parametrize("com,rpy,d,known", CLOSEST_REGRESSIONS)
def test_unreachable_regressions_find_the_closer_posture(solver, com, rpy, d, known):
    r = solver.solve(com, rpy, d)
    assert_feasible_result(solver, r, rpy, d)
    assert r.com_error <= known + 1e-3, r.reason


# --------------------------------------------------------------------------- invalid input

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("com", [(NAN, 0, 0.2), (0, INF, 0.2), (0, 0, -INF), (0, 0), (0, 0, 0.2, 0),
                                 [[0, 0, 0.2]], "abc", None, {"x": 1}, ("a", "b", "c"), ()])
def test_bad_com_is_rejected(solver, com):
    with pytest.raises(InvalidInputError) as info:
        solver.solve(com, (0, 0, 0), 0.1)
    assert info.value.field == "com" and isinstance(info.value, ValueError)
    assert str(info.value).startswith("com")


@pytest.mark.parametrize("rpy", [(NAN, 0, 0), (0, 0, INF), (0, 0), (0, 0, 0, 1), "rpy", None])
def test_bad_torso_rpy_is_rejected(solver, rpy):
    with pytest.raises(InvalidInputError) as info:
        solver.solve((0, -0.05, 0.2), rpy, 0.1)
    assert info.value.field == "torso_rpy"


@pytest.mark.parametrize("d", [0.0, -0.1, -1e-300, NAN, INF, -INF, "x", None, (0.1, 0.1)])
def test_bad_ankle_distance_is_rejected(solver, d):
    with pytest.raises(InvalidInputError) as info:
        solver.solve((0, -0.05, 0.2), (0, 0, 0), d)
    assert info.value.field == "ankle_distance"


@pytest.mark.parametrize("kwargs,field", [
    ({"model": "v60"}, "model"), ({"model": None}, "model"), ({"model": 50}, "model"),
    ({"model": "V50"}, "model"),
    ({"tolerance": 0.0}, "tolerance"), ({"tolerance": -1e-3}, "tolerance"),
    ({"tolerance": NAN}, "tolerance"), ({"tolerance": INF}, "tolerance"), ({"tolerance": "a"}, "tolerance"),
    ({"max_iterations": 0}, "max_iterations"), ({"max_iterations": -3}, "max_iterations"),
    ({"max_iterations": 2.5}, "max_iterations"), ({"max_iterations": True}, "max_iterations"),
    ({"max_iterations": "10"}, "max_iterations"), ({"max_iterations": None}, "max_iterations"),
    ({"hip_yaw_pitch": 2.0}, "hip_yaw_pitch"), ({"hip_yaw_pitch": -1.2}, "hip_yaw_pitch"),
    ({"hip_yaw_pitch": NAN}, "hip_yaw_pitch"), ({"hip_yaw_pitch": "0"}, "hip_yaw_pitch"),
])
def test_bad_solver_options_are_rejected(kwargs, field):
    with pytest.raises(InvalidInputError) as info:
        ComIkSolver(**kwargs)
    assert info.value.field == field and isinstance(info.value, ValueError)


@pytest.mark.parametrize("kwargs,field", [
    ({"max_iterations": 0}, "max_iterations"), ({"max_iterations": 1.0}, "max_iterations"),
    ({"time_budget": 0.0}, "time_budget"), ({"time_budget": -1.0}, "time_budget"),
    ({"time_budget": NAN}, "time_budget"),
    ({"initial": "zero"}, "initial"), ({"initial": {"LFoo": 0.0}}, "initial"),
    ({"initial": {"LKneePitch": NAN}}, "initial"),
    ({"upper_body": {"LFoo": 0.0}}, "upper_body"), ({"upper_body": {"LShoulderPitch": NAN}}, "upper_body"),
])
def test_bad_solve_options_are_rejected(solver, kwargs, field):
    with pytest.raises(InvalidInputError) as info:
        solver.solve((0, -0.05, 0.2), (0, 0, 0), 0.1, **kwargs)
    assert info.value.field == field


@pytest.mark.parametrize("rpy,d,field", [((0, 0, 0), 0.5, "ankle_distance"), ((0, 0, 0), 1e6, "ankle_distance"),
                                         ((3.0, 0, 0), 0.1, "torso_rpy"), ((0, 0, 3.1), 0.1, "torso_rpy")])
def test_no_double_support_posture_at_all_raises_infeasible_stance(solver, rpy, d, field):
    with pytest.raises(InfeasibleStanceError) as info:
        solver.solve((0, -d / 2, 0.2), rpy, d)
    assert info.value.field == field
    assert isinstance(info.value, InvalidInputError) and isinstance(info.value, ValueError)


# --------------------------------------------------------------------------- warm start, budgets

def test_warm_start_converges_in_at_most_two_passes(solver):
    com, rpy, d = paper("A")
    previous = solver.solve(com, rpy, d)
    rng = np.random.default_rng(8)
    for _ in range(60):  # a random walk of 1–3 mm steps
        com = com + rng.normal(size=3) * 1e-3
        r = solver.solve(com, rpy, d, initial=previous)
        assert r.converged and r.iterations <= 2, r.error_history
        assert_feasible_result(solver, r, rpy, d)
        previous = r


def test_warm_start_from_joint_angles(solver):
    com, rpy, d = paper("C")
    reference = solver.solve(com, rpy, d)
    r = solver.solve(com + 0.002, rpy, d, initial=dict(reference.joint_positions))
    assert r.converged
    assert_feasible_result(solver, r, rpy, d)
    r = solver.solve(com, rpy, d, initial={"LKneePitch": 1.0, "RKneePitch": 1.0})
    assert r.converged
    assert_feasible_result(solver, r, rpy, d)


def test_warm_start_from_an_infeasible_previous_stance_still_works(solver):
    """A result for another orientation and ankle distance as the start of this solve."""
    a = solver.solve(*paper("A"))
    com, rpy, d = paper("C")
    r = solver.solve(com, rpy, 0.18, initial=a)
    assert_feasible_result(solver, r, rpy, 0.18)


def test_one_pass_budget(solver):
    t = random_reachable_targets(1, seed=21)[0]
    full = solver.solve(t.com, t.torso_rpy, t.ankle_distance)
    assert full.error_history[0] > TOLERANCE  # the first pass alone is not enough
    r = solver.solve(t.com, t.torso_rpy, t.ankle_distance, max_iterations=1)
    assert r.status == SolveStatus.MAX_ITERATIONS and r.status == "max_iterations"
    assert r.iterations == 1 and len(r.error_history) == 1
    assert_feasible_result(solver, r, t.torso_rpy, t.ankle_distance)
    s1 = ComIkSolver(max_iterations=1)
    r = s1.solve(t.com, t.torso_rpy, t.ankle_distance)
    assert r.status == "max_iterations" and r.iterations == 1
    assert_feasible_result(s1, r, t.torso_rpy, t.ankle_distance)
    # the budget also holds for unreachable targets
    com, rpy, d = paper("D")
    r = solver.solve(com, rpy, d, max_iterations=3)
    assert r.iterations <= 3 and r.status in ("max_iterations", "unreachable")
    assert_feasible_result(solver, r, rpy, d)


def test_time_budget(solver):
    t = random_reachable_targets(1, seed=21)[0]
    r = solver.solve(t.com, t.torso_rpy, t.ankle_distance, time_budget=1e-9)
    assert r.status == "max_iterations" and r.iterations >= 1
    assert_feasible_result(solver, r, t.torso_rpy, t.ankle_distance)
    com, rpy, d = paper("D")
    r = solver.solve(com, rpy, d, time_budget=1e-9)
    assert r.status == "max_iterations"
    assert_feasible_result(solver, r, rpy, d)
    r = solver.solve(t.com, t.torso_rpy, t.ankle_distance, time_budget=10.0)
    assert r.converged and 0.0 < r.solve_time < 10.0


# --------------------------------------------------------------------------- the upper body

ARMS = {"LShoulderPitch": -1.2, "LShoulderRoll": 0.9, "LElbowYaw": -1.0, "LElbowRoll": -1.2,
        "RShoulderPitch": 0.6, "RShoulderRoll": -0.3, "RElbowRoll": 1.1, "HeadYaw": 0.5, "HeadPitch": 0.3}


def test_upper_body_angles_shift_the_com_as_fk_says(solver):
    """Same torso position and legs, arms moved: the reported COM moves by exactly the FK
    difference of the arms; a full solve then compensates with the legs."""
    com, rpy, d = paper("A")
    base = solver.solve(com, rpy, d)
    moved = solver.solve(com, rpy, d, initial=base, upper_body=ARMS, max_iterations=1)
    np.testing.assert_array_equal(moved.torso_position, base.torso_position)
    assert moved.joint_positions == pytest.approx(base.joint_positions, abs=1e-15)
    legs = dict(base.joint_positions)
    shift = rpy_to_matrix(*rpy) @ (com_in_torso(solver.model, dict(effective_upper_body(solver.model, ARMS), **legs))
                                   - com_in_torso(solver.model, dict(effective_upper_body(solver.model), **legs)))
    assert np.linalg.norm(shift) > 5e-3  # the arms matter
    np.testing.assert_allclose(moved.com - base.com, shift, rtol=0, atol=1e-12)
    assert_feasible_result(solver, moved, rpy, d, upper_body=ARMS)

    r = solver.solve(com, rpy, d, upper_body=ARMS)
    assert r.converged
    assert_feasible_result(solver, r, rpy, d, upper_body=ARMS)
    assert max(abs(r.joint_positions[n] - base.joint_positions[n]) for n in LEG_JOINT_NAMES) > 0.01
    # FK with the arms, W recovered from the posture alone, agrees with the target
    joints = dict(ARMS, **r.joint_positions)
    assert np.linalg.norm(com_in_support(solver.model, joints) - com) <= TOLERANCE


def test_upper_body_leg_entries_are_ignored_for_the_legs(solver):
    com, rpy, d = paper("A")
    r = solver.solve(com, rpy, d, upper_body={"LKneePitch": 0.3, "HeadYaw": 0.2})
    assert r.converged
    assert_feasible_result(solver, r, rpy, d, upper_body={"HeadYaw": 0.2})


def test_default_upper_body_counts_the_arms_at_zero(solver):
    """arms and head at zero when no angles are given. The reported COM must then
    be the COM by FK of the returned leg angles with every other joint at 0 rad.
    (0 rad is outside the ElbowRoll limits ±[0.0349, 1.5446]; the solver once clamped the
    default elbows to ±2° and reported a COM 3.3 µm off the zero-arm posture.)"""
    for t in random_reachable_targets(5, seed=31):
        r = solver.solve(t.com, t.torso_rpy, t.ankle_distance)
        np.testing.assert_allclose(r.com, com_in_support(solver.model, r.joint_positions), rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- the result object

def test_result_fields(solver):
    com, rpy, d = paper("B")
    r = solver.solve(list(com), list(rpy), d)
    assert tuple(r.joint_positions) == LEG_JOINT_NAMES
    assert r.torso_rpy == pytest.approx(rpy) and r.ankle_distance == d and r.model == "v50"
    np.testing.assert_allclose(r.target, com)
    assert isinstance(r.status, str) and str(r.status) == "converged"
    assert r.error_history == sorted(r.error_history, reverse=True)  # a clean reachable case
    assert r.iterations == len(r.error_history)
    assert r.solve_time > 0.0
    # numpy inputs and ints are fine
    r2 = solver.solve(np.asarray(com), np.asarray(rpy), np.float64(d))
    assert r2.joint_positions == pytest.approx(r.joint_positions, abs=1e-15)
    r3 = solver.solve((0, -0.05, 0.2), (0, 0, 0), 1 / 10)
    assert r3.converged
