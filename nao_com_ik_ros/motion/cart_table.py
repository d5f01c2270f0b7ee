"""The cart-table model's zero-moment point, and where it may go in a support polygon.

ZMP of a point mass at c with acceleration c̈ on a flat floor (W's z up, the floor at the
soles, which is where the support polygon lies):

    p = c_xy − c_z · c̈_xy / (g + c̈_z)

The support polygon shrunk by a margin m (its erosion) is, for a convex polygon, the
intersection of its edges' half-planes each moved inwards by m: a point is in it when its
distance to every edge line is at least m.
"""
from __future__ import annotations

import numpy as np

from .limits import GRAVITY


def zmp(com: np.ndarray, acceleration: np.ndarray, gravity: float = GRAVITY,
        angular_momentum_rate: np.ndarray | None = None, mass: float = 1.0) -> np.ndarray:
    """Cart-table ZMP (m, (…, 2)) of COM positions and accelerations (…, 3) in W, the COM's
    z measured from the floor. With ``angular_momentum_rate`` L̇ (N·m, (…, 3)) about the COM
    of a body of ``mass`` (kg) the ZMP also moves by (−L̇_y, L̇_x) / (m·(g + c̈_z))."""
    com = np.asarray(com, dtype=float)
    acc = np.asarray(acceleration, dtype=float)
    load = gravity + acc[..., 2:3]
    p = com[..., :2] - com[..., 2:3] * acc[..., :2] / load
    if angular_momentum_rate is not None:
        ld = np.asarray(angular_momentum_rate, dtype=float)
        p = p + np.stack([-ld[..., 1], ld[..., 0]], axis=-1) / (mass * load)
    return p


def upper_body_inertia(model) -> np.ndarray:
    """Inertia (3×3, kg·m², torso axes) of the torso, head and arms at their zero angles
    about their common COM: what turns when the torso's orientation changes (the legs'
    share is left out; they turn less)."""
    from ..kinematics.forward_kinematics import body_poses
    from ..model import UPPER_BODY_JOINT_NAMES
    from ..model.nao_model import inertia_matrix

    poses = body_poses(model, {})
    bodies = [(model.torso_mass, np.asarray(model.torso_com), np.eye(3), inertia_matrix(model.torso_inertia))]
    for name in UPPER_BODY_JOINT_NAMES:
        joint = model.joints[name]
        rot, pos = poses[name]
        bodies.append((joint.mass, pos + rot @ np.asarray(joint.com), rot, inertia_matrix(joint.inertia)))
    mass = sum(b[0] for b in bodies)
    centre = sum(b[0] * b[1] for b in bodies) / mass
    total = np.zeros((3, 3))
    for m, c, rot, inertia in bodies:
        r = c - centre
        total += rot @ inertia @ rot.T + m * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return total


class PolygonBounds:
    """A convex counter-clockwise polygon (K×2, m) as half-planes n·x ≥ b (n inward unit)."""

    def __init__(self, polygon: np.ndarray) -> None:
        poly = np.asarray(polygon, dtype=float).reshape(-1, 2)
        if len(poly) < 3:
            raise ValueError("a support polygon needs at least 3 corners")
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)  # left of a ccw edge: inwards
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        self.polygon = poly
        self.normals = normals
        self.offsets = np.einsum("ij,ij->i", normals, poly)

    def margins(self, points) -> np.ndarray:
        """Distance (m) of each point (…, 2) to the nearest edge line: ≥ m means inside the
        polygon shrunk by m (negative: outside the polygon)."""
        pts = np.asarray(points, dtype=float)
        return (pts @ self.normals.T - self.offsets).min(axis=-1)

    def ray_distance(self, point, direction, margin: float = 0.0) -> float:
        """How far (m) from ``point`` along the unit ``direction`` the polygon shrunk by
        ``margin`` ends (0 when the point is already outside it)."""
        p, u = np.asarray(point, dtype=float)[:2], np.asarray(direction, dtype=float)[:2]
        slack = self.normals @ p - self.offsets - margin  # ≥ 0 inside
        rate = self.normals @ u  # change of each slack per metre along u
        leaving = rate < -1e-12
        if np.any(slack < 0.0):
            return 0.0
        if not np.any(leaving):
            return np.inf
        return float(np.min(slack[leaving] / -rate[leaving]))
