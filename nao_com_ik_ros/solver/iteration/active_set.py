"""One step of the constrained search: eq. 1's step with the limits linearised.

At a feasible torso position with COM residual r = X_c − X_tc, COM Jacobian J and the
constraints' first-order model g + G·δ ≤ 0 (``feasible_set``), the step δ solves the
small convex QP

    min  ‖r + J·δ‖² + λ·s·‖δ‖² + κ·(u·δ)²   s.t.   G·δ ≤ −g − margin,   ‖δ‖ ≤ radius    (1)

(s = tr(JᵀJ)/3, λ tiny: the map is nearly linear, this is Gauss–Newton) — eq. 1's LM
step δ₀ = −Q⁻¹·Jᵀr where no constraint stops it. κ·u·uᵀ is the caller's estimate of the
term Gauss–Newton leaves out of the Lagrangian's Hessian, Σ μ_j·∇²g_j, along the last
step's direction u: on a curved boundary it is what keeps a step along the boundary from
promising more than the boundary gives. With three unknowns at most three constraints
are active, and a primal active-set walk finds δ exactly in a few iterations: from δ = 0
(feasible) head for the least cost on the working set's boundaries, δ_W = δ₀ −
Q⁻¹G_Wᵀ·μ with (G_W Q⁻¹ G_Wᵀ)·μ = G_W·δ₀ + g_W + margin (Q = JᵀJ + λsI + κ·u·uᵀ); stop at
the first constraint in the way (it joins W) or at the trust radius; at W's optimum
release a constraint whose multiplier μ is negative, or stop (KKT). Plain floats: numpy
costs more than it saves on three unknowns.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence

from ..numerics.small_systems import inverse_3x3, solve_small

_DAMPING = 1e-9  #: λ of eq. 1 relative to tr(JᵀJ)/3


#: a curvature estimate of (1): κ (per m², in the cost's units) along the unit direction u
Curvature = Optional[tuple[float, tuple[float, float, float]]]


def constrained_step(jacobian: Sequence[Sequence[float]], residual: Sequence[float], values: Sequence[float],
                     gradients: Sequence[Sequence[float]], radius: float, margins: Sequence[float],
                     curvature: Curvature = None) -> tuple[list[float], list[tuple[int, float]]]:
    """δ of (1) within ``radius`` (m): ``jacobian`` J (3, 3) by rows, ``residual`` r (3,),
    ``values`` g (22,), ``gradients`` G (22, 3) by rows, ``margins`` (22,) kept inside each
    bound, ``curvature`` (κ, u) or None. Returns δ and the working set's constraints at
    the end with their multipliers μ: (index into g, μ) pairs."""
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = jacobian
    r0, r1, r2 = residual
    # Q = JᵀJ (plus a trace-relative λ of eq. 1 so it is never singular), c = Jᵀr
    q00 = j00 * j00 + j10 * j10 + j20 * j20
    q11 = j01 * j01 + j11 * j11 + j21 * j21
    q22 = j02 * j02 + j12 * j12 + j22 * j22
    lam = _DAMPING * (q00 + q11 + q22) / 3.0
    q01, q02 = j00 * j01 + j10 * j11 + j20 * j21, j00 * j02 + j10 * j12 + j20 * j22
    q12 = j01 * j02 + j11 * j12 + j21 * j22
    q = [[q00 + lam, q01, q02], [q01, q11 + lam, q12], [q02, q12, q22 + lam]]
    if curvature is not None:
        kappa, u = curvature
        for i in range(3):
            for k in range(3):
                q[i][k] += kappa * u[i] * u[k]
    qi = inverse_3x3(q)  # Q⁻¹
    c = [j00 * r0 + j10 * r1 + j20 * r2, j01 * r0 + j11 * r1 + j21 * r2, j02 * r0 + j12 * r1 + j22 * r2]
    free = [-(qi[i][0] * c[0] + qi[i][1] * c[1] + qi[i][2] * c[2]) for i in range(3)]  # eq. 1
    # only constraints that a step of this radius can reach matter; δ = 0 is feasible
    # within a margin, so a bound already crossed by less than that counts as 0
    reach = 4.0 * radius * radius
    rows, bounds, index = [], [], []
    for j, (row, g, margin) in enumerate(zip(gradients, values, margins)):
        bound = -g - margin
        if bound <= 0.0:
            bound = 0.0
        elif bound * bound > reach * (row[0] * row[0] + row[1] * row[1] + row[2] * row[2]):
            continue
        rows.append(row)
        bounds.append(bound)
        index.append(j)
    count = len(rows)
    dots = [0.0] * count  # row · step
    held = [False] * count
    s0 = s1 = s2 = 0.0  # the step
    f0, f1, f2 = free
    working: list[int] = []  # indices into rows
    towards: list[tuple[float, float, float]] = []  # Q⁻¹·row of each, the columns of Q⁻¹G_Wᵀ
    mu: list[float] = []

    def multipliers() -> list[tuple[int, float]]:  # W's constraints (indices into g) and their μ
        return [(index[a], m) for a, m in zip(working, mu)]

    for _ in range(12):
        mu = []
        g0, g1, g2 = f0, f1, f2
        if working:
            gram = [[w[0] * rows[b][0] + w[1] * rows[b][1] + w[2] * rows[b][2] for b in working] for w in towards]
            rhs = [rows[a][0] * f0 + rows[a][1] * f1 + rows[a][2] * f2 - bounds[a] for a in working]
            mu = solve_small(gram, rhs)
            if mu is None:  # dependent planes: the last one added adds nothing
                return [s0, s1, s2], []
            for m, w in zip(mu, towards):
                g0, g1, g2 = g0 - m * w[0], g1 - m * w[1], g2 - m * w[2]
        v0, v1, v2 = g0 - s0, g1 - s1, g2 - s2  # the move to W's optimum
        mm = v0 * v0 + v1 * v1 + v2 * v2
        if mm <= 1e-24:
            if not mu or min(mu) >= 0.0:
                return [s0, s1, s2], multipliers()  # KKT: no feasible direction lowers the cost
            k = mu.index(min(mu))
            held[working.pop(k)] = False
            towards.pop(k)
            continue
        # the trust radius: ‖step + α·move‖ = radius
        sm = s0 * v0 + s1 * v1 + s2 * v2
        ss = s0 * s0 + s1 * s1 + s2 * s2
        alpha = (-sm + math.sqrt(max(sm * sm - mm * (ss - radius * radius), 0.0))) / mm
        if alpha > 1.0:
            alpha = 1.0
        hit = -1
        rates = []
        for k in range(count):
            row = rows[k]
            rate = row[0] * v0 + row[1] * v1 + row[2] * v2
            rates.append(rate)
            if rate > 1e-15 and not held[k]:
                slack = bounds[k] - dots[k]
                ratio = (slack if slack > 0.0 else 0.0) / rate
                if ratio < alpha:
                    alpha, hit = ratio, k
        s0, s1, s2 = s0 + alpha * v0, s1 + alpha * v1, s2 + alpha * v2
        dots = [d + alpha * r for d, r in zip(dots, rates)]
        if hit < 0:
            if alpha < 1.0:
                return [s0, s1, s2], multipliers()  # at the trust radius
            continue  # at W's optimum: check the multipliers
        if len(working) == 3:  # degenerate: more than three planes through one point
            return [s0, s1, s2], multipliers()
        row = rows[hit]
        working.append(hit)
        held[hit] = True
        towards.append(tuple(qi[i][0] * row[0] + qi[i][1] * row[1] + qi[i][2] * row[2] for i in range(3)))
    return [s0, s1, s2], multipliers()
