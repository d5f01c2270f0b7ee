"""The support polygon and the static stability margin of a posture.

The support polygon is the convex hull, in W's ground plane, of the soles that bear
weight (``kinematics/sole_outline.py``): both in double support, the support sole alone
in single support. The static stability margin is the signed distance (m) from the COM's
vertical projection to the polygon's boundary: positive inside, negative outside.
"""
from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from ...kinematics.sole_outline import sole_in_plane


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (K×2) of 2-D points, counter-clockwise, no repeated or collinear points
    (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=float), 15).tolist())))
    if len(pts) <= 2:
        return np.array(pts, dtype=float)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-18:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-18:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def signed_distance(point: Sequence[float], polygon: np.ndarray) -> float:
    """Distance (m) from ``point`` (x, y) to the boundary of the convex, counter-clockwise
    ``polygon``: positive inside, negative outside."""
    px, py = float(point[0]), float(point[1])
    poly = np.asarray(polygon, dtype=float)
    n = len(poly)
    nearest = math.inf
    inside = True
    for i in range(n):
        ax, ay = poly[i]
        bx, by = poly[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / length2))
        nearest = min(nearest, math.hypot(px - (ax + t * ex), py - (ay + t * ey)))
        if ex * (py - ay) - ey * (px - ax) < 0.0:  # right of a counter-clockwise edge: outside
            inside = False
    return nearest if inside else -nearest


def support_polygon(feet: Iterable[tuple[str, Sequence[float], float]], version: str = "v50") -> np.ndarray:
    """Convex hull (K×2, m, counter-clockwise) of the weight-bearing soles, each given as
    (side "L"/"R", ankle position in W, foot yaw about W's z)."""
    corners = [sole_in_plane(side, ankle, yaw, version) for side, ankle, yaw in feet]
    return convex_hull(np.concatenate(corners))


def planted_stance_polygon(support: str, other_ankle: Sequence[float], other_foot_yaw: float = 0.0,
                           version: str = "v50") -> np.ndarray:
    """The support polygon of a planted stance, from the stance alone: the support sole at
    W's origin with yaw 0, and in double support the other sole at ``other_ankle`` turned by
    ``other_foot_yaw`` (the other foot is the right one unless the right foot supports)."""
    support_side = "R" if support == "right" else "L"
    feet = [(support_side, (0.0, 0.0), 0.0)]
    if support == "double":
        feet.append(("R", tuple(other_ankle[:2]), float(other_foot_yaw)))
    return support_polygon(feet, version)


def stability_margin(com: Sequence[float], polygon: np.ndarray) -> float:
    """The static stability margin (m): signed distance of the COM's ground projection to
    the support polygon's boundary, positive inside."""
    return signed_distance(com[:2], polygon)
