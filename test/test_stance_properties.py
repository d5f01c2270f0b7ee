"""Property tests per stance mode: any input gives a feasible posture of that stance (checked
by FK) or a clear error naming the field."""
from __future__ import annotations

import math

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from nao_com_ik_ros import ComIkSolver, InfeasibleStanceError, InvalidInputError

from test_stance_helpers import assert_stance_result

SOLVER = ComIkSolver(model="v50")
SETTINGS = settings(max_examples=200, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
STANCE_FIELDS = {"other_ankle", "ankle_distance", "torso_rpy", "other_foot_yaw"}

coordinate = st.floats(-0.4, 0.4, allow_nan=False)
coms = st.one_of(st.tuples(st.floats(-0.06, 0.08), st.floats(-0.15, 0.05), st.floats(0.15, 0.26)),
                 st.tuples(coordinate, coordinate, st.floats(-0.2, 0.6)),
                 st.tuples(st.sampled_from([-1e9, 1e9]), st.sampled_from([-1e9, 1e9]), st.sampled_from([-1e9, 1e9])))
angles = st.floats(-0.6, 0.6, allow_nan=False)


@st.composite
def stances(draw):
    feet = draw(st.sampled_from(["free", "planted"]))
    support = draw(st.sampled_from(["double", "left", "right"]))
    sign = 1.0 if support == "right" else -1.0
    x = draw(st.floats(-0.12, 0.12))
    y = sign * draw(st.floats(0.02, 0.3))
    z = 0.0 if support == "double" else draw(st.floats(0.0, 0.12))
    yaw = draw(st.floats(-0.6, 0.6)) if feet == "planted" else None
    rpy = (draw(angles), draw(angles)) + (() if feet == "planted" else (draw(angles),))
    return feet, support, (x, y, z), yaw, rpy


@SETTINGS
@given(com=coms, stance=stances())
def test_any_stance_input_gives_a_feasible_posture_or_a_clear_error(com, stance):
    feet, support, other, yaw, rpy = stance
    try:
        r = SOLVER.solve(com, rpy, feet=feet, support=support, other_ankle=other, other_foot_yaw=yaw)
    except InfeasibleStanceError as e:
        assert e.field in STANCE_FIELDS and str(e)
        event(f"infeasible stance ({e.field})")
        return
    event(f"{feet} {support}: {r.status}")
    assert_stance_result(SOLVER, r, feet, support, other, yaw or 0.0)
    assert math.isfinite(r.support_margin)


bad_numbers = st.sampled_from([float("nan"), float("inf"), "x", None, True])


@SETTINGS
@given(which=st.sampled_from(["com", "torso_rpy", "other_ankle", "other_foot_yaw", "feet", "support",
                              "ankle_distance"]), bad=bad_numbers)
def test_bad_stance_input_names_the_field(which, bad):
    kw = dict(com=(0.0, -0.05, 0.2), torso_rpy=(0.0, 0.1), feet="planted", support="double",
              other_ankle=None, other_foot_yaw=None, ankle_distance=None)
    if which in ("com", "torso_rpy", "other_ankle"):
        kw[which] = (0.0, bad, 0.0)
    else:
        kw[which] = bad
    if which == "ankle_distance" and bad is None:
        return  # None means the default
    if which == "other_foot_yaw" and bad is None:
        return
    if which in ("feet", "support") and bad is None:
        kw[which] = None
    try:
        SOLVER.solve(kw.pop("com"), kw.pop("torso_rpy"), **kw)
    except InvalidInputError as e:
        assert e.field == which, (which, bad, e)
    else:
        raise AssertionError(f"{which}={bad!r} was accepted")
