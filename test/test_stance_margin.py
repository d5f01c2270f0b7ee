"""The support polygon and the static stability margin, against hand-computed values."""
from __future__ import annotations

import math

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.kinematics.sole_outline import sole_outline
from nao_com_ik_ros.solver.stances.support_polygon import convex_hull, signed_distance, support_polygon

SOLVER = ComIkSolver(model="v50")


def test_sole_outline_is_naos_sole_under_the_fsrs():
    left, right = sole_outline("L"), sole_outline("R")
    np.testing.assert_allclose(left, [[0.10, 0.0474], [-0.06, 0.0474], [-0.06, -0.0406], [0.10, -0.0406]], atol=1e-12)
    mirrored = left * [1, -1]
    np.testing.assert_allclose(sorted(right.tolist()), sorted(mirrored.tolist()), atol=1e-12)  # mirrored
    for v in ("v33", "v40"):
        np.testing.assert_allclose(sole_outline("L", v), left, atol=1e-12)


def test_signed_distance_by_hand():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert signed_distance((0.5, 0.5), square) == pytest.approx(0.5)
    assert signed_distance((0.9, 0.5), square) == pytest.approx(0.1)
    assert signed_distance((1.5, 0.5), square) == pytest.approx(-0.5)
    assert signed_distance((2.0, 2.0), square) == pytest.approx(-math.sqrt(2.0))
    assert signed_distance((1.0, 0.5), square) == pytest.approx(0.0, abs=1e-15)
    hull = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.5, 0.0]]))
    assert len(hull) == 4


def test_double_support_polygon_and_margin_by_hand():
    """Planted feet at pitch 0: both yaws 0, so the polygon is the rectangle x ∈ [−0.06, 0.10],
    y ∈ [−d − 0.0474, 0.0474]; the COM's margin is its distance to the nearest side."""
    d = 0.1
    r = SOLVER.solve((0.02, -0.05, 0.2), (0.0, 0.0), ankle_distance=d, feet="planted")
    assert str(r.status) == "converged"
    expected = np.array([[-0.06, -d - 0.0474], [0.10, -d - 0.0474], [0.10, 0.0474], [-0.06, 0.0474]])
    got = np.asarray(r.support_polygon)
    assert len(got) == 4
    assert max(np.min(np.linalg.norm(got - v, axis=1)) for v in expected) < 1e-9
    x, y = r.com[:2]
    by_hand = min(x + 0.06, 0.10 - x, y + d + 0.0474, 0.0474 - y)
    assert r.support_margin == pytest.approx(by_hand, abs=1e-12)
    assert r.support_margin == pytest.approx(0.08, abs=1e-3) and r.statically_stable


def test_single_support_margin_sign():
    """Left support: the polygon is the left sole alone; a COM beside it is unstable."""
    inside = SOLVER.solve((0.01, -0.01, 0.21), (0.0, 0.0), feet="planted", support="left",
                          other_ankle=(0.0, -0.1, 0.02))
    assert str(inside.status) == "converged"
    x, y = inside.com[:2]
    assert inside.support_margin == pytest.approx(min(x + 0.06, 0.10 - x, y + 0.0406, 0.0474 - y), abs=1e-12)
    assert inside.support_margin > 0
    outside = SOLVER.solve((0.01, -0.06, 0.21), (0.0, 0.0), feet="planted", support="left",
                           other_ankle=(0.0, -0.1, 0.02))
    assert outside.com[1] < -0.0406
    assert outside.support_margin == pytest.approx(outside.com[1] + 0.0406, abs=1e-12)
    assert outside.support_margin < 0 and not outside.statically_stable
    assert len(outside.support_polygon) == 4


def test_paper_results_carry_the_margin_too():
    r = SOLVER.solve((0.0, -0.05, 0.2), (0.0, 0.0, 0.0), ankle_distance=0.1)
    assert r.feet == "free" and r.support == "double" and r.other_ankle == (0.0, -0.1, 0.0)
    polygon = support_polygon([("L", (0.0, 0.0), r.foot_yaw[0]), ("R", (0.0, -0.1), r.foot_yaw[1])])
    np.testing.assert_allclose(r.support_polygon, polygon)
    assert r.support_margin == pytest.approx(signed_distance(r.com[:2], polygon))
