"""The outer update of the torso position (paper eq. 8) and its quasi-Newton correction.

Eq. 8 assumes the COM is fixed in the body, so the torso is shifted by the COM error:
p ← p + (X_tc − X_c). The legs' own motion makes the COM move less than the torso
(≈ 0.8 of it on NAO), so eq. 8 alone converges linearly. Here the shift is
p ← p + H·(X_tc − X_c), with H an estimate of (∂X_c/∂p)⁻¹ started from the model's
value at a nominal stance and refined after every pass by Broyden's ("good") update
through the Sherman–Morrison formula. With H = I this is exactly eq. 8.

Matrices are 9-tuples (row-major) of floats or arrays, vectors 3-tuples, so one code
serves a single solve and the batch solver.
"""
from __future__ import annotations

from typing import Any

Matrix3 = tuple[Any, ...]
Vector3 = tuple[Any, Any, Any]

IDENTITY: Matrix3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def torso_shift(h: Matrix3, com_error: Vector3) -> Vector3:
    """Δp = H·(X_tc − X_c): eq. 8 with the correction H."""
    ex, ey, ez = com_error
    return (h[0] * ex + h[1] * ey + h[2] * ez,
            h[3] * ex + h[4] * ey + h[5] * ez,
            h[6] * ex + h[7] * ey + h[8] * ez)


def placement_for_stance(r: Matrix3, com_in_torso: Vector3, nominal_ankles: tuple[Vector3, Vector3],
                         h: Matrix3, ankles: tuple[Vector3, Vector3], target: Vector3) -> Vector3:
    """The torso position a cold solve starts from (eq. 8 from the nominal bent-knee posture,
    with the legs' response to where the ankles are), the torso at rotation ``r``.

    Eq. 8 alone places the torso so that the COM, were it fixed in the body at
    ``com_in_torso`` (c_T, torso frame), is on ``target``. Near the nominal posture

        X_c ≈ p + R·c_T + K·Σᵢ δᵢ,   δᵢ = Aᵢ − p − R·aᵢ

    δᵢ each ankle's offset from its place aᵢ in that posture (``nominal_ankles``, torso
    frame), K = (I − J)/2 the share of an ankle's offset the COM follows (J = ∂X_c/∂p = H⁻¹
    at the nominal stance: a torso shift is both ankles' offset by −dp). X_c = target gives
    p = H·(target − R·c_T − K·Σᵢ(Aᵢ − R·aᵢ))."""
    cx, cy, cz = com_in_torso
    e = [target[0] - (r[0] * cx + r[1] * cy + r[2] * cz), target[1] - (r[3] * cx + r[4] * cy + r[5] * cz),
         target[2] - (r[6] * cx + r[7] * cy + r[8] * cz)]
    sx = sy = sz = 0.0
    for (ax, ay, az), (nx, ny, nz) in zip(ankles, nominal_ankles):
        sx += ax - (r[0] * nx + r[1] * ny + r[2] * nz)
        sy += ay - (r[3] * nx + r[4] * ny + r[5] * nz)
        sz += az - (r[6] * nx + r[7] * ny + r[8] * nz)
    # J·p = target − R·c_T − K·s with K = (I − J)/2  ⇔  J·(p − s/2) = target − R·c_T − s/2
    base = torso_shift(h, (e[0] - 0.5 * sx, e[1] - 0.5 * sy, e[2] - 0.5 * sz))
    return (base[0] + 0.5 * sx, base[1] + 0.5 * sy, base[2] + 0.5 * sz)


def broyden_update(h: Matrix3, dp: Vector3, dc: Vector3, ops: Any) -> Matrix3:
    """Broyden's good update of H ≈ J⁻¹ from a torso step Δp and the COM change Δc:
    H ← H + (Δp − H·Δc)·Δpᵀ·H / (Δpᵀ·H·Δc). Skipped (H kept) where the step is degenerate."""
    hdc = torso_shift(h, dc)
    u = (dp[0] - hdc[0], dp[1] - hdc[1], dp[2] - hdc[2])
    # wᵀ = Δpᵀ·H
    w = (dp[0] * h[0] + dp[1] * h[3] + dp[2] * h[6],
         dp[0] * h[1] + dp[1] * h[4] + dp[2] * h[7],
         dp[0] * h[2] + dp[1] * h[5] + dp[2] * h[8])
    denom = dp[0] * hdc[0] + dp[1] * hdc[1] + dp[2] * hdc[2]
    scale = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]
    # a denominator tiny against |Δp|² means a step the COM barely followed: do not trust it
    ok = abs(denom) > 1e-3 * scale
    inv = ops.where(ok, 1.0 / ops.where(ok, denom, 1.0), 0.0)
    return tuple(h[3 * i + j] + u[i] * w[j] * inv for i in range(3) for j in range(3))
