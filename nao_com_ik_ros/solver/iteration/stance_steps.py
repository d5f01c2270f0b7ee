"""The planted stances' first-order model and the two steps taken on it (section 2).

At a posture of a planted stance (``planted_surface``: a function of the torso position p
alone) :class:`Linearisation` takes the COM X_c(p) and the constraints g(p) ≤ 0 (joint
limits in the smooth form of ``leg_linearisation``, reach and h's limits) with their
Jacobians in closed form: the legs' (``leg_linearisation``) with the frames held, and the
completion's (ψ, h) by implicit differentiation, ∂(ψ, h)/∂p = −J_q⁻¹·J_p
of the yaw conditions, through ∂/∂ψ in closed form (the torso turning about W's z is, to a
leg, a torso shift of e_z × (A − p), and turns the COM about p) and ∂/∂h by one difference.
On it:

    z = argmin ‖r + A·z‖² + λs‖z‖²  s.t.  b + B·z ≤ 0          (:func:`qp_step`)

section 2's damped step with the limits linearised (r the COM residual, A = ∂X_c/∂p, b and
B the constraints and their gradients), by a small primal active set; and the paper's clamp
generalised, a least-norm step back onto the violated constraints along their gradients
(:func:`restore_step`). ``stance_modes`` runs the search with them.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..numerics.small_systems import inverse_3x3 as _inverse
from ..numerics.small_systems import solve_small as _solve_small
from ..legs.leg_linearisation import linearise_legs, smooth_limits
from ..stances.planted_surface import PostureSurface
from ..stances.stance_postures import StanceEvaluation, StancePostures

LIMIT_MARGIN = 1e-9  #: rad (m for reach) kept inside a bound by a correction
PROBE = 1e-6  #: rad: the difference in h


def limits(ps: StancePostures, ev: StanceEvaluation) -> list[float]:
    """g at ``ev``: the legs' limits in the smooth form (22) and h's (2)."""
    return smooth_limits(ps.sm.legs, ev.legs) + [ev.hyp - ps.sm.hyp_upper, ps.sm.hyp_lower - ev.hyp]


class Linearisation:
    """COM and constraints and their gradients in p at one posture (module doc)."""

    def __init__(self, surface: PostureSurface, ev: StanceEvaluation) -> None:
        ps = surface.ps
        sm = ps.sm
        p = ev.p
        jc, jg, _, shares = linearise_legs(sm.leg_gradients, ev.frames, p, ev.legs, 1.0 / sm.mass,
                                           sm.nominal_jacobian)
        g0 = limits(ps, ev)
        jc, jg = _through_completion(surface, ev, jc, jg, shares, g0)
        self.ev, self.com, self.g = ev, np.array(ev.com), np.array(g0)
        self.jc, self.jg = np.array(jc), np.array(jg)
        self.rows = jg  #: the constraint gradients by rows, as floats


def _through_completion(surface: PostureSurface, ev: StanceEvaluation, jc: list, jg: list, shares: list,
                        g0: list[float]) -> tuple[list, list]:
    """∂X_c/∂p and ∂g/∂p on the planted surface, from those with ψ and h held (``jc``, ``jg``;
    ``shares`` each leg's part of ``jc``): plus ∂/∂ψ·∂ψ/∂p + ∂/∂h·∂h/∂p, the completion's
    sensitivity by implicit differentiation of the yaw conditions (module doc)."""
    ps, p = surface.ps, ev.p
    s = surface.sensitivity_at(ev)
    s_psi, s_h = s[:3], s[3:]
    # ∂/∂ψ: leg i sees a torso shift t_i = e_z × (A_i − p); the COM turns about p
    c = ev.com
    dc_psi = [-(c[1] - p[1]), c[0] - p[0], 0.0]
    dg_psi = [0.0] * len(g0)
    for i, ankle in enumerate(ps.ankles):
        t = (-(ankle[1] - p[1]), ankle[0] - p[0], 0.0)
        for r in (5 * i, 5 * i + 1, 5 * i + 2, 5 * i + 3, 5 * i + 4,
                  10 + 5 * i, 11 + 5 * i, 12 + 5 * i, 13 + 5 * i, 14 + 5 * i, 20 + i):
            row = jg[r]
            dg_psi[r] = row[0] * t[0] + row[1] * t[1]
        for k, row in enumerate(shares[i]):
            dc_psi[k] += row[0] * t[0] + row[1] * t[1]
    # ∂/∂h: one posture with h moved, its frames with it (h's own limits: ±1)
    probe = ps.evaluate((p[0], p[1], p[2], ev.psi, ev.hyp + PROBE))
    dg_h = [(a - b) / PROBE for a, b in zip(limits(ps, probe), g0)]
    dc_h = [(probe.com[k] - c[k]) / PROBE for k in range(3)]
    jg = jg + [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    return ([[row[k] + a * s_psi[k] + b * s_h[k] for k in range(3)] for row, a, b in zip(jc, dc_psi, dc_h)],
            [[row[k] + a * s_psi[k] + b * s_h[k] for k in range(3)] for row, a, b in zip(jg, dg_psi, dg_h)])


def qp_step(a: np.ndarray, r: np.ndarray, b: np.ndarray, bg: np.ndarray, damping: float) -> np.ndarray:
    """min ‖r + A·z‖² + λs‖z‖²  s.t.  b + B·z ≤ 0, by a small primal active set (the current
    point z = 0 is feasible: b ≤ 0). On plain floats: three unknowns, a few dozen rows."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    r0, r1, r2 = r.tolist()
    q = [[a00 * a00 + a10 * a10 + a20 * a20, a00 * a01 + a10 * a11 + a20 * a21, a00 * a02 + a10 * a12 + a20 * a22],
         [0.0, a01 * a01 + a11 * a11 + a21 * a21, a01 * a02 + a11 * a12 + a21 * a22],
         [0.0, 0.0, a02 * a02 + a12 * a12 + a22 * a22]]
    q[1][0], q[2][0], q[2][1] = q[0][1], q[0][2], q[1][2]
    lam = damping * ((q[0][0] + q[1][1] + q[2][2]) / 3.0 + 1e-300)
    for i in range(3):
        q[i][i] += lam
    qi = _inverse(q)
    c = (a00 * r0 + a10 * r1 + a20 * r2, a01 * r0 + a11 * r1 + a21 * r2, a02 * r0 + a12 * r1 + a22 * r2)
    free = [-(qi[i][0] * c[0] + qi[i][1] * c[1] + qi[i][2] * c[2]) for i in range(3)]
    rows, bounds = bg.tolist(), b.tolist()
    size = [math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) + 1e-300 for g in rows]
    working: list[int] = []
    step = free
    for _ in range(9):
        worst, most = -1, -math.inf
        for i, (g, bound, length) in enumerate(zip(rows, bounds, size)):
            if i in working:
                continue
            excess = (bound + g[0] * step[0] + g[1] * step[1] + g[2] * step[2]) / length
            if excess > most:
                worst, most = i, excess
        if most <= 1e-12:
            return np.array(step)
        if len(working) == 3:
            break
        working.append(worst)
        while working:
            w = [[qi[i][0] * rows[k][0] + qi[i][1] * rows[k][1] + qi[i][2] * rows[k][2] for i in range(3)]
                 for k in working]  # columns of Q⁻¹·G_Wᵀ
            gram = [[wa[0] * rows[k][0] + wa[1] * rows[k][1] + wa[2] * rows[k][2] for wa in w] for k in working]
            rhs = [rows[k][0] * free[0] + rows[k][1] * free[1] + rows[k][2] * free[2] + bounds[k] for k in working]
            mu = _solve_small(gram, rhs)
            if mu is None:  # nearly dependent rows: least squares, as ever
                mu = np.linalg.lstsq(np.array(gram), np.array(rhs), rcond=None)[0].tolist()
            if min(mu) >= 0.0:
                step = [free[i] - sum(m * wa[i] for m, wa in zip(mu, w)) for i in range(3)]
                break
            del working[mu.index(min(mu))]
        else:
            step = free
    # cycling or degenerate: the longest fraction of the free step that stays inside
    fraction = 1.0
    for g, bound in zip(rows, bounds):
        growth = g[0] * free[0] + g[1] * free[1] + g[2] * free[2]
        if growth > 0.0:
            fraction = min(fraction, -bound / growth)
    return np.array(free) * max(0.0, fraction)


def restore_step(surface: PostureSurface, ev: StanceEvaluation,
                 lin: Linearisation) -> Optional[StanceEvaluation]:
    """One least-norm step from ``ev`` onto the violated constraints along ``lin``'s
    gradients (the paper's clamp, on the torso position)."""
    g = limits(surface.ps, ev)
    violated = [i for i in (20, 21) if g[i] > 0.0] or [i for i, v in enumerate(g) if v > 0.0]
    if not violated:
        return ev
    rows = lin.rows
    c = [g[i] + LIMIT_MARGIN for i in violated]
    mu = None
    if len(violated) <= 3:  # on floats: z = Aᵀ(AAᵀ)⁻¹c, A the violated rows
        a = [rows[i] for i in violated]
        gram = [[u[0] * v[0] + u[1] * v[1] + u[2] * v[2] + (1e-18 if u is v else 0.0) for v in a] for u in a]
        mu = _solve_small(gram, c)
    if mu is not None:
        step = [sum(m * rows[i][k] for m, i in zip(mu, violated)) for k in range(3)]
    else:
        a, cc = lin.jg[violated], np.array(c)
        try:
            step = (a.T @ np.linalg.solve(a @ a.T + 1e-18 * np.eye(len(cc)), cc)).tolist()
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(a, cc, rcond=None)[0].tolist()
    if not all(math.isfinite(v) for v in step):
        return None
    p = ev.p
    return surface.at((p[0] - step[0], p[1] - step[1], p[2] - step[2]), near=ev)
