"""Checks shared by the stance-mode tests, from the outside: every posture is placed in W by
the plain whole-body forward kinematics (``body_poses``, itself tested against pinocchio)
and the support polygon is rebuilt from a hand-written sole rectangle with scipy's hull."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from helpers_solver import assert_feasible_joints, posture_in_w, wrap_angle

TOL = 1e-9  #: m / rad: ankles and flat soles
YAW_TOL = 2e-7  #: rad: planted feet's yaw (the solver holds them to 1e-7)

#: NAO's sole in the left ankle frame (x forward, y left), m: 0.16 × 0.088, centred 20 mm
#: ahead of the ankle and 3.4 mm outwards (the right foot mirrors y)
LEFT_SOLE = ((0.10, 0.0474), (-0.06, 0.0474), (-0.06, -0.0406), (0.10, -0.0406))


def sole_corners(side: str, ankle, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    out = []
    for x, y in LEFT_SOLE:
        y = y if side == "L" else -y
        out.append((ankle[0] + c * x - s * y, ankle[1] + s * x + c * y))
    return np.array(out)


def signed_distance(point, polygon: np.ndarray) -> float:
    """Distance to the hull's boundary, + inside, − outside (scipy's facets)."""
    hull = ConvexHull(polygon)
    pts = polygon[hull.vertices]
    inside = np.all(hull.equations[:, :2] @ np.asarray(point) + hull.equations[:, 2] <= 0.0)
    best = math.inf
    for a, b in zip(pts, np.roll(pts, -1, axis=0)):
        e = b - a
        t = min(1.0, max(0.0, float((np.asarray(point) - a) @ e / (e @ e))))
        best = min(best, float(np.linalg.norm(np.asarray(point) - (a + t * e))))
    return best if inside else -best


def stance_ankles(support: str, other_ankle) -> dict:
    origin = np.zeros(3)
    other = np.asarray(other_ankle, dtype=float)
    return {"L": other, "R": origin} if support == "right" else {"L": origin, "R": other}


def assert_stance_result(solver, result, feet: str, support: str, other_ankle, other_foot_yaw: float = 0.0,
                         upper_body=None) -> None:
    """A result of a stance solve is a feasible posture of that stance, by FK."""
    model = solver.model
    assert str(result.status) in ("converged", "max_iterations", "unreachable"), result.status
    assert isinstance(result.reason, str) and result.reason
    assert result.feet == feet and result.support == support
    np.testing.assert_allclose(result.other_ankle, other_ankle, atol=0)
    assert_feasible_joints(model, result.joint_positions, None if feet == "planted" else solver.hip_yaw_pitch)
    rpy = tuple(result.torso_rpy)
    assert len(rpy) == 3 and all(math.isfinite(v) for v in rpy)
    joints = dict(upper_body or {})
    joints.update(result.joint_positions)
    w = posture_in_w(model, joints, result.torso_position, rpy)
    ankles = stance_ankles(support, other_ankle)
    for side, pos, rot in (("L", w.left_ankle, w.left_rotation), ("R", w.right_ankle, w.right_rotation)):
        assert np.max(np.abs(pos - ankles[side])) <= TOL, f"{side} ankle at {pos}, expected {ankles[side]}"
        assert np.max(np.abs(rot[:, 2] - np.array([0.0, 0.0, 1.0]))) <= TOL, f"{side} sole not flat: {rot[:, 2]}"
    yaws = {"L": math.atan2(w.left_rotation[1, 0], w.left_rotation[0, 0]),
            "R": math.atan2(w.right_rotation[1, 0], w.right_rotation[0, 0])}
    assert result.foot_yaw[0] == pytest.approx(yaws["L"], abs=1e-9)
    assert result.foot_yaw[1] == pytest.approx(yaws["R"], abs=1e-9)
    if feet == "planted":
        other_side = "L" if support == "right" else "R"
        expected = {other_side: other_foot_yaw, ("R" if other_side == "L" else "L"): 0.0}
        for side in "LR":
            assert abs(wrap_angle(yaws[side] - expected[side])) <= YAW_TOL, (side, yaws[side], expected[side])
    np.testing.assert_allclose(result.com, w.com, rtol=0, atol=1e-10)
    assert result.com_error == pytest.approx(float(np.linalg.norm(np.asarray(result.target) - w.com)),
                                             rel=1e-9, abs=1e-12)
    if str(result.status) == "converged":
        assert result.com_error <= solver.tolerance
    # the support polygon and the margin, rebuilt independently
    bearing = {"double": "LR", "left": "L", "right": "R"}[support]
    polygon = np.concatenate([sole_corners(s, ankles[s], yaws[s]) for s in bearing])
    hull = _without_collinear(polygon[ConvexHull(polygon).vertices])
    got = _without_collinear(np.asarray(result.support_polygon))
    assert got.shape[1] == 2 and len(got) == len(hull)
    assert max(np.min(np.linalg.norm(got - v, axis=1)) for v in hull) < 1e-9
    assert result.support_margin == pytest.approx(signed_distance(w.com[:2], polygon), abs=1e-9)


def _without_collinear(hull: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """A convex polygon's corners less those on the straight edge between their neighbours
    (within ``tolerance`` m): Qhull keeps or drops such a corner by rounding."""
    keep = []
    for i in range(len(hull)):
        a, b, c = hull[i - 1], hull[i], hull[(i + 1) % len(hull)]
        edge = c - a
        offset = abs(edge[0] * (b - a)[1] - edge[1] * (b - a)[0]) / np.linalg.norm(edge)
        if offset > tolerance:
            keep.append(b)
    return np.array(keep)
