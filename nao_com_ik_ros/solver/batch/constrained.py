"""The batch's constrained search: the closest feasible COM for many rows at once.

The problem of ``constrained_search``, on numpy arrays of M rows: unknown the torso
position p (m, 3 per row), objective ‖X_c(p) − X_tc‖, constraints the 22 of
``feasible_set`` g(p) ≤ 0 (20 joint limits, rad or rad², 2 leg reaches, m), evaluated
and linearised by ``batch_rows``. Each row takes trust-region steps

    δ = argmin ‖r + J·δ‖²  s.t.  g + G·δ ≤ −margin                  (1), linearised limits
    δ ← α·δ, α ≤ 1 the largest keeping (1)'s constraints and ‖δ‖ ≤ radius

with r = X_c − X_tc, J = ∂X_c/∂p, G = ∂g/∂p. With three unknowns at most three
constraints are active, so (1) is solved by enumeration: for every subset S of size
≤ 3 of the _NEAREST constraints closest to p (distance b/‖G‖, b = −g − margin), the
minimiser on S's planes, δ_S = δ₀ − Q⁻¹G_Sᵀ·μ with (G_S·Q⁻¹·G_Sᵀ)·μ = G_S·δ₀ − b_S
(Q = JᵀJ, δ₀ = −Q⁻¹Jᵀr eq. 1's step, μ by Cramer's rule); each is cut back by α onto
the linearised set (which contains δ = 0, so the cut is feasible) and the lowest cost
wins — (1)'s optimum whenever its active constraints are among the _NEAREST. A trial
past the curved boundary is pulled back by Newton steps along the violated
constraints' gradients (a chord method, as ``TorsoSpace.correct``), else cut back to
the last feasible point of the step. A step is kept only if the error falls (the
paper's rule); the radius adapts as in ``constrained_search``; a row stops at a KKT
point, when the model sees no more gain, at the tolerance or at the pass budget; one
whose steps dry up within _NEAR of the target tries eq. 8's own step once. The last
_TAIL rows of a search are left to ``PaperMode.solve``: a pass on arrays costs about
as much as a single solve then.
"""
from __future__ import annotations

from itertools import combinations
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .rows import Rows, angles_at, com_of, feasible, legs_at, linearise, merge, reach_normals, values
from ..stances.feasible_set import LIMIT_MARGIN, REACH_MARGIN

if TYPE_CHECKING:
    from ..modes.paper_mode import PaperMode

STEP_TOLERANCE = 1e-7  #: m: a step shorter than this means a constrained optimum
GAIN_TOLERANCE = 1e-4  #: m: steps predicted to gain less end the search
TRUST_RADIUS, MAX_TRUST_RADIUS, MIN_TRUST_RADIUS = 0.01, 0.2, 1e-4  #: m
CRAWL_GAIN, _CRAWL_PASSES = 2e-4, 4  #: m gained over that many kept steps, or stop
FAR_OUTSIDE = 0.05  #: m: farther from the target where eq. 8 met the boundary, start from a sample
_IMPROVEMENT = 1e-6  #: m a restart must promise over the first optimum
_NEAR = 0.02  #: m: closer than this, a stalled search also tries eq. 8's own step
_FAR_OUT = 1e-4  #: m out of reach beyond which the angles mean nothing
_NEAREST, _CHECKED = 4, 8  #: constraints (1) is enumerated over; the candidates are cut against
_CANDIDATES, _EXACT = (32, 128), 4  #: samples checked against both legs (in stages); evaluated exactly
_POINTS = 11  #: a step Newton could not pull back is cut to its last feasible k/_POINTS², in two stages
_MARGINS = np.array([LIMIT_MARGIN] * 20 + [REACH_MARGIN] * 2)
_SUBSETS = [np.array(list(combinations(range(_NEAREST), k))) for k in (1, 2, 3)]
#: outcomes of a row's search; UNFINISHED: left to the single solver (see _TAIL)
CONVERGED, STALLED, BUDGET, UNFINISHED = 0, 1, 2, 3
#: rows so few that a pass on arrays costs more than solving them one by one (~2 ms each)
_TAIL = 3


def step(jac: np.ndarray, r: np.ndarray, g: np.ndarray, grads: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """δ of (1) for M rows, by enumeration over the _NEAREST closest constraints' subsets
    (their small systems in μ by Cramer's rule), each candidate cut back onto the
    linearised set and the trust radius (M, 3)."""
    n = len(r)
    jt = np.swapaxes(jac, 1, 2)
    q = jt @ jac
    q += (1e-9 * np.trace(q, axis1=1, axis2=2) / 3.0)[:, None, None] * np.eye(3)
    qi = _inverse(q)
    free = -(qi @ (jt @ r[..., None]))[..., 0]  # eq. 1's step
    bound = np.maximum(-g - 2.0 * _MARGINS, 0.0)  # δ = 0 feasible within a margin
    size = np.sqrt((grads * grads).sum(axis=2))
    distance = np.where(size > 1e-12, bound / np.maximum(size, 1e-300), np.inf)
    order = np.argsort(distance, axis=1)
    near = order[:, :_NEAREST]
    a, b = np.take_along_axis(grads, near[:, :, None], 1), np.take_along_axis(bound, near, 1)
    w = a @ qi  # rows of G_S·Q⁻¹ (Q symmetric)
    gram = w @ np.swapaxes(a, 1, 2)  # (M, N, N)
    h = (a @ free[..., None])[..., 0] - b  # G_S·δ₀ − b_S
    d = np.diagonal(gram, axis1=1, axis2=2)
    mu1 = h / np.where(d > 1e-300, d, np.inf)
    candidates = [free[:, None], free[:, None] - mu1[..., None] * w]
    i, j = _SUBSETS[1].T
    gii, gjj, gij = gram[:, i, i], gram[:, j, j], gram[:, i, j]
    det = gii * gjj - gij * gij
    det = np.where(np.abs(det) > 1e-12 * gii * gjj, det, np.inf)  # dependent planes: no candidate
    mi, mj = (h[:, i] * gjj - gij * h[:, j]) / det, (gii * h[:, j] - gij * h[:, i]) / det
    candidates.append(free[:, None] - mi[..., None] * w[:, i] - mj[..., None] * w[:, j])
    i, j, k = _SUBSETS[2].T
    ga, gb, gc, gd, ge, gf = gram[:, i, i], gram[:, i, j], gram[:, i, k], gram[:, j, j], gram[:, j, k], gram[:, k, k]
    c11, c12, c13 = gd * gf - ge * ge, gc * ge - gb * gf, gb * ge - gc * gd
    c22, c23, c33 = ga * gf - gc * gc, gb * gc - ga * ge, ga * gd - gb * gb
    det = ga * c11 + gb * c12 + gc * c13
    det = np.where(np.abs(det) > 1e-12 * ga * gd * gf, det, np.inf)
    hi, hj, hk = h[:, i], h[:, j], h[:, k]
    mi, mj, mk = ((c11 * hi + c12 * hj + c13 * hk) / det, (c12 * hi + c22 * hj + c23 * hk) / det,
                  (c13 * hi + c23 * hj + c33 * hk) / det)
    candidates.append(free[:, None] - mi[..., None] * w[:, i] - mj[..., None] * w[:, j] - mk[..., None] * w[:, k])
    cand = np.concatenate(candidates, 1)  # (M, C, 3)
    cand = np.where(np.isfinite(cand).all(axis=2, keepdims=True), cand, 0.0)
    length = np.sqrt((cand * cand).sum(axis=2))
    alpha = np.minimum(1.0, radius[:, None] / np.maximum(length, 1e-300))
    # a constraint farther than the radius cannot cut below it (|G·δ| ≤ |G|·|δ|): only the
    # _CHECKED nearest are cut against, all 22 where more are within the radius
    crowded = np.take_along_axis(distance, order[:, _CHECKED:_CHECKED + 1], 1)[:, 0] <= radius
    for rows, check in ((~crowded, order[:, :_CHECKED]), (crowded, order)):
        if rows.any():
            c, pick = cand[rows], check[rows]
            alpha[rows] = np.minimum(alpha[rows], _cut(c, length[rows], np.take_along_axis(grads[rows], pick[..., None], 1),
                                                       np.take_along_axis(bound[rows], pick, 1),
                                                       np.take_along_axis(size[rows], pick, 1)))
    cand *= alpha[..., None]
    model = r[:, None] + cand @ jt
    best = np.argmin((model * model).sum(axis=2), axis=1)
    return cand[np.arange(n), best]


def _adjugate(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """adj(a) and det(a) of M 3×3 matrices (M, 3, 3): a⁻¹ = adj/det, Cramer's rule (numpy's
    batched LAPACK calls cost more than the arithmetic on three unknowns)."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = (a[:, i].T for i in range(3))
    m0, m1, m2 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    adj = np.stack([np.stack([m0, a2 * c1 - a1 * c2, a1 * b2 - a2 * b1], -1),
                    np.stack([m1, a0 * c2 - a2 * c0, a2 * b0 - a0 * b2], -1),
                    np.stack([m2, a1 * c0 - a0 * c1, a0 * b1 - a1 * b0], -1)], 1)
    return adj, a0 * m0 + a1 * m1 + a2 * m2


def _inverse(a: np.ndarray) -> np.ndarray:
    """a⁻¹ of M nonsingular 3×3 matrices (M, 3, 3)."""
    adj, det = _adjugate(a)
    return adj / det[:, None, None]


def _cut(cand: np.ndarray, length: np.ndarray, grads: np.ndarray, bound: np.ndarray, size: np.ndarray) -> np.ndarray:
    """The largest α ≤ 1 keeping each candidate α·δ (M, C, 3) inside G·δ ≤ b (M, K, 3), (M, K)."""
    rate = cand @ np.swapaxes(grads, 1, 2)  # (M, C, K)
    # a candidate on a plane of its subset meets it to rounding: not a cut
    cut = rate > bound[:, None] + 1e-9 * size[:, None] * length[..., None]
    return np.where(cut, bound[:, None] / np.where(cut, rate, 1.0), 1.0).min(axis=2)


def _correct(solver: "PaperMode", rows: Rows, p: np.ndarray, grads: np.ndarray, angles: tuple,
             steps: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Pull points just outside back in (``TorsoSpace.correct`` on arrays): least-norm
    Newton steps onto g = −margin for the (≤ 3) most violated or binding constraints,
    along the chord gradients ``grads`` (M, 22, 3) and the reach spheres' exact normals;
    far out of reach the reach alone. ``angles``: both legs' at ``p`` (``angles_at``).
    Returns the points and which are now feasible."""
    p, ok, live, sub = p.copy(), np.zeros(len(p), dtype=bool), np.arange(len(p)), rows
    for k in range(steps + 1):
        if k:
            angles = angles_at(solver, sub, p[live])
        inside = feasible(solver, angles)
        ok[live[inside]] = True
        if k == steps or inside.all():
            break
        live, sub = live[~inside], sub.take(np.flatnonzero(~inside))
        g = values(solver, tuple(v[:, ~inside] for v in angles))
        key = np.where(g > -2.0 * _MARGINS, g, -np.inf)
        far = (g[:, 20] > _FAR_OUT) | (g[:, 21] > _FAR_OUT)
        key[far, :20] = -np.inf
        pick = np.argsort(-key, axis=1)[:, :3]
        valid = np.take_along_axis(key, pick, 1) > -np.inf
        normals = reach_normals(sub, p[live])[np.arange(len(live))[:, None], np.clip(pick - 20, 0, 1)]
        a = np.where((pick >= 20)[..., None], normals, np.take_along_axis(grads[live], pick[..., None], 1))
        rhs = np.take_along_axis(g, pick, 1) + _MARGINS[pick]
        good = np.ones(len(live), dtype=bool)
        for _ in range(2):  # nearly parallel normals: the most violated alone
            if good.all() and _:
                break
            valid[~good, 1:] = False
            a, rhs = a * valid[..., None], rhs * valid
            gram = a @ np.swapaxes(a, 1, 2) + np.eye(3) * ~valid[:, None, :]
            diag = np.prod(np.diagonal(gram, axis1=1, axis2=2), axis=1)
            adjugate, det = _adjugate(gram)
            good = np.abs(det) > 1e-12 * diag
        good &= diag > 1e-24
        mu = (adjugate @ rhs[..., None])[..., 0] / np.where(good, det, np.inf)[:, None]
        shift = (mu[..., None] * a).sum(axis=1)
        p[live] -= np.where((good & np.isfinite(shift).all(axis=1))[:, None], shift, 0.0)
    return p, ok


def _retract(solver: "PaperMode", rows: Rows, start: np.ndarray, end: np.ndarray, points: int,
             stages: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The last feasible point on each segment from the feasible ``start`` to ``end``
    before the first infeasible one, to 1/points^stages of the segment: each stage
    evaluates ``points`` evenly spaced points of the bracket left (all rows at once).
    Returns the points and whether any but ``start`` was found."""
    m = len(start)
    low, width, found = np.zeros(m), np.ones(m), np.zeros(m, dtype=bool)
    each = rows.take(np.repeat(np.arange(m), points))
    for _ in range(stages):
        t = low[:, None] + width[:, None] * (np.arange(1, points + 1) / points)
        q = (start[:, None] + t[..., None] * (end - start)[:, None]).reshape(-1, 3)
        fit = feasible(solver, angles_at(solver, each, q)).reshape(m, points)
        first_out = np.argmin(np.concatenate([fit, np.zeros((m, 1), dtype=bool)], 1), axis=1)
        found |= first_out > 0
        low = low + width * first_out / points  # the last feasible point: the next bracket's start
        width = np.where(first_out < points, width / points, 0.0)
    return start + low[:, None] * (end - start), found


class Search(NamedTuple):
    """Each row's best feasible torso position (M, 3), COM error (M,), passes and outcome."""

    p: np.ndarray
    norm: np.ndarray
    passes: np.ndarray
    outcome: np.ndarray


def descend(solver: "PaperMode", rows: Rows, p: np.ndarray, passes: np.ndarray,
            nominal_jacobian: np.ndarray) -> Search:
    """The trust-region search of the module doc from feasible ``p`` (M, 3); ``passes``
    so far count against ``solver.max_iterations``. Like ``constrained_search``, a row
    whose steps dry up within _NEAR of the target tries eq. 8's own step once."""
    n, budget, tol = len(p), solver.max_iterations, solver.tolerance
    p, passes = p.copy(), passes.copy()
    com = com_of(solver, rows, p, legs_at(solver, rows, p))
    norm = np.linalg.norm(com - rows.target, axis=1)
    g = values(solver, angles_at(solver, rows, p))
    radius, recent = np.full(n, TRUST_RADIUS), np.full((n, _CRAWL_PASSES), np.inf)
    jac, grads = np.empty((n, 3, 3)), np.empty((n, 22, 3))
    stale, rescued = np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
    h = np.reshape(solver.initial_inverse_jacobian, (3, 3))
    live = np.flatnonzero((norm > tol) & (passes < budget))
    while live.size > (_TAIL if len(p) > _TAIL else 0):
        fresh = live[stale[live]]
        if fresh.size:
            jac[fresh], grads[fresh] = linearise(solver, rows.take(fresh), p[fresh], com[fresh], g[fresh],
                                                 nominal_jacobian)
            stale[fresh] = False
        sub, r, size = rows.take(live), com[live] - rows.target[live], radius[live]
        # rows whose trust radius ran out: eq. 8's step, cut back onto the feasible set, once
        rescue = (size < MIN_TRUST_RADIUS) & (norm[live] < _NEAR) & ~rescued[live]
        rescued[live[rescue]] = True
        delta = step(jac[live], r, g[live], grads[live], size)
        delta[rescue] = -r[rescue] @ h.T
        length = np.linalg.norm(delta, axis=1)
        predicted = np.where(rescue, np.inf, np.linalg.norm(r, axis=1) - np.linalg.norm(
            r + (jac[live] @ delta[..., None])[..., 0], axis=1))
        trial = p[live] + delta
        # far from tolerance, a step the model gives less than GAIN_TOLERANCE inside the radius is not tried
        idle = ~rescue & (predicted < np.where(norm[live] - GAIN_TOLERANCE > tol, GAIN_TOLERANCE, 0.0)) & (
            length < 0.99 * size)
        tried = (length >= STEP_TOLERANCE) & ((size >= MIN_TRUST_RADIUS) | rescue) & ~idle
        legs = legs_at(solver, sub, trial)
        first = feasible(solver, legs)
        fit = first & tried
        out = np.flatnonzero(tried & ~fit & ~rescue)
        if out.size:  # Newton back onto the curved boundary, else the step's feasible part
            trial[out], fixed = _correct(solver, sub.take(out), trial[out], grads[live[out]],
                                         tuple(v[:, out] for v in legs[:6]))
            rest = out[~fixed]
            trial[rest], fixed[~fixed] = _retract(solver, sub.take(rest), p[live[rest]], trial[rest], _POINTS, 2)
            fit[out] = fixed
        out = np.flatnonzero(rescue & ~fit & tried)
        if out.size:
            trial[out], fit[out] = _retract(solver, sub.take(out), p[live[out]], trial[out], 64, stages=3)
        moved = fit & ~first
        if moved.any():
            legs = merge(legs, legs_at(solver, sub.take(moved), trial[moved]), moved)
        radius[live[tried & ~fit]] = np.where(rescue, 0.0, 0.1 * length)[tried & ~fit]
        radius[live[~tried]] = 0.0
        passes[live[fit]] += 1
        trial_com = com_of(solver, sub, trial, legs)
        trial_norm = np.linalg.norm(trial_com - rows.target[live], axis=1)
        gain = norm[live] - trial_norm
        kept = fit & (gain > 0.0)
        rows_kept = live[kept]
        p[rows_kept], com[rows_kept], norm[rows_kept], stale[rows_kept] = trial[kept], trial_com[kept], \
            trial_norm[kept], True
        g[rows_kept] = values(solver, tuple(v[:, kept] for v in legs[:6]))
        recent[rows_kept] = np.column_stack([recent[rows_kept, 1:], (trial_norm + gain)[kept]])
        length = np.where(rescue, TRUST_RADIUS, length)
        size = np.where(rescue, TRUST_RADIUS, size)
        dry = kept & ((predicted < GAIN_TOLERANCE) | ((gain < GAIN_TOLERANCE) & (length < 10.0 * MIN_TRUST_RADIUS))
                      | (recent[live, 0] - norm[live] < CRAWL_GAIN))
        shrink = (kept & ~dry & (gain < 0.1 * predicted)) | (fit & ~kept)
        grow = kept & ~dry & ~shrink & (length >= 0.99 * size)
        dry |= fit & ~kept & (predicted < GAIN_TOLERANCE)  # worse, and even this step promised little
        shrink &= ~dry
        radius[live[dry]] = 0.0
        radius[live[shrink]] = 0.5 * length[shrink]
        radius[live[grow]] = np.minimum(2.0 * size[grow], MAX_TRUST_RADIUS)
        over = (norm[live] <= tol) | (passes[live] >= budget) | (
            (radius[live] < MIN_TRUST_RADIUS) & ((norm[live] >= _NEAR) | rescued[live]))
        live = live[~over]
    outcome = np.where(norm <= tol, CONVERGED, np.where(passes >= budget, BUDGET, STALLED))
    outcome[live] = UNFINISHED
    return Search(p, norm, passes, outcome)
