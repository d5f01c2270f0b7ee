"""Property tests (hypothesis): any input — reachable, unreachable or absurd — gives a
feasible double-support posture or an InvalidInputError naming the bad field; never NaN,
never a limit violation, never another exception type."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st

from helpers_solver import assert_feasible_result, legs_at, nominal_torso_position, paper_stance_overlap
from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import com_in_support
from nao_com_ik_ros.kinematics.rotations import rpy_to_matrix
from nao_com_ik_ros.model import UPPER_BODY_JOINT_NAMES, load_model

SOLVER = ComIkSolver("v50")
PROPERTY_SETTINGS = settings(max_examples=150, deadline=None, database=None,
                             suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# --------------------------------------------------------------------------- strategies
# Every generated value is either certainly valid or certainly invalid for its field, so the
# test knows which fields an error may name. Letters-only strings never parse as a finite
# number ("nan"/"inf" parse, but not as finite ones).

finite_float = st.floats(allow_nan=False, allow_infinity=False)
bad_scalar = st.one_of(st.just(float("nan")), st.just(float("inf")), st.just(-float("inf")),
                       st.none(), st.text(alphabet="abcdefinxyz", min_size=0, max_size=4))
bad_vector = st.one_of(
    st.none(), st.text(alphabet="abcdefinxyz", max_size=4), st.floats(-1.0, 1.0),
    st.dictionaries(st.text(max_size=2), finite_float, max_size=2),
    st.lists(finite_float, max_size=6).filter(lambda v: len(v) != 3),
    st.lists(st.lists(finite_float, min_size=3, max_size=3), min_size=1, max_size=2),
    st.tuples(finite_float, finite_float, bad_scalar),
    st.tuples(bad_scalar, finite_float, finite_float),
    st.tuples(finite_float, bad_scalar, finite_float).map(np.array))
bad_distance = st.one_of(
    st.floats(max_value=0.0, allow_nan=False), bad_scalar,
    st.lists(finite_float, max_size=2), st.tuples(st.floats(0.05, 0.2), st.floats(0.05, 0.2)))


def vector(component):
    """A valid 3-vector as a tuple, a list or a numpy array."""
    v = st.tuples(component, component, component)
    return st.one_of(v, v.map(list), v.map(np.array))


far = st.floats(-1e12, 1e12)  # far, but cheap to solve; absurd magnitudes are @examples
GOOD = {
    "com": {"near": st.one_of(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.15, 0.0), st.floats(0.17, 0.3)),
                              st.tuples(st.floats(-0.15, 0.15), st.floats(-0.35, 0.15), st.floats(0.0, 0.45))),
            "far": vector(far)},
    "torso_rpy": {"near": st.one_of(vector(st.floats(-0.25, 0.25)), vector(st.floats(-0.6, 0.6))),
                  "far": st.one_of(vector(st.floats(-math.pi, math.pi)), vector(st.floats(-1e6, 1e6)))},
    "ankle_distance": {"near": st.floats(0.04, 0.26),
                       "far": st.one_of(st.floats(min_value=5e-324, max_value=1e3), st.integers(1, 3),
                                        st.floats(0.04, 0.26).map(np.float64))},
}
BAD = {"com": bad_vector, "torso_rpy": bad_vector, "ankle_distance": bad_distance}
FIELDS = tuple(GOOD)


@st.composite
def solve_inputs(draw):
    """(com, torso_rpy, ankle_distance, the set of invalid fields): mostly valid inputs near
    the robot (reachable or not), some valid but far or absurd, some with invalid fields.
    Each value is certainly valid or certainly invalid for its field (letters-only strings
    never parse as a finite number: "nan" and "inf" parse, but not as finite ones)."""
    mode = draw(st.sampled_from(("near",) * 4 + ("far",) * 3 + ("invalid",) * 3))
    invalid = set()
    if mode == "invalid":
        invalid = set(draw(st.sets(st.sampled_from(FIELDS), min_size=1)))
    values = []
    for name in FIELDS:
        if name in invalid:
            values.append(draw(BAD[name]))
        else:
            values.append(draw(GOOD[name]["near" if mode != "far" else draw(st.sampled_from(("near", "far")))]))
    return (*values, invalid)


upper_body_field = st.one_of(
    st.none(),
    st.dictionaries(st.sampled_from(UPPER_BODY_JOINT_NAMES), st.floats(-3.0, 3.0), max_size=6))


NOMINAL_COM, NOMINAL_RPY, NOMINAL_D = (0.0, -0.05, 0.2), (0.0, 0.0, 0.0), 0.1


@PROPERTY_SETTINGS
@given(inputs=solve_inputs(), upper_body=upper_body_field)
@example(inputs=((1e155, 0.0, 0.0), NOMINAL_RPY, NOMINAL_D, set()), upper_body=None)
@example(inputs=((1e300, -1e300, 1e300), NOMINAL_RPY, NOMINAL_D, set()), upper_body=None)
@example(inputs=((1.7e308, 0.0, 0.0), NOMINAL_RPY, NOMINAL_D, set()), upper_body=None)
@example(inputs=(NOMINAL_COM, (1e300, -1e300, 1e300), NOMINAL_D, set()), upper_body=None)
@example(inputs=(NOMINAL_COM, NOMINAL_RPY, 1e300, set()), upper_body=None)
@example(inputs=(NOMINAL_COM, NOMINAL_RPY, 1.7e308, set()), upper_body=None)
@example(inputs=(NOMINAL_COM, NOMINAL_RPY, 5e-324, set()), upper_body=None)
@example(inputs=(NOMINAL_COM, NOMINAL_RPY, NOMINAL_D, set()), upper_body={"LShoulderPitch": 1e300})
@example(inputs=(("1", "2", "x"), NOMINAL_RPY, NOMINAL_D, {"com"}), upper_body=None)
def test_any_input_gives_a_feasible_posture_or_names_the_bad_field(inputs, upper_body):
    com, rpy, d, invalid = inputs
    try:
        result = SOLVER.solve(com, rpy, d, upper_body=upper_body)
    except InfeasibleStanceError as error:
        event("no double-support posture")
        assert not invalid, f"valid-looking stance error for invalid {invalid}: {error}"
        assert error.field in ("torso_rpy", "ankle_distance"), error.field
        return
    except InvalidInputError as error:
        event(f"invalid {error.field}")
        assert isinstance(error, ValueError)
        assert error.field in invalid, f"{error.field!r} named, but the invalid fields are {invalid}: {error}"
        assert str(error)
        return
    assert not invalid, f"accepted invalid {invalid}"
    event(f"solved: {result.status}")
    assert_feasible_result(SOLVER, result, [float(v) for v in rpy], float(d), upper_body=upper_body)
    assert result.iterations <= SOLVER.max_iterations


@PROPERTY_SETTINGS
@given(dx=st.floats(-0.04, 0.04), dy=st.floats(-0.03, 0.03), dz=st.floats(-0.06, 0.025),
       roll=st.floats(-0.3, 0.3), pitch=st.floats(-0.3, 0.3), yaw=st.floats(-0.4, 0.4),
       d=st.floats(0.08, 0.2), offset=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2),
                                                st.floats(-0.2, 0.2)))
def test_displaced_reachable_targets_give_feasible_postures(dx, dy, dz, roll, pitch, yaw, d, offset):
    """A reachable posture's COM displaced by up to 20 cm in each axis: reachable or not, the
    output is feasible and its status agrees with its error."""
    model = load_model("v50")
    rpy = (roll, pitch, yaw)
    p = nominal_torso_position(model, rpy_to_matrix(*rpy), d) + np.array([dx, dy, dz])
    joints = legs_at(model, p, rpy, d)
    assume(joints is not None and paper_stance_overlap(d, yaw) is None)  # overlapping soles are refused
    target = com_in_support(model, joints) + np.asarray(offset)
    result = SOLVER.solve(target, rpy, d)
    assert_feasible_result(SOLVER, result, rpy, d)
    if str(result.status) == "unreachable":
        assert result.com_error > SOLVER.tolerance
    if result.converged:
        assert result.com_error <= SOLVER.tolerance


@settings(max_examples=60, deadline=None, database=None)
@given(com=st.tuples(st.floats(-0.1, 0.1), st.floats(-0.25, 0.05), st.floats(0.1, 0.35)),
       roll=st.floats(-0.4, 0.4), pitch=st.floats(-0.4, 0.4), yaw=st.floats(-0.5, 0.5),
       d=st.floats(0.05, 0.22), budget=st.integers(1, 4),
       initial=st.one_of(st.none(), st.dictionaries(
           st.sampled_from(["LHipPitch", "LKneePitch", "LAnklePitch", "RHipPitch", "RKneePitch",
                            "RAnklePitch", "LHipRoll", "RAnkleRoll"]),
           st.floats(-1.0, 1.0), max_size=6)))
def test_small_budgets_and_any_start_still_give_feasible_postures(com, roll, pitch, yaw, d, budget, initial):
    rpy = (roll, pitch, yaw)
    try:
        result = SOLVER.solve(com, rpy, d, initial=initial, max_iterations=budget)
    except InfeasibleStanceError as error:
        assert error.field in ("torso_rpy", "ankle_distance")
        return
    assert result.iterations <= budget
    assert_feasible_result(SOLVER, result, rpy, d)


@pytest.mark.parametrize("com,d,field", [
    ((1e155, 0.0, 0.0), 0.1, "com"), ((-2e154, 3e154, 1.0), 0.1, "com"), ((1e300, 0.0, 0.0), 0.1, "com"),
    ((0.0, -0.05, 0.2), 1e300, "ankle_distance"), ((0.0, -0.05, 0.2), 1e200, "ankle_distance")])
def test_minimal_absurd_magnitudes(com, d, field):
    """Found by the property test above: |com| ≳ 1.34e154 m once made ‖error‖² overflow (an
    OverflowError, or an AttributeError on a missing best posture), and so did d ≈ 1e300 m.
    The solver must return a feasible (unreachable) posture or raise InvalidInputError
    naming the field; never another exception."""
    try:
        result = SOLVER.solve(com, (0.0, 0.0, 0.0), d)
    except InvalidInputError as error:  # rejecting absurd inputs with a clear error is fine
        assert error.field == field
        return
    assert_feasible_result(SOLVER, result, (0.0, 0.0, 0.0), d)
