"""NAO's sole outline: the rectangle each foot stands on, in its ankle frame.

Source: NAO's foot is about 0.16 m long and 0.088 m wide (Aldebaran's H25 documentation;
the SimSpark NAO model uses the same box, and so does this package's MuJoCo model,
``sim/mujoco_model.py``). Where the rectangle sits under the ankle comes from the URDF:
it is centred under the four force-sensitive resistors (the ``*Fsr*_frame`` links of
``nao_description``, :meth:`NaoModel.sole_outline`), i.e. 0.02 m in front of the ankle
joint centre and 3.4 mm outwards (+y for the left foot, −y for the right, mirrored).
So, in the ankle frame (x forward, y left), each sole spans

    left:  x ∈ [−0.060, 0.100],  y ∈ [−0.0406, 0.0474]
    right: x ∈ [−0.060, 0.100],  y ∈ [−0.0474, 0.0406]

for all three model versions (their FSR positions agree). The bottom of the sole is the
URDF's ``l_sole``/``r_sole`` plane, 0.04511 m below the ankle centre.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..model import load_model
from ..model.body_shapes import SOLE_LENGTH, SOLE_WIDTH, sole_rectangle

__all__ = ["SOLE_LENGTH", "SOLE_WIDTH", "sole_outline", "sole_in_plane", "sole_separation",
           "soles_overlap", "SOLE_BELOW_ANKLE"]


@lru_cache(maxsize=None)
def _outline(version: str, side: str) -> tuple[tuple[float, float], ...]:
    (cx, cy), (hx, hy) = sole_rectangle(load_model(version), side)
    # counter-clockwise from the front left corner
    return ((cx + hx, cy + hy), (cx - hx, cy + hy), (cx - hx, cy - hy), (cx + hx, cy - hy))


def sole_outline(side: str, version: str = "v50") -> np.ndarray:
    """The ``side`` ("L" or "R") sole's corners (4×2, m) in its ankle frame's x–y plane,
    counter-clockwise from the front left corner."""
    if side not in ("L", "R"):
        raise ValueError(f"side must be 'L' or 'R', got {side!r}")
    return np.array(_outline(version, side))


def sole_in_plane(side: str, ankle_xy, yaw: float, version: str = "v50") -> np.ndarray:
    """The sole's corners (4×2) in the ground plane for the ankle at ``ankle_xy`` and the
    foot turned by ``yaw`` about the vertical (rad)."""
    c, s = np.cos(yaw), np.sin(yaw)
    corners = sole_outline(side, version)
    rotated = corners @ np.array([[c, s], [-s, c]])
    return rotated + np.asarray(ankle_xy, dtype=float)[:2]


#: m: the sole's bottom to the ankle joint centre (the URDF's ``l_sole``/``r_sole`` plane);
#: a swing sole lifted less than this above the other foot's sole still meets its foot body
SOLE_BELOW_ANKLE = 0.04511


def sole_separation(corners_a: np.ndarray, corners_b: np.ndarray) -> float:
    """How far apart two convex outlines (K×2, m) are in the ground plane, by the separating
    axis theorem over both outlines' edge normals: positive, a gap at least this wide
    separates them; zero or negative, they overlap (by at least −value along every axis)."""
    best = -np.inf
    for poly in (corners_a, corners_b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack((edges[:, 1], -edges[:, 0]))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = corners_a @ normals.T, corners_b @ normals.T  # (K, axes) projections
        gaps = np.maximum(pb.min(axis=0) - pa.max(axis=0), pa.min(axis=0) - pb.max(axis=0))
        best = max(best, float(gaps.max()))
    return best


def soles_overlap(left_ankle, left_yaw: float, right_ankle, right_yaw: float,
                  version: str = "v50") -> float | None:
    """The depth (m, > 0) by which the two soles overlap for the ankles at ``left_ankle`` and
    ``right_ankle`` (x, y, z in W) and the feet turned by their yaws about the vertical, or
    None when they do not. Soles whose heights differ by :data:`SOLE_BELOW_ANKLE` or more
    (a swing foot lifted over the other) pass over each other and do not overlap.

    :func:`sole_separation` for two rectangles, in plain floats (a solve checks every
    stance with it): the axes are each sole's own x and y, and the depth is the least
    overlap of the projections along them."""
    left, right = [float(v) for v in left_ankle], [float(v) for v in right_ankle]
    if len(left) > 2 and len(right) > 2 and abs(left[2] - right[2]) >= SOLE_BELOW_ANKLE:
        return None
    soles = (_placed(_outline(version, "L"), left, float(left_yaw)),
             _placed(_outline(version, "R"), right, float(right_yaw)))
    separation = -math.inf
    for yaw in (left_yaw, right_yaw):
        c, s = math.cos(yaw), math.sin(yaw)
        for ux, uy in ((c, s), (-s, c)):  # the sole's x and y axes: its edges' normals
            a = [ux * x + uy * y for x, y in soles[0]]
            b = [ux * x + uy * y for x, y in soles[1]]
            separation = max(separation, min(b) - max(a), min(a) - max(b))
    return None if separation > 0.0 else -separation


def _placed(corners, ankle, yaw: float) -> list[tuple[float, float]]:
    """Corners (ankle frame) turned by ``yaw`` and moved to the ankle (as :func:`sole_in_plane`)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [(c * x - s * y + ankle[0], s * x + c * y + ankle[1]) for x, y in corners]
