"""The constrained step (``active_set``): eq. 1's step with the limits linearised, its
multipliers, and the curvature term the constrained search learns on a curved boundary."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nao_com_ik_ros.solver.iteration.active_set import constrained_step
from nao_com_ik_ros.solver.iteration.constrained_search import _curvature
from nao_com_ik_ros.solver.stances.feasible_set import Linearisation

IDENTITY = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
FAR = [-10.0]  # a constraint no step of the tests' radii can reach
MARGIN = 1e-9


def _step(residual, values, gradients, radius=10.0, curvature=None):
    return constrained_step(IDENTITY, residual, values, gradients, radius, [MARGIN] * len(values), curvature)


def test_without_limits_the_step_is_eq_1s_gauss_newton_step():
    delta, working = _step((-0.3, 0.2, 0.1), FAR, [[1.0, 0.0, 0.0]])
    assert delta == pytest.approx([0.3, -0.2, -0.1], abs=1e-9)
    assert working == []


def test_a_limit_in_the_way_stops_the_step_and_reports_its_multiplier():
    # the target 1 m along y, the limit y ≤ 0.5: the step ends on it, pushed against it
    # with μ = 0.5 (the cost's gradient there, ½‖r + δ‖²'s, along the limit's normal)
    delta, working = _step((0.0, -1.0, 0.0), [-0.5], [[0.0, 1.0, 0.0]])
    assert delta == pytest.approx([0.0, 0.5 - MARGIN, 0.0], abs=1e-12)
    assert [index for index, _ in working] == [0]
    assert working[0][1] == pytest.approx(0.5, abs=1e-8)


def test_the_trust_radius_bounds_the_step():
    delta, _ = _step((0.0, -1.0, 0.0), FAR, [[1.0, 0.0, 0.0]], radius=0.01)
    assert math.hypot(*delta) == pytest.approx(0.01, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(kappa=st.floats(0.0, 50.0), x=st.floats(-1.0, 1.0), y=st.floats(-1.0, 1.0), z=st.floats(-1.0, 1.0))
def test_curvature_along_u_shortens_the_step_along_u_alone(kappa, x, y, z):
    """Q = I + κ·u·uᵀ: the free step's component along u is divided by 1 + κ, the rest kept."""
    r = np.array([x, y, z])
    u = np.array([1.0, 2.0, -2.0]) / 3.0
    delta, _ = _step(tuple(r.tolist()), FAR, [[1.0, 0.0, 0.0]], curvature=(kappa, tuple(u.tolist())))
    free = -r
    along = free @ u
    expected = free - along * u + along / (1.0 + kappa) * u
    assert np.allclose(delta, expected, atol=1e-9)


def test_curvature_is_learnt_from_the_binding_limits_second_order_remainder():
    # g(p) = |p|² − 1 ≤ 0 met at p = (1, 0, 0): G = (2, 0, 0); a step δ = (0, h, 0) along the
    # boundary lands at g = h², of which the linear model predicted 0: κ = μ·2·h²/h² = 2μ
    # (∇²g = 2·I), along the step
    lin = Linearisation((0.0, 0.0, 0.0), IDENTITY, [0.0], [[2.0, 0.0, 0.0]], False)
    h, mu = 0.01, 0.3
    kappa, u = _curvature([h * h], lin, [0.0, h, 0.0], h, [(0, mu)])
    assert kappa == pytest.approx(2.0 * mu)
    assert u == pytest.approx((0.0, 1.0, 0.0))
    # a boundary curving outwards, or no multiplier, teaches nothing
    assert _curvature([-h * h], lin, [0.0, h, 0.0], h, [(0, mu)]) is None
    assert _curvature([h * h], lin, [0.0, h, 0.0], h, [(0, 0.0)]) is None
