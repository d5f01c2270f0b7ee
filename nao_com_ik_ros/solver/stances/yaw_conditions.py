"""The planted feet's yaw conditions in closed form, with their exact derivatives, for one
posture (floats) or many (numpy arrays): ``ops`` is ``numerics.array_ops``' SCALAR or ARRAY.

Below the hip roll a leg is three pitch joints about one axis k, and the ankle lies in the
plane through the hip normal to k; k is also normal to the hip-roll axis x_P (eq. 9). So
k ∥ x_P × d, with d = A − p − R·o the ankle seen from the hip (o the hip in the torso
frame, R = Rz(ψ)·R₀ the torso's rotation, R₀ = Ry(θ)·Rx(φ)), and the flat sole's x axis
is the horizontal direction normal to k. The foot points at its yaw θ* when

    f(p, ψ, h) = (x_P × d) · e_θ* = 0,   x_P = R·Rh(h)·e_x,   e_θ* = (cos θ*, sin θ*, 0)

(f ≈ −|k|·sin(θ − θ*), |k| about the leg's length). Its derivatives are a few products:
∂f/∂p = −(e_θ* × x_P); ∂/∂ψ turns x_P and R·o about W's z; ∂/∂h turns x_P about the
joint's axis R·n_h.
"""
from __future__ import annotations

from typing import Any, Sequence

from .stance_postures import StanceModel


def _turned(r: Sequence[Any], v: Sequence[float]) -> tuple[Any, Any, Any]:
    return (r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2])


def foot_terms(sm: StanceModel, r0: Sequence[Any], ankles: Sequence[Sequence[Any]],
               yaw_targets: Sequence[Any], ops: Any) -> tuple:
    """What :func:`yaw_conditions` needs of a stance, per leg: R₀·o, R₀·n_h, n_h, the ankle,
    (cos θ*, sin θ*) and n_h·n_hᵀ. ``r0``: R₀'s 9 entries (floats, or arrays of N rows)."""
    return tuple((_turned(r0, o), _turned(r0, n), n, ankle, (ops.cos(t), ops.sin(t)), nn)
                 for o, n, ankle, t, (nn, _) in zip(sm.hip_origins, sm.axes, ankles, yaw_targets, sm.axis_terms))


def sensitivity(inverse: Sequence[Any], gl: Sequence[Any], gr: Sequence[Any]) -> tuple:
    """∂(ψ, h)/∂p = −J_q⁻¹·J_p, implicit differentiation of (f_L, f_R) = 0: from J_q⁻¹'s
    entries (row-major) and each foot's row of :func:`yaw_conditions`; 6 entries, ∂ψ/∂p then ∂h/∂p."""
    i00, i01, i10, i11 = inverse
    return (-(i00 * gl[0] + i01 * gr[0]), -(i00 * gl[1] + i01 * gr[1]), -(i00 * gl[2] + i01 * gr[2]),
            -(i10 * gl[0] + i11 * gr[0]), -(i10 * gl[1] + i11 * gr[1]), -(i10 * gl[2] + i11 * gr[2]))


def yaw_conditions(ops: Any, r0: Sequence[Any], legs: tuple, px: Any, py: Any, pz: Any, psi: Any, h: Any) -> tuple:
    """(f_L, f_R) of the module doc (m) and, per foot, (∂f/∂p_x, ∂f/∂p_y, ∂f/∂p_z, ∂f/∂ψ, ∂f/∂h),
    at torso position (px, py, pz), torso yaw ψ and HipYawPitch h."""
    r0_, r1, r2, r3, r4, r5, r6, r7, r8 = r0
    cy, sy = ops.cos(psi), ops.sin(psi)
    c, s = ops.cos(h), ops.sin(h)
    v = 1.0 - c
    values, rows = [], []
    for (ox, oy, oz), (mx, my, mz), (_, ny, nz), (ax, ay, az), (ec, es), nn in legs:
        # Rh·e_x (Rodrigues, eq. 3), into W by R = Rz(ψ)·R₀; R·o; R·n_h
        tx, ty, tz = c + v * nn[0], nz * s + v * nn[3], -ny * s + v * nn[6]
        xx, xy, xz = r0_ * tx + r1 * ty + r2 * tz, r3 * tx + r4 * ty + r5 * tz, r6 * tx + r7 * ty + r8 * tz
        xx, xy = cy * xx - sy * xy, sy * xx + cy * xy
        qx, qy = cy * ox - sy * oy, sy * ox + cy * oy
        mx, my = cy * mx - sy * my, sy * mx + cy * my
        dx, dy, dz = ax - px - qx, ay - py - qy, az - pz - oz
        kx, ky = xy * dz - xz * dy, xz * dx - xx * dz  # x_P × d (its z part meets e_θ's 0)
        values.append(kx * ec + ky * es)
        # ∂/∂ψ: x_P → e_z × x_P = (−x_y, x_x, 0), d → −e_z × R·o = (q_y, −q_x, 0)
        dkx, dky = xx * dz + xz * qx, xy * dz + xz * qy
        # ∂/∂h: x_P → (R·n_h) × x_P
        ux, uy, uz = my * xz - mz * xy, mz * xx - mx * xz, mx * xy - my * xx
        hkx, hky = uy * dz - uz * dy, uz * dx - ux * dz
        rows.append((-(es * xz), ec * xz, es * xx - ec * xy, dkx * ec + dky * es, hkx * ec + hky * es))
    return (values[0], values[1]), (rows[0], rows[1])
