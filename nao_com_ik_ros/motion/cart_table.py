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


def zmp(com: np.ndarray, acceleration: np.ndarray, gravity: float = GRAVITY) -> np.ndarray:
    """Cart-table ZMP (m, (…, 2)) of COM positions and accelerations (…, 3) in W. The COM
    height is taken above the floor, which is W's z = −(ankle height): the caller passes
    ``com`` with z already measured from the floor (see :func:`height_above_floor`)."""
    com = np.asarray(com, dtype=float)
    acc = np.asarray(acceleration, dtype=float)
    return com[..., :2] - com[..., 2:3] * acc[..., :2] / (gravity + acc[..., 2:3])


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
