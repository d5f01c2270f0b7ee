"""The damped step of section 2 with the limits linearised instead of clamped afterwards.

At a feasible torso position with COM residual r = X_c − X_tc, COM Jacobian J and
constraints g + G·δ ≤ 0 (``feasible_set``), the step δ solves the small convex QP

    min  ‖r + J·δ‖² + λ·s·‖δ‖²   s.t.   G·δ ≤ −g − margin,        s = tr(JᵀJ)/3

— eq. 1's LM step δ₀ = −(JᵀJ + λsI)⁻¹·Jᵀr when no constraint stops it. With three
unknowns at most three constraints are active at the optimum, so the step is found
exactly by enumeration: for each set S of ≤ 3 candidate constraints, the δ₀ projected
in the metric Q = JᵀJ + λsI onto their boundaries,

    δ_S = δ₀ − Q⁻¹G_Sᵀ·μ,   (G_S Q⁻¹ G_Sᵀ)·μ = G_S·δ₀ + g_S + margin,

and the feasible one of least cost wins (the zero step is always feasible). Candidates
are the few constraints δ₀ would violate most, scaled by their gradient; one missing
from that list only shows up as a violation of the exact step, which the caller corrects
and the next linearisation includes.

Everything is vectorised over a leading axis of N rows (the batch solver; N = 1 for a
single solve).
"""
from __future__ import annotations

import math
from itertools import combinations
from typing import Optional, Sequence

import numpy as np

MAX_CANDIDATES = 5
_RELEVANT = 0.02  #: a constraint δ₀ leaves farther inside than this (m or rad) is no candidate
_DAMPING = 1e-9  #: λ of eq. 1 relative to tr(JᵀJ)/3 in the single-row walk
_FEASIBLE = 1e-10  #: slack allowed in the linearised constraints of a candidate step
_SUBSETS = {k: [np.array(list(combinations(range(k), size))) for size in (1, 2, 3) if size <= k]
            for k in range(1, MAX_CANDIDATES + 1)}


def linearised_step(jacobian: np.ndarray, residual: np.ndarray, values: np.ndarray,
                    gradients: np.ndarray, damping: np.ndarray, margins: np.ndarray) -> np.ndarray:
    """The QP step δ (N, 3) of the module doc.

    ``jacobian`` (N, 3, 3), ``residual`` r = X_c − X_tc (N, 3), ``values`` g (N, C),
    ``gradients`` G (N, C, 3), ``damping`` λ (N,), ``margins`` (C,) kept inside each bound."""
    n = len(residual)
    jtj = np.einsum("nki,nkj->nij", jacobian, jacobian)
    scale = np.trace(jtj, axis1=1, axis2=2) / 3.0
    q = jtj + (damping * scale)[:, None, None] * np.eye(3)
    q_inv = np.linalg.inv(q)
    free = -np.einsum("nij,nj->ni", q_inv, np.einsum("nki,nk->ni", jacobian, residual))  # eq. 1
    bounds = -values - margins  # G·δ ≤ bounds
    excess = np.einsum("nci,ni->nc", gradients, free) - bounds
    size = np.sqrt(np.einsum("nci,nci->nc", gradients, gradients)) + 1e-300
    rank = excess / size
    relevant = int((rank > -_RELEVANT).sum(axis=1).max())
    if not (excess > 0.0).any():
        return free  # no constraint stops eq. 1's step
    k = min(MAX_CANDIDATES, max(relevant, 1))
    chosen = np.argsort(-rank, axis=1)[:, :k]
    g_k = np.take_along_axis(gradients, chosen[:, :, None], axis=1)  # (N, k, 3)
    e_k = np.take_along_axis(excess, chosen, axis=1)  # (N, k)
    w = np.einsum("nij,nkj->nik", q_inv, g_k)  # Q⁻¹G_kᵀ (N, 3, k)
    gram = np.einsum("nki,nil->nkl", g_k, w)  # G_k Q⁻¹ G_kᵀ (N, k, k)
    steps = [free[:, None, :], np.zeros((n, 1, 3))]
    for subset in _SUBSETS[k]:
        s = subset.shape[1]
        b = gram[:, subset[:, :, None], subset[:, None, :]]  # (N, M, s, s)
        b = b + (1e-12 * (np.trace(b, axis1=2, axis2=3) + 1e-300))[:, :, None, None] * np.eye(s)
        mu = np.linalg.solve(b, e_k[:, subset][..., None])[..., 0]  # (N, M, s)
        steps.append(free[:, None, :] - np.einsum("nims,nms->nmi", w[:, :, subset], mu))
    steps = np.concatenate(steps, axis=1)  # (N, candidates, 3)
    violation = (np.einsum("nci,nmi->nmc", gradients, steps) - bounds[:, None, :]).max(axis=2)
    admissible = violation <= _FEASIBLE
    admissible[:, 1] = True  # the zero step: the current point is feasible
    predicted = residual[:, None, :] + np.einsum("nij,nmj->nmi", jacobian, steps)
    cost = (np.einsum("nmi,nmi->nm", predicted, predicted)
            + (damping * scale)[:, None] * np.einsum("nmi,nmi->nm", steps, steps))
    cost = np.where(admissible & np.isfinite(cost), cost, np.inf)
    return steps[np.arange(n), np.argmin(cost, axis=1)]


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


def linearised_step_one(jacobian: np.ndarray, residual: np.ndarray, values: Sequence[float],
                        gradients: np.ndarray, radius: float, margins: Sequence[float]) -> list[float]:
    """The step for one row, within ``radius`` (m), by a primal active-set walk in plain
    floats (numpy costs more than it saves on three unknowns).

    From δ = 0 (feasible: the current point is) each iteration heads for the least cost on
    the boundaries of the working set W; it stops at the first constraint in the way
    (which joins W) or at the trust radius; with nowhere to go, a constraint whose
    multiplier is negative leaves W, and with none, δ is optimal (KKT)."""
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = jacobian.tolist()
    r0, r1, r2 = residual.tolist()
    # Q = JᵀJ (plus a trace-relative λ of eq. 1 so it is never singular), c = Jᵀr
    q00 = j00 * j00 + j10 * j10 + j20 * j20
    q11 = j01 * j01 + j11 * j11 + j21 * j21
    q22 = j02 * j02 + j12 * j12 + j22 * j22
    lam = _DAMPING * (q00 + q11 + q22) / 3.0
    q = [[q00 + lam, j00 * j01 + j10 * j11 + j20 * j21, j00 * j02 + j10 * j12 + j20 * j22], [0.0, q11 + lam, 0.0],
         [0.0, 0.0, q22 + lam]]
    q[1][2] = j01 * j02 + j11 * j12 + j21 * j22
    q[1][0], q[2][0], q[2][1] = q[0][1], q[0][2], q[1][2]
    c = [j00 * r0 + j10 * r1 + j20 * r2, j01 * r0 + j11 * r1 + j21 * r2, j02 * r0 + j12 * r1 + j22 * r2]
    columns = [solve_small(q, [1.0, 0.0, 0.0]), solve_small(q, [0.0, 1.0, 0.0]), solve_small(q, [0.0, 0.0, 1.0])]
    qi = [[columns[j][i] for j in range(3)] for i in range(3)]  # Q⁻¹
    free = [-(qi[i][0] * c[0] + qi[i][1] * c[1] + qi[i][2] * c[2]) for i in range(3)]  # eq. 1
    # only constraints that a step of this radius can reach matter
    bounds = -np.asarray(values) - np.asarray(margins)
    reachable = np.flatnonzero(bounds <= 2.0 * radius * np.sqrt(np.einsum("ci,ci->c", gradients, gradients)))
    near = [(int(i), row, b if b > 0.0 else 0.0)  # δ = 0 feasible within a margin
            for i, row, b in zip(reachable.tolist(), gradients[reachable].tolist(), bounds[reachable].tolist())]
    step = [0.0, 0.0, 0.0]
    working: list[tuple[int, list[float], float]] = []
    for _ in range(12):
        mu: list[float] = []
        goal = free
        if working:
            w = [[qi[i][0] * row[0] + qi[i][1] * row[1] + qi[i][2] * row[2] for i in range(3)]
                 for _, row, _ in working]  # columns of Q⁻¹G_Wᵀ
            gram = [[wa[0] * rb[0] + wa[1] * rb[1] + wa[2] * rb[2] for _, rb, _ in working] for wa in w]
            rhs = [row[0] * free[0] + row[1] * free[1] + row[2] * free[2] - b for _, row, b in working]
            mu = solve_small(gram, rhs)
            if mu is None:  # dependent planes: the last one added adds nothing
                working.pop()
                return step
            goal = [free[i] - sum(m * wa[i] for m, wa in zip(mu, w)) for i in range(3)]
        move = [goal[0] - step[0], goal[1] - step[1], goal[2] - step[2]]
        mm = move[0] * move[0] + move[1] * move[1] + move[2] * move[2]
        if mm <= 1e-24:
            if not mu or min(mu) >= 0.0:
                return step  # KKT: no feasible direction lowers the cost
            working.pop(mu.index(min(mu)))
            continue
        # the trust radius: ‖step + α·move‖ = radius
        sm = step[0] * move[0] + step[1] * move[1] + step[2] * move[2]
        ss = step[0] * step[0] + step[1] * step[1] + step[2] * step[2]
        alpha = (-sm + math.sqrt(max(sm * sm - mm * (ss - radius * radius), 0.0))) / mm
        hit = None
        if alpha > 1.0:
            alpha = 1.0
        held = {i for i, _, _ in working}
        for entry in near:
            i, row, bound = entry
            if i in held:
                continue
            rate = row[0] * move[0] + row[1] * move[1] + row[2] * move[2]
            if rate > 1e-15:
                slack = bound - (row[0] * step[0] + row[1] * step[1] + row[2] * step[2])
                ratio = (slack if slack > 0.0 else 0.0) / rate
                if ratio < alpha:
                    alpha, hit = ratio, entry
        step = [step[0] + alpha * move[0], step[1] + alpha * move[1], step[2] + alpha * move[2]]
        if hit is None:
            if alpha < 1.0:
                return step  # at the trust radius
            continue  # at W's optimum: check the multipliers
        if len(working) == 3:  # degenerate: more than three planes through one point
            return step
        working.append(hit)
    return step
