"""First derivatives of the closed-form leg (eq. 9–14) with respect to the torso position.

The constrained search linearises the COM and the 22 constraints at every step
(``feasible_set``); here that is done in closed form instead of by three probe solutions.
In the pelvis frame the leg sees the ankle at v = q − M·p (∂v/∂p = −M), and everything
the constraints need is a function of three numbers of v:

    s = ‖v‖ (hip–ankle distance),  roll = atan2(v_y, −v_z),  θ = atan2(−v_x, ρ), ρ = √(v_y² + v_z²)

with ∇s = v/s, ∇roll = (0, −v_z, v_y)/ρ², ∇θ = (−ρ, v_x v_y/ρ, v_x v_z/ρ)/s². The leg's
triangle gives β(s) and γ(s), the thigh's and tibia's angles to the hip–ankle line
(knee = β + γ), with

    dβ/ds = −(s² − l1² + l2²)/(2 l1 l2 s sin k),   dγ/ds = −(s² − l2² + l1²)/(2 l1 l2 s sin k),

both infinite at full stretch: the pitch limits are kept in the smooth forms of
``TorsoSpace.values`` (u·|u| ≶ β², whose s-derivative 2β·dβ/ds stays finite), and the
COM's part along ∇s is returned separately so that the caller can replace it at full
stretch. Sole flat (eq. 9, 14) makes ankle roll and the foot's total pitch φ functions
of roll alone. The leg's mass moment (``leg_kinematics``) is differentiated term by term.
"""
from __future__ import annotations

import math
from typing import Callable, Optional

from .leg_kinematics import LegBodies, LegFrame, LegSolution

Row = list[float]
#: (constraint gradients: 5 upper, 5 lower, reach — by rows in W, per m; ∂(moment)/∂p
#: without the terms through s (3×3, kg); the coefficients of ∂s/∂p in it (3,, kg·m/m))
LegGradients = tuple[list[Row], list[Row], Row, list[Row], Row]

_MIN_SIN_KNEE = 1e-3  #: sin(knee) floor: the knee-limit gradients stay finite at full stretch


def scalar_leg_gradients(b: LegBodies) -> Callable[..., LegGradients]:
    """The derivatives of one leg's constraints and mass moment at a torso position, on
    Python floats, the leg's constants bound once (like ``scalar_leg_solver``); with
    ``moment=False`` the constraints' alone (the moment's two parts left empty; with an
    ``axis``, the constraints' ∂/∂h too)."""
    l1, l2 = b.thigh, b.tibia
    l1l2 = l1 * l2
    lo, hi = b.lower, b.upper
    (_, _, _), (t0, _, t2), (b0, _, b2), (a0, _, a2), (f0, f1, f2) = b.first_moments
    l1_tibia, ankle_mass, af0 = l1 * b.tibia_mass, b.ankle_mass, a0 + f0
    sqrt, atan2, sin, cos = math.sqrt, math.atan2, math.sin, math.cos

    def gradients(f: LegFrame, p: tuple[float, float, float], sol: LegSolution, moment: bool = True,
                  axis: Optional[tuple[float, float, float]] = None) -> LegGradients:
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = f.m
        px, py, pz = p
        x = f.q[0] - (m0 * px + m1 * py + m2 * pz)
        y = f.q[1] - (m3 * px + m4 * py + m5 * pz)
        z = f.q[2] - (m6 * px + m7 * py + m8 * pz)
        w2 = y * y + z * z
        rho = sqrt(w2)
        s2 = w2 + x * x
        s = sqrt(s2)
        ck = (s2 - l1 * l1 - l2 * l2) / (2.0 * l1l2)
        sk = sqrt(max(1.0 - ck * ck, 0.0))
        sk_floor = sk if sk > _MIN_SIN_KNEE else _MIN_SIN_KNEE
        beta = atan2(l2 * sk, l1 + l2 * ck)
        gamma = sol.knee - beta
        theta = sol.pitch + beta
        ca, sa = cos(sol.roll), sin(sol.roll)
        n0, n1, n2 = f.n
        ny, nz = ca * n1 + sa * n2, -sa * n1 + ca * n2
        cr = sqrt(max(1.0 - ny * ny, 1e-300))
        phi = atan2(n0, nz)
        dphi = n0 * ny / (n0 * n0 + nz * nz)  # dφ/droll
        dar = -nz / cr  # d(ankle roll)/droll
        # ∇ in p of v's components (−rows of M), then of s, ρ, roll and θ
        yx, yy, yz = y * -m3 + z * -m6, y * -m4 + z * -m7, y * -m5 + z * -m8  # y·∇y + z·∇z
        gs = ((x * -m0 + yx) / s, (x * -m1 + yy) / s, (x * -m2 + yz) / s)
        gq = (yx / rho, yy / rho, yz / rho)  # ∇ρ
        gr = ((y * -m6 + z * m3) / w2, (y * -m7 + z * m4) / w2, (y * -m8 + z * m5) / w2)
        gt = ((rho * m0 + x * gq[0]) / s2, (rho * m1 + x * gq[1]) / s2, (rho * m2 + x * gq[2]) / s2)
        # the smooth pitch forms: d(β²)/ds, d(γ²)/ds (β/sin k → l2/s, γ/sin k → l1/s at stretch)
        rb = beta / sk if sk > 1e-9 else l2 / s
        rg = gamma / sk if sk > 1e-9 else l1 / s
        db2 = -rb * (s2 - l1 * l1 + l2 * l2) / (l1l2 * s)
        dg2 = -rg * (s2 - l2 * l2 + l1 * l1) / (l1l2 * s)
        dknee = -s / (l1l2 * sk_floor)  # d(knee)/ds
        e_hi, e_lo = 2.0 * abs(theta - hi[1]), 2.0 * abs(theta - lo[1])
        c_hi, c_lo = 2.0 * abs(phi - theta - hi[3]), 2.0 * abs(phi - theta - lo[3])
        gpt = (dphi * gr[0] - gt[0], dphi * gr[1] - gt[1], dphi * gr[2] - gt[2])  # ∇(φ − θ)
        upper = [list(gr),
                 [e_hi * gt[0] - db2 * gs[0], e_hi * gt[1] - db2 * gs[1], e_hi * gt[2] - db2 * gs[2]],
                 [dknee * gs[0], dknee * gs[1], dknee * gs[2]],
                 [c_hi * gpt[0] - dg2 * gs[0], c_hi * gpt[1] - dg2 * gs[1], c_hi * gpt[2] - dg2 * gs[2]],
                 [dar * gr[0], dar * gr[1], dar * gr[2]]]
        lower = [[-gr[0], -gr[1], -gr[2]],
                 [db2 * gs[0] - e_lo * gt[0], db2 * gs[1] - e_lo * gt[1], db2 * gs[2] - e_lo * gt[2]],
                 [-dknee * gs[0], -dknee * gs[1], -dknee * gs[2]],
                 [dg2 * gs[0] - c_lo * gpt[0], dg2 * gs[1] - c_lo * gpt[1], dg2 * gs[2] - c_lo * gpt[2]],
                 [-dar * gr[0], -dar * gr[1], -dar * gr[2]]]
        if not moment:
            if axis is None:
                return upper, lower, list(gs), [], []
            h_upper, h_lower, _ = by_h(axis, x, y, z, w2, rho, s2, n0, n1, n2, ny, nz, ca, sa, cr,
                                       (e_hi, e_lo, c_hi, c_lo))
            return upper, lower, list(gs), [], [], (h_upper, h_lower, None)

        # the mass moment h (hip-roll frame, ``leg_kinematics``) term by term: with
        # pitch = θ − β(s) and pitch + knee = θ + γ(s), each component of h in P is
        # α_θ·∇θ + α_roll·∇roll + α_x·∇v_x + α_ρ·∇ρ, plus α_s·∇s (the part through s)
        pitch, pk = sol.pitch, sol.pitch + sol.knee
        sb, cb, sbk, cbk, sp, cp = sin(pitch), cos(pitch), sin(pk), cos(pk), sin(phi), cos(phi)
        fz = -ny * f1 + cr * f2
        dfy = -ny * nz / cr * f1 + nz * f2  # d(foot's y moment)/droll
        dfz = -nz * f1 - ny * nz / cr * f2
        mx, my, mz = sol.moment
        hp1, hp2 = m3 * mx + m4 * my + m5 * mz, m6 * mx + m7 * my + m8 * mz  # M·moment: h in P
        x_pitch, x_pk = -sb * t0 + cb * t2 - l1_tibia * cb, -sbk * b0 + cbk * b2
        z_pitch, z_pk = -cb * t0 - sb * t2 + l1_tibia * sb, -cbk * b0 - sbk * b2
        x_roll = (-sp * af0 + cp * (a2 + fz)) * dphi + sp * dfz
        z_roll = (-cp * af0 - sp * (a2 + fz)) * dphi + cp * dfz
        x_s = x_pitch * (s2 - l1 * l1 + l2 * l2) - x_pk * (s2 - l2 * l2 + l1 * l1)
        z_s = z_pitch * (s2 - l1 * l1 + l2 * l2) - z_pk * (s2 - l2 * l2 + l1 * l1)
        per_s = 1.0 / (2.0 * l1l2 * s * sk_floor)  # −dβ/ds = (s² − l1² + l2²)·per_s, likewise γ
        # h in P = (h_x, cos r·h_y − sin r·h_z, sin r·h_y + cos r·h_z), turned with the roll
        a_t = (x_pitch + x_pk, -sa * (z_pitch + z_pk), ca * (z_pitch + z_pk))
        a_r = (x_roll, ca * dfy - sa * z_roll - hp2, sa * dfy + ca * z_roll + hp1)
        a_q = (0.0, sa * ankle_mass, -ca * ankle_mass)
        a_s = (x_s * per_s, -sa * z_s * per_s, ca * z_s * per_s)
        # moment in W = Mᵀ·h: each coefficient turned by Mᵀ, rows combined
        rows, along_s = [], []
        for i in range(3):
            u0, u1, u2 = (m0, m3, m6) if i == 0 else (m1, m4, m7) if i == 1 else (m2, m5, m8)
            ct = u0 * a_t[0] + u1 * a_t[1] + u2 * a_t[2]
            cq = u0 * a_r[0] + u1 * a_r[1] + u2 * a_r[2]
            cx = u0 * ankle_mass  # h_x's ankle-mass term: ∇v_x = −(m0, m1, m2)
            cw = u1 * a_q[1] + u2 * a_q[2]
            rows.append([ct * gt[0] + cq * gr[0] - cx * m0 + cw * gq[0],
                           ct * gt[1] + cq * gr[1] - cx * m1 + cw * gq[1],
                           ct * gt[2] + cq * gr[2] - cx * m2 + cw * gq[2]])
            along_s.append(u0 * a_s[0] + u1 * a_s[1] + u2 * a_s[2])
        if axis is None:
            return upper, lower, list(gs), rows, along_s
        h_upper, h_lower, (dx, dy, dz, droll, drho, dtheta, dny, dphi_h) = by_h(
            axis, x, y, z, w2, rho, s2, n0, n1, n2, ny, nz, ca, sa, cr, (e_hi, e_lo, c_hi, c_lo))
        e0, e1, e2 = axis
        # the moment in P: θ's share, the turn with the roll, φ's and the foot roll's (n_y),
        # the ankle mass's; in W, Mᵀ·(that + a × h_P) (M turns with h too)
        fz_ny, fy_ny = -f1 - ny * f2 / cr, f2 - ny * f1 / cr
        x_e = (-sp * af0 + cp * (a2 + fz)) * dphi_h + sp * fz_ny * dny
        z_e = (-cp * af0 - sp * (a2 + fz)) * dphi_h + cp * fz_ny * dny
        y_e = fy_ny * dny
        hp0 = m0 * mx + m1 * my + m2 * mz
        u_x = a_t[0] * dtheta + x_e + ankle_mass * dx + e1 * hp2 - e2 * hp1
        u_y = a_t[1] * dtheta + ca * y_e - sa * z_e - hp2 * droll + a_q[1] * drho + e2 * hp0 - e0 * hp2
        u_z = a_t[2] * dtheta + sa * y_e + ca * z_e + hp1 * droll + a_q[2] * drho + e0 * hp1 - e1 * hp0
        turned = (m0 * u_x + m3 * u_y + m6 * u_z, m1 * u_x + m4 * u_y + m7 * u_z, m2 * u_x + m5 * u_y + m8 * u_z)
        return upper, lower, list(gs), rows, along_s, (h_upper, h_lower, turned)

    def by_h(axis: tuple[float, float, float], x: float, y: float, z: float, w2: float, rho: float, s2: float,
             n0: float, n1: float, n2: float, ny: float, nz: float, ca: float, sa: float, cr: float,
             pitch_factors: tuple[float, float, float, float]) -> tuple:
        """∂/∂h of the constraints (5 upper, 5 lower), HipYawPitch turning P about ``axis``
        (a, in P) with the torso and the ankle held: v turns by −a × v and W's vertical by
        −a × n (s, the knee, the reach stay); and the intermediate derivatives the moment's needs."""
        e0, e1, e2 = axis
        e_hi, e_lo, c_hi, c_lo = pitch_factors
        dx, dy, dz = e2 * y - e1 * z, e0 * z - e2 * x, e1 * x - e0 * y
        dn0, dn1, dn2 = e2 * n1 - e1 * n2, e0 * n2 - e2 * n0, e1 * n0 - e0 * n1
        droll = (y * dz - z * dy) / w2
        drho = (y * dy + z * dz) / rho
        dtheta = (x * drho - rho * dx) / s2
        dny = nz * droll + ca * dn1 + sa * dn2
        dphi_h = (nz * dn0 - n0 * (ca * dn2 - sa * dn1 - ny * droll)) / (n0 * n0 + nz * nz)
        dankle = dphi_h - dtheta
        return ([droll, e_hi * dtheta, 0.0, c_hi * dankle, -dny / cr],
                [-droll, -e_lo * dtheta, 0.0, -c_lo * dankle, dny / cr],
                (dx, dy, dz, droll, drho, dtheta, dny, dphi_h))

    return gradients
