"""The batch's constrained search: the closest feasible COM for many rows at once.

The problem of ``constrained_search``, on numpy arrays of N rows (``array_ops.ARRAY``):
unknown the torso position p (m, 3 per row), objective ‖X_c(p) − X_tc‖, constraints the
22 of ``feasible_set`` g(p) ≤ 0 (20 joint limits in the smooth form of
``TorsoSpace.values``, 2 leg reaches). Each row takes trust-region steps

    δ = argmin ‖r + J·δ‖²  s.t.  g + G·δ ≤ −margin                  (1), linearised limits
    δ ← α·δ, α ≤ 1 the largest keeping (1)'s constraints and ‖δ‖ ≤ radius

with r = X_c − X_tc and J, G by forward differences (three probe leg solutions; at full
stretch along the reach sphere's tangents, the model's ∂X_c/∂p along its normal, as
``TorsoSpace.linearise``). With three unknowns at most three constraints are active, so
(1) is solved exactly by enumeration: for every subset S of size ≤ 3 of the
``_NEAREST`` constraints closest to p, the minimiser on S's planes,
δ_S = δ₀ − Q⁻¹G_Sᵀμ with (G_S Q⁻¹ G_Sᵀ)·μ = G_S·δ₀ − b_S (Q = JᵀJ, δ₀ = −Q⁻¹Jᵀr eq. 1's
step); each is cut back by α onto the linearised set (which contains δ = 0, so the cut
is feasible) and the lowest cost wins. A trial past the curved boundary is pulled back
by Newton steps along the violated constraints' gradients (a chord method), else by
bisection toward p. A step is kept only if the error falls; the radius adapts as in
``constrained_search``; a row stops at a KKT point, when the model sees no more gain,
at the tolerance or at the pass budget.

The feasible set is not convex (``restarts``): rows far outside start from the closest
of the postures sampled over both legs' joint spaces (each leg's grid turned into torso
positions p = Mᵀ·(q − v), ranked by the rough COM p + R·(fixed moment)/M, the best few
checked against both legs and evaluated exactly); a near row is searched again from
that sample when its search stalls farther away than the sample.
"""
from __future__ import annotations

from itertools import combinations
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .array_ops import ARRAY
from .feasible_set import LIMIT_MARGIN, PROBE_STEP, REACH_MARGIN
from .leg_kinematics import LegFrame, LegSolution, leg_angles, solve_leg

if TYPE_CHECKING:
    from .com_ik_solver import ComIkSolver

STEP_TOLERANCE = 1e-7  #: m: a step shorter than this means a constrained optimum
GAIN_TOLERANCE = 1e-4  #: m: steps predicted to gain less end the search
TRUST_RADIUS, MAX_TRUST_RADIUS, MIN_TRUST_RADIUS = 0.01, 0.2, 1e-4  #: m
CRAWL_GAIN, _CRAWL_PASSES = 2e-4, 4  #: m gained over that many kept steps, or stop
FAR_OUTSIDE = 0.05  #: m: farther from the target where eq. 8 met the boundary, start from a sample
_IMPROVEMENT = 1e-6  #: m a restart must promise over the first optimum
_STRETCHED, _FAR_OUT = 1e-6, 1e-4  #: m: a leg straight; out of reach so far the angles mean nothing
_NEAREST = 5  #: constraints (1) is enumerated over
_CANDIDATES, _EXACT = (32, 256), 4  #: samples checked against both legs (in stages); evaluated exactly
_BISECTIONS = 7  #: halvings of a step that Newton could not pull back (to 1 % of it)
_MARGINS = np.array([LIMIT_MARGIN] * 20 + [REACH_MARGIN] * 2)
_SUBSETS = [np.array(list(combinations(range(_NEAREST), k))) for k in (1, 2, 3)]
CONVERGED, STALLED, BUDGET = 0, 1, 2  #: outcomes of a row's search


class Rows(NamedTuple):
    """What is fixed for M rows: both legs' frames (entries (M,)), the COM's constant part
    R·(fixed moment)/M (M, 3) m, the targets (M, 3) m."""

    frames: tuple[LegFrame, LegFrame]
    offset: np.ndarray
    target: np.ndarray

    def take(self, rows: np.ndarray) -> "Rows":
        return Rows(tuple(LegFrame(*(tuple(np.asarray(v)[rows] for v in part) for part in (fr.m, fr.q, fr.n)))
                          for fr in self.frames), self.offset[rows], self.target[rows])


def legs_at(solver: "ComIkSolver", rows: Rows, p: np.ndarray) -> list[LegSolution]:
    return [solve_leg(leg, fr, p[:, 0], p[:, 1], p[:, 2], ARRAY) for leg, fr in zip(solver._legs, rows.frames)]


def com_of(solver: "ComIkSolver", rows: Rows, p: np.ndarray, legs: list[LegSolution]) -> np.ndarray:
    """X_c = p + R·(fixed moment)/M + Σ leg moments/M (M, 3)."""
    return p + rows.offset + (np.stack(legs[0].moment, -1) + np.stack(legs[1].moment, -1)) / solver._mass


def feasible(solver: "ComIkSolver", legs) -> np.ndarray:
    """Both legs reach and every angle is inside its limits (the plain test of ``evaluate``)."""
    a = np.stack([v for sol in legs for v in sol[:5]], -1)
    return ((legs[0][5] <= 0) & (legs[1][5] <= 0)
            & np.all((a >= np.array(solver._lower)) & (a <= np.array(solver._upper)), axis=1))


def _values(solver: "ComIkSolver", legs) -> np.ndarray:
    """g(p) (M, 22) in ``TorsoSpace.values``'s form, smooth at full stretch: the pitch limits
    as u·|u| ≶ β² (β, γ the thigh– and tibia–line angles of the leg's triangle). ``legs``:
    per leg the five angles and the reach excess (``leg_angles``, or a LegSolution)."""
    upper, lower, reach = [], [], []
    for leg, (roll, pitch, knee, ankle_pitch, ankle_roll, excess) in zip(solver._legs, (sol[:6] for sol in legs)):
        l1, l2, lo, hi = leg.thigh, leg.tibia, leg.lower, leg.upper
        s = np.minimum(l1 + l2 + excess, l1 + l2)
        beta = np.arccos(np.clip((l1 * l1 + s * s - l2 * l2) / (2.0 * l1 * s), -1.0, 1.0))
        gamma = np.arccos(np.clip((l2 * l2 + s * s - l1 * l1) / (2.0 * l2 * s), -1.0, 1.0))
        theta, phi = pitch + beta, pitch + knee + ankle_pitch
        u_hi, u_lo, a_hi, a_lo = theta - hi[1], theta - lo[1], phi - theta - hi[3], phi - theta - lo[3]
        upper += [roll - hi[0], u_hi * np.abs(u_hi) - beta * beta, knee - hi[2],
                  a_hi * np.abs(a_hi) - gamma * gamma, ankle_roll - hi[4]]
        lower += [lo[0] - roll, beta * beta - u_lo * np.abs(u_lo), lo[2] - knee,
                  gamma * gamma - a_lo * np.abs(a_lo), lo[4] - ankle_roll]
        reach.append(excess)
    return np.stack(upper + lower + reach, -1)


def angles_at(solver: "ComIkSolver", rows: Rows, p: np.ndarray) -> list[tuple]:
    """Both legs' five angles and reach excess at M torso positions (no mass moments)."""
    return [leg_angles(leg, fr, p[:, 0], p[:, 1], p[:, 2], ARRAY) for leg, fr in zip(solver._legs, rows.frames)]


def _reach_normals(rows: Rows, p: np.ndarray) -> np.ndarray:
    """∂(reach excess)/∂p of both legs (M, 2, 3): (p − Mᵀ·q)/‖·‖."""
    out = []
    for fr in rows.frames:
        m, q = fr.m, fr.q
        u = p - np.stack([m[k] * q[0] + m[3 + k] * q[1] + m[6 + k] * q[2] for k in range(3)], -1)
        out.append(u / np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None])
    return np.stack(out, 1)


def linearise(solver: "ComIkSolver", rows: Rows, p: np.ndarray, com: np.ndarray, g: np.ndarray,
              nominal_jacobian: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """J = ∂X_c/∂p (M, 3, 3) and G = ∂g/∂p (M, 22, 3) by forward differences along the
    directions D (rows of (M, 3, 3)): the axes, or with a leg within _STRETCHED of full
    stretch the reach sphere's two tangents and inward normal (the COM's √-response
    there replaced by the model's J). Elsewhere a probe out of reach is taken backwards."""
    n = len(p)
    slack = -g[:, 20:]
    straight = np.argmin(slack, axis=1)
    stretched = slack[np.arange(n), straight] < _STRETCHED
    d = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    if stretched.any():
        normal = _reach_normals(rows.take(stretched), p[stretched])[np.arange(stretched.sum()), straight[stretched]]
        axis = np.argmin(np.abs(normal), axis=1)  # t1 = normal × the axis it is least along
        t1 = np.cross(normal, np.eye(3)[axis])
        t1 /= np.linalg.norm(t1, axis=1)[:, None]
        d[stretched] = np.stack([t1, np.cross(normal, t1), -normal], 1)
    jac, grads = np.empty((n, 3, 3)), np.empty((n, 22, 3))
    for k in range(3):
        step = np.full(n, PROBE_STEP)
        probe = p + PROBE_STEP * d[:, k]
        legs = legs_at(solver, rows, probe)
        back = ~stretched & ((legs[0].reach_excess > 0) | (legs[1].reach_excess > 0))
        if back.any():
            step[back] = -PROBE_STEP
            probe[back] = p[back] - PROBE_STEP * d[back, k]
            legs = _merge(legs, legs_at(solver, rows.take(back), probe[back]), back)
        jac[:, :, k] = (com_of(solver, rows, probe, legs) - com) / step[:, None]
        grads[:, :, k] = (_values(solver, legs) - g) / step[:, None]
    jac[stretched, :, 2] = d[stretched, 2] @ nominal_jacobian.T  # the model's J along the normal
    return jac @ d, grads @ d


def _merge(legs: list[LegSolution], sub: list[LegSolution], mask: np.ndarray) -> list[LegSolution]:
    out = []
    for sol, new in zip(legs, sub):
        fields = [np.array(a, copy=True) for a in tuple(sol[:6]) + tuple(sol.moment)]
        for a, b in zip(fields, tuple(new[:6]) + tuple(new.moment)):
            a[mask] = b
        out.append(LegSolution(*fields[:6], tuple(fields[6:])))
    return out


def step(jac: np.ndarray, r: np.ndarray, g: np.ndarray, grads: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """δ of (1) for M rows, by enumeration over the _NEAREST closest constraints' subsets,
    each candidate cut back onto the linearised set and the trust radius (M, 3)."""
    n = len(r)
    q = np.einsum("nki,nkj->nij", jac, jac)
    q += (1e-9 * np.trace(q, axis1=1, axis2=2) / 3.0)[:, None, None] * np.eye(3)
    qi = np.linalg.inv(q)
    free = -np.einsum("nij,nkj,nk->ni", qi, jac, r)  # eq. 1's step
    bound = np.maximum(-g - 2.0 * _MARGINS, 0.0)  # δ = 0 feasible within a margin
    size = np.linalg.norm(grads, axis=2)
    distance = np.where(size > 1e-12, bound / np.maximum(size, 1e-300), np.inf)
    near = np.argpartition(distance, _NEAREST, axis=1)[:, :_NEAREST]
    a, b = np.take_along_axis(grads, near[:, :, None], 1), np.take_along_axis(bound, near, 1)
    candidates = [free[:, None]]
    for subsets in _SUBSETS:
        a_s, b_s = a[:, subsets], b[:, subsets]  # (M, S, k, 3), (M, S, k)
        w = a_s @ qi[:, None]  # rows of G_S·Q⁻¹
        gram = w @ np.swapaxes(a_s, -1, -2)
        gram += 1e-12 * (np.trace(gram, axis1=-2, axis2=-1)[..., None, None] + 1e-30) * np.eye(len(subsets[0]))
        mu = np.linalg.solve(gram, (np.einsum("nskj,nj->nsk", a_s, free) - b_s)[..., None])[..., 0]
        candidates.append(free[:, None] - np.einsum("nsk,nskj->nsj", mu, w))
    cand = np.concatenate(candidates, 1)  # (M, C, 3)
    cand = np.where(np.isfinite(cand).all(axis=2, keepdims=True), cand, 0.0)
    rate = np.einsum("nij,ncj->nci", grads, cand)
    length = np.linalg.norm(cand, axis=2)
    # a candidate on a plane of its subset meets it to rounding: not a cut
    cut = rate > bound[:, None] + 1e-9 * size[:, None] * length[..., None]
    ratio = np.where(cut, bound[:, None] / np.where(cut, rate, 1.0), np.inf)
    alpha = np.minimum(np.minimum(ratio.min(axis=2), 1.0), radius[:, None] / np.maximum(length, 1e-300))
    cand *= alpha[..., None]
    model = r[:, None] + np.einsum("nij,ncj->nci", jac, cand)
    best = np.argmin(np.einsum("nci,nci->nc", model, model), axis=1)
    return cand[np.arange(n), best]


def _correct(solver: "ComIkSolver", rows: Rows, p: np.ndarray, grads: np.ndarray,
             steps: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Pull points just outside back in (``TorsoSpace.correct`` on arrays): least-norm
    Newton steps onto g = −margin for the (≤ 3) most violated or binding constraints,
    along the chord gradients ``grads`` (M, 22, 3) and the reach spheres' exact normals;
    far out of reach the reach alone. Returns the points and which are now feasible."""
    p, ok, live = p.copy(), np.zeros(len(p), dtype=bool), np.arange(len(p))
    for k in range(steps + 1):
        sub = rows.take(live)
        angles = angles_at(solver, sub, p[live])
        inside = feasible(solver, angles)
        ok[live[inside]] = True
        if k == steps or inside.all():
            break
        live, sub = live[~inside], sub.take(~inside)
        g = _values(solver, [tuple(v[~inside] for v in a) for a in angles])
        key = np.where(g > -2.0 * _MARGINS, g, -np.inf)
        far = (g[:, 20] > _FAR_OUT) | (g[:, 21] > _FAR_OUT)
        key[far, :20] = -np.inf
        pick = np.argsort(-key, axis=1)[:, :3]
        valid = np.take_along_axis(key, pick, 1) > -np.inf
        normals = _reach_normals(sub, p[live])[np.arange(len(live))[:, None], np.clip(pick - 20, 0, 1)]
        a = np.where((pick >= 20)[..., None], normals, np.take_along_axis(grads[live], pick[..., None], 1))
        rhs = np.take_along_axis(g, pick, 1) + _MARGINS[pick]
        for single in (False, True):  # nearly parallel normals: the most violated alone
            if single:
                valid[~good, 1:] = False
            a, rhs = a * valid[..., None], rhs * valid
            gram = a @ np.swapaxes(a, 1, 2) + np.eye(3) * ~valid[:, None, :]
            diag = np.prod(np.diagonal(gram, axis1=1, axis2=2), axis=1)
            good = np.abs(np.linalg.det(gram)) > 1e-12 * diag
        good = good & (diag > 1e-24)
        mu = np.linalg.solve(np.where(good[:, None, None], gram, np.eye(3)), rhs[..., None])[..., 0]
        shift = np.einsum("nk,nkj->nj", mu, a)
        p[live] -= np.where((good & np.isfinite(shift).all(axis=1))[:, None], shift, 0.0)
    return p, ok


def _retract(solver: "ComIkSolver", rows: Rows, start: np.ndarray, end: np.ndarray,
             halvings: int) -> tuple[np.ndarray, np.ndarray]:
    """The last feasible point on each segment from the feasible ``start`` to ``end``
    (bisection), and whether any but ``start`` was found."""
    inside, outside, found = np.zeros(len(start)), np.ones(len(start)), np.zeros(len(start), dtype=bool)
    for _ in range(halvings):
        mid = 0.5 * (inside + outside)
        fit = feasible(solver, angles_at(solver, rows, start + mid[:, None] * (end - start)))
        inside, outside, found = np.where(fit, mid, inside), np.where(fit, outside, mid), found | fit
    return start + inside[:, None] * (end - start), found


class Search(NamedTuple):
    """Each row's best feasible torso position (M, 3), COM error (M,), passes and outcome."""

    p: np.ndarray
    norm: np.ndarray
    passes: np.ndarray
    outcome: np.ndarray


def descend(solver: "ComIkSolver", rows: Rows, p: np.ndarray, passes: np.ndarray,
            nominal_jacobian: np.ndarray) -> Search:
    """The trust-region search of the module doc from feasible ``p`` (M, 3); ``passes``
    so far count against ``solver.max_iterations``. Like ``constrained_search``, a row
    whose steps dry up within _NEAR of the target tries eq. 8's own step once."""
    n, budget, tol = len(p), solver.max_iterations, solver.tolerance
    p, passes = p.copy(), passes.copy()
    com = com_of(solver, rows, p, legs_at(solver, rows, p))
    norm = np.linalg.norm(com - rows.target, axis=1)
    g = _values(solver, angles_at(solver, rows, p))
    radius, recent = np.full(n, TRUST_RADIUS), np.full((n, _CRAWL_PASSES), np.inf)
    jac, grads = np.empty((n, 3, 3)), np.empty((n, 22, 3))
    stale, rescued = np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
    h = np.reshape(solver._initial_inverse_jacobian, (3, 3))
    live = np.flatnonzero((norm > tol) & (passes < budget))
    while live.size:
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
            r + np.einsum("nij,nj->ni", jac[live], delta), axis=1))
        trial = p[live] + delta
        tried = (length >= STEP_TOLERANCE) & ((size >= MIN_TRUST_RADIUS) | rescue)
        legs = legs_at(solver, sub, trial)
        first = feasible(solver, legs)
        fit = first & tried
        out = np.flatnonzero(tried & ~fit & ~rescue)
        if out.size:  # Newton back onto the curved boundary, else the step's feasible part
            trial[out], fixed = _correct(solver, sub.take(out), trial[out], grads[live[out]])
            rest = out[~fixed]
            trial[rest], fixed[~fixed] = _retract(solver, sub.take(rest), p[live[rest]], trial[rest], _BISECTIONS)
            fit[out] = fixed
        out = np.flatnonzero(rescue & ~fit & tried)
        if out.size:
            trial[out], fit[out] = _retract(solver, sub.take(out), p[live[out]], trial[out], 30)
        moved = fit & ~first
        if moved.any():
            legs = _merge(legs, legs_at(solver, sub.take(moved), trial[moved]), moved)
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
        g[rows_kept] = _values(solver, [tuple(v[kept] for v in sol[:6]) for sol in legs])
        recent[rows_kept] = np.column_stack([recent[rows_kept, 1:], (trial_norm + gain)[kept]])
        length = np.where(rescue, TRUST_RADIUS, length)
        size = np.where(rescue, TRUST_RADIUS, size)
        dry = kept & ((predicted < GAIN_TOLERANCE) | ((gain < GAIN_TOLERANCE) & (length < 10.0 * MIN_TRUST_RADIUS))
                      | (recent[live, 0] - norm[live] < CRAWL_GAIN))
        shrink = (kept & ~dry & (gain < 0.1 * predicted)) | (fit & ~kept)
        grow = kept & ~dry & ~shrink & (length >= 0.99 * size)
        radius[live[dry]] = 0.0
        radius[live[shrink]] = 0.5 * length[shrink]
        radius[live[grow]] = np.minimum(2.0 * size[grow], MAX_TRUST_RADIUS)
        over = (norm[live] <= tol) | (passes[live] >= budget) | (
            (radius[live] < MIN_TRUST_RADIUS) & ((norm[live] >= _NEAR) | rescued[live]))
        live = live[~over]
    outcome = np.where(norm <= tol, CONVERGED, np.where(passes >= budget, BUDGET, STALLED))
    return Search(p, norm, passes, outcome)


_NEAR = 0.02  #: m: closer than this, a stalled search also tries eq. 8's own step
