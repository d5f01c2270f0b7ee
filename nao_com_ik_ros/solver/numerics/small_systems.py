"""Linear systems of one to three unknowns, in plain floats (numpy costs more than it
saves at this size): Cramer's rule with a singularity guard."""
from __future__ import annotations

from typing import Optional


def solve_small(a: list[list[float]], b: list[float]) -> Optional[list[float]]:
    """a·x = b for k ≤ 3 by Cramer's rule; None when a is (nearly) singular."""
    k = len(b)
    if k == 1:
        return [b[0] / a[0][0]] if abs(a[0][0]) > 1e-18 else None
    if k == 2:
        det = a[0][0] * a[1][1] - a[0][1] * a[1][0]
        if abs(det) <= 1e-18 * (abs(a[0][0] * a[1][1]) + 1e-300):
            return None
        return [(b[0] * a[1][1] - a[0][1] * b[1]) / det, (a[0][0] * b[1] - b[0] * a[1][0]) / det]
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = a
    m0, m1, m2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    det = a0 * m0 + a1 * m1 + a2 * m2
    if abs(det) <= 1e-15 * (abs(a0 * b1 * c2) + 1e-300):
        return None
    inv = ((m0, a2 * c1 - a1 * c2, a1 * b2 - a2 * b1), (m1, a0 * c2 - a2 * c0, a2 * b0 - a0 * b2),
           (m2, a1 * c0 - a0 * c1, a0 * b1 - a1 * b0))
    return [(inv[i][0] * b[0] + inv[i][1] * b[1] + inv[i][2] * b[2]) / det for i in range(3)]


def inverse_3x3(a: list[list[float]]) -> list[list[float]]:
    """a⁻¹ of a symmetric positive definite 3×3 (Cramer's rule, as :func:`solve_small`)."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = a
    m0, m1, m2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    det = a0 * m0 + a1 * m1 + a2 * m2
    return [[m0 / det, (a2 * c1 - a1 * c2) / det, (a1 * b2 - a2 * b1) / det],
            [m1 / det, (a0 * c2 - a2 * c0) / det, (a2 * b0 - a0 * b2) / det],
            [m2 / det, (a1 * c0 - a0 * c1) / det, (a0 * b1 - a1 * b0) / det]]
