"""Both legs' constraints in their smooth form and the first-order model of the COM and the
constraints in the torso position p, the legs' frames held (``leg_derivatives``).

The 22 constraints g ≤ 0, in this order: g[0:10] the upper limits (the left leg's five
joints, then the right's), g[10:20] the lower limits, g[20:22] each leg's reach excess (m).
Hip pitch is θ − β and ankle pitch φ − θ − γ, with θ the hip–ankle line's pitch and β, γ
the thigh–line and tibia–line angles of the leg's triangle: β and γ grow like √(stretch
left), so the pitch limits curve infinitely sharply onto the reach sphere. Their
constraints are kept in the equivalent form u·|u| ≶ β² (u = θ − bound, and likewise for
the ankle), which is smooth there: same sign, same zero set, units rad². The others are
angle − bound (rad).
"""
from __future__ import annotations

import math
from typing import Callable, Optional, Sequence

from .leg_kinematics import LegBodies, LegFrame, LegSolution

STRETCHED = 1e-6  #: m from full stretch within which a leg counts as straight


def smooth_limits(legs: Sequence[LegBodies], solutions: Sequence[LegSolution]) -> list[float]:
    """g of the module doc (22 values, > 0 where violated) at the legs' ``solutions``."""
    out_upper, out_lower, reach = [], [], []
    for leg, sol in zip(legs, solutions):
        l1, l2 = leg.thigh, leg.tibia
        lo, hi = leg.lower, leg.upper
        s = min(l1 + l2 + sol.reach_excess, l1 + l2)
        beta = math.acos(max(-1.0, min(1.0, (l1 * l1 + s * s - l2 * l2) / (2.0 * l1 * s))))
        gamma = math.acos(max(-1.0, min(1.0, (l2 * l2 + s * s - l1 * l1) / (2.0 * l2 * s))))
        theta = sol.pitch + beta
        phi = sol.pitch + sol.knee + sol.ankle_pitch
        u_hi, u_lo = theta - hi[1], theta - lo[1]
        a_hi, a_lo = phi - theta - hi[3], phi - theta - lo[3]
        out_upper += [sol.roll - hi[0], u_hi * abs(u_hi) - beta * beta, sol.knee - hi[2],
                      a_hi * abs(a_hi) - gamma * gamma, sol.ankle_roll - hi[4]]
        out_lower += [lo[0] - sol.roll, beta * beta - u_lo * abs(u_lo), lo[2] - sol.knee,
                      gamma * gamma - a_lo * abs(a_lo), lo[4] - sol.ankle_roll]
        reach.append(sol.reach_excess)
    return out_upper + out_lower + reach


def linearise_legs(leg_gradients: Sequence[Callable], frames: Sequence[LegFrame], p: Sequence[float],
                   solutions: Sequence[LegSolution], inverse_mass: float,
                   nominal_jacobian: Optional[Sequence[Sequence[float]]] = None,
                   axes: Optional[Sequence[Sequence[float]]] = None) -> tuple:
    """∂X_c/∂p (3×3, by rows), ∂g/∂p (22×3, by rows, g of :func:`smooth_limits`), whether a
    leg is at full stretch, each leg's share of ∂X_c/∂p (3×3 each, by rows), and with the
    legs' HipYawPitch ``axes`` (in their pelvis frames) ∂g/∂h (22,) and the legs' ∂(mass
    moment)/∂h (3,, kg·m, W), their frames turning with h (None without ``axes``).

    With a leg at full stretch the COM moves like √(distance) inwards from the reach sphere,
    but smoothly along it: its response along the sphere's normal n is then
    ``nominal_jacobian``'s (the model's ∂X_c/∂p), J = J_t·(I − n·nᵀ) + J_nominal·n·nᵀ, J_t the
    closed form without the stretched leg's terms through s."""
    slack = (-solutions[0].reach_excess, -solutions[1].reach_excess)
    straight = 0 if slack[0] <= slack[1] else 1
    stretched = slack[straight] < STRETCHED and nominal_jacobian is not None
    jac = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    upper, lower, reach, shares = [], [], [], []
    h_upper, h_lower, h_moment = [], [], [0.0, 0.0, 0.0]
    k = inverse_mass
    for i, (gradients, frame, sol) in enumerate(zip(leg_gradients, frames, solutions)):
        if axes is None:
            up, lo, normal, moment, along_s = gradients(frame, p, sol)
        else:
            up, lo, normal, moment, along_s, (hu, hl, hm) = gradients(frame, p, sol, True, axes[i])
            h_upper += hu
            h_lower += hl
            h_moment = [h_moment[0] + hm[0], h_moment[1] + hm[1], h_moment[2] + hm[2]]
        upper += up
        lower += lo
        reach.append(normal)
        through_s = 0.0 if stretched and i == straight else k
        share = []
        for row, dm, c in zip(jac, moment, along_s):
            c *= through_s
            part = [k * dm[0] + c * normal[0], k * dm[1] + c * normal[1], k * dm[2] + c * normal[2]]
            row[0] += part[0]
            row[1] += part[1]
            row[2] += part[2]
            share.append(part)
        shares.append(share)
    if stretched:
        n = reach[straight]  # outwards, unit
        along = [sum(nominal_jacobian[r][c] * n[c] for c in range(3)) for r in range(3)]
        for row, a in zip(jac, along):
            dot = row[0] * n[0] + row[1] * n[1] + row[2] * n[2]
            row[0] += (a - dot) * n[0]
            row[1] += (a - dot) * n[1]
            row[2] += (a - dot) * n[2]
    by_h = None if axes is None else (h_upper + h_lower + [0.0, 0.0], h_moment)
    return jac, upper + lower + reach, stretched, shares, by_h
