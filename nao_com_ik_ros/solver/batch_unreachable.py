"""The batch rows eq. 8 could not finish, finished on arrays: starts, seeds, restarts.

A row is handed over when its error stops falling (an unreachable target, mostly) or
when eq. 8's first posture already lay outside the feasible set. Each gets what the
single solve does (``com_ik_solver.ComIkSolver._run``), on numpy arrays of all of them:

1. a feasible start: where eq. 8 met the boundary, else the nominal torso position,
   else the best joint-space sample (below); a row with none of these (a stance that
   may admit no posture at all) is left to the single solver;
2. far outside (error > FAR_OUTSIDE there) the search starts from the sample whose COM
   comes closest, when it is closer: the feasible set is not convex (``restarts``);
3. the trust-region search of ``batch_constrained``;
4. a near row whose search stalled farther from the target than the sample is searched
   again from the sample; the closer answer is kept.

The samples are ``stance_feasibility``'s grid over each leg's joint space (hip roll
where the ankle roll fits, knee, hip pitch where the ankle pitch fits; sole flat by
construction) turned into torso positions p = Mᵀ·(q − v), v the ankle from the hip in
the pelvis frame P. They are ranked by the rough COM ‖p + R·(fixed moment)/M − X_tc‖
using each leg's own samples alone (cheap), the best _CANDIDATES checked against both
legs' limits, and the first _EXACT feasible ones evaluated exactly.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .batch_constrained import (_CANDIDATES, _EXACT, _IMPROVEMENT, CONVERGED, FAR_OUTSIDE, STALLED, Rows,
                                angles_at, com_of, descend, feasible, legs_at)
from .leg_kinematics import LegBodies
from .results import SolveStatus

if TYPE_CHECKING:
    from .com_ik_solver import ComIkSolver

_ROLLS, _KNEES, _PITCHES = 11, 7, 4  #: samples per leg inside every limit (plus the edges)
_INSET, _BENT, _EDGE = 1e-6, 0.05, 0.05  #: rad inside each bound; straightest bent knee; pitch-interval edge


class _Grid(NamedTuple):
    cos_roll: np.ndarray  #: (R,)
    sin_roll: np.ndarray
    knee: np.ndarray  #: (K,), the straight leg first
    s: np.ndarray  #: (K,) hip–ankle distance at each knee (eq. 13)
    beta: np.ndarray  #: (K,) thigh–line angle
    t: np.ndarray  #: (P,) fractions of the hip-pitch interval, its ends first and last
    interior: np.ndarray  #: (K, P) all but the straight leg at an end of its pitch interval


_GRIDS: dict[tuple, _Grid] = {}


def _grid(leg: LegBodies) -> _Grid:
    key = (leg.lower, leg.upper, leg.thigh, leg.tibia)
    if key not in _GRIDS:
        lo, hi, l1, l2 = leg.lower, leg.upper, leg.thigh, leg.tibia
        roll = np.linspace(lo[0] + _INSET, hi[0] - _INSET, _ROLLS)
        straight = max(lo[2], 0.0) + _INSET
        knee = np.concatenate([[straight], np.linspace(straight + _BENT, hi[2] - _INSET, _KNEES)])
        t = np.concatenate([[0.0], np.linspace(_EDGE, 1.0 - _EDGE, _PITCHES), [1.0]])
        interior = np.ones((_KNEES + 1, _PITCHES + 2), dtype=bool)
        interior[0, 0] = interior[0, -1] = False
        _GRIDS[key] = _Grid(np.cos(roll), np.sin(roll), knee, np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(knee)),
                            np.arctan2(l2 * np.sin(knee), l1 + l2 * np.cos(knee)), t, interior)
    return _GRIDS[key]


def best_samples(solver: "ComIkSolver", rows: Rows) -> tuple[np.ndarray, np.ndarray]:
    """Per row the feasible sample whose COM is closest (M, 3) and its COM error (M,),
    inf where none of the checked candidates is feasible."""
    m = len(rows.target)
    points, rough = [], []
    for leg, fr in zip(solver._legs, rows.frames):
        gr, lo, hi = _grid(leg), leg.lower, leg.upper
        n0, n1, n2 = (np.asarray(v)[:, None] for v in fr.n)
        ca, sa = gr.cos_roll, gr.sin_roll
        ankle_roll = -np.arcsin(np.clip(ca * n1 + sa * n2, -1.0, 1.0))  # (M, R), eq. 9
        fits = (ankle_roll >= lo[4] + _INSET) & (ankle_roll <= hi[4] - _INSET)
        f = np.arctan2(n0, -sa * n1 + ca * n2)[:, :, None] - gr.knee  # hip pitch + ankle pitch, eq. 14
        pitch_lo = np.maximum(lo[1] + _INSET, f - (hi[3] - _INSET))  # ankle pitch ≤ upper
        pitch_hi = np.minimum(hi[1] - _INSET, f - (lo[3] + _INSET))
        ok = (pitch_hi >= pitch_lo) & fits[:, :, None]  # (M, R, K)
        angle = pitch_lo[..., None] + (pitch_hi - pitch_lo)[..., None] * gr.t + gr.beta[:, None]
        x, rho = -gr.s[:, None] * np.sin(angle), gr.s[:, None] * np.cos(angle)
        keep = ok[..., None] & (rho > 1e-6) & gr.interior  # the ankle below the hip
        mm = [np.asarray(v)[:, None, None, None] for v in fr.m]
        dx = np.asarray(fr.q[0])[:, None, None, None] - x
        dy = np.asarray(fr.q[1])[:, None, None, None] - rho * sa[:, None, None]
        dz = np.asarray(fr.q[2])[:, None, None, None] + rho * ca[:, None, None]
        p = np.stack([dx * mm[0] + dy * mm[3] + dz * mm[6], dx * mm[1] + dy * mm[4] + dz * mm[7],
                      dx * mm[2] + dy * mm[5] + dz * mm[8]], -1).reshape(m, -1, 3)  # Mᵀ·(q − v)
        e = p + (rows.offset - rows.target)[:, None]
        rough.append(np.where(keep.reshape(m, -1), np.einsum("nki,nki->nk", e, e), np.inf))
        points.append(p)
    p, rough = np.concatenate(points, 1), np.concatenate(rough, 1)
    best, error = np.zeros((m, 3)), np.full(m, np.inf)
    live = np.arange(m)
    for count in _CANDIDATES + (rough.shape[1],):  # rows with too few feasible: more candidates
        found, few = _closest(solver, rows.take(live), p[live], rough[live], min(count, rough.shape[1]))
        best[live], error[live] = found
        live = live[few]
        if not live.size:
            break
    return best, error


def _closest(solver: "ComIkSolver", rows: Rows, p: np.ndarray, rough: np.ndarray,
             count: int) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
    """Of each row's ``count`` best-ranked samples, the first _EXACT feasible evaluated
    exactly: the closest (position, COM error), and which rows had fewer feasible."""
    m = len(p)
    top = np.argpartition(rough, count - 1, axis=1)[:, :count]
    top = np.take_along_axis(top, np.argsort(np.take_along_axis(rough, top, 1), axis=1), 1)
    cand = np.take_along_axis(p, top[..., None], 1)  # (M, C, 3), best-ranked first
    fit = feasible(solver, angles_at(solver, rows.take(np.repeat(np.arange(m), count)),
                                     cand.reshape(-1, 3))).reshape(m, -1)
    fit &= np.isfinite(np.take_along_axis(rough, top, 1))
    pick = np.argsort(~fit, axis=1, kind="stable")[:, :_EXACT]  # the first few feasible ones
    valid = np.take_along_axis(fit, pick, 1)
    exact = np.take_along_axis(cand, pick[..., None], 1).reshape(-1, 3)
    sub = rows.take(np.repeat(np.arange(m), _EXACT))
    err = np.linalg.norm(com_of(solver, sub, exact, legs_at(solver, sub, exact)) - sub.target, axis=1)
    err = np.where(valid, err.reshape(m, _EXACT), np.inf)
    best = np.argmin(err, axis=1)
    return (exact.reshape(m, _EXACT, 3)[np.arange(m), best], err[np.arange(m), best]), ~valid.all(axis=1)


class Finished(NamedTuple):
    p: np.ndarray  #: (M, 3) feasible torso positions (undefined where ``scalar``)
    status: np.ndarray  #: (M,) SolveStatus values
    passes: np.ndarray  #: (M,)
    scalar: np.ndarray  #: (M,) rows left to the single solver


def finish(solver: "ComIkSolver", rows: Rows, p: np.ndarray, norm: np.ndarray, passes: np.ndarray,
           nominal: np.ndarray) -> Finished:
    """Steps 1–4 of the module doc for M rows: ``p`` (M, 3) where eq. 8 met the boundary
    with COM error ``norm`` (inf where eq. 8 never had a feasible posture), ``passes``
    used, ``nominal`` (M, 3) the nominal torso positions."""
    nominal_jacobian = np.linalg.inv(np.reshape(solver._initial_inverse_jacobian, (3, 3)))
    seed, seed_error = best_samples(solver, rows)
    p, norm, passes = p.copy(), norm.copy(), passes.copy()
    missing = np.flatnonzero(~np.isfinite(norm))
    if missing.size:
        sub = rows.take(missing)
        at = nominal[missing]
        fine = feasible(solver, angles_at(solver, sub, at))
        at[~fine] = seed[missing[~fine]]
        has = fine | np.isfinite(seed_error[missing])
        err = np.linalg.norm(com_of(solver, sub, at, legs_at(solver, sub, at)) - sub.target, axis=1)
        p[missing[has]], norm[missing[has]], passes[missing[has]] = at[has], err[has], 1
    scalar = ~np.isfinite(norm)
    far = ~scalar & (norm > FAR_OUTSIDE) & (seed_error < norm)
    p[far], passes[far] = seed[far], passes[far] + 1
    live = np.flatnonzero(~scalar)
    first = descend(solver, rows.take(live), p[live], passes[live], nominal_jacobian)
    p[live], passes[live] = first.p, first.passes
    status = np.full(len(p), SolveStatus.MAX_ITERATIONS.value, dtype=object)
    status[live[first.outcome == CONVERGED]] = SolveStatus.CONVERGED.value
    status[live[first.outcome == STALLED]] = SolveStatus.UNREACHABLE.value
    again = (~far[live] & (first.outcome == STALLED) & (seed_error[live] < first.norm - _IMPROVEMENT)
             & (first.passes < solver.max_iterations))
    if again.any():
        rows_again = live[again]
        second = descend(solver, rows.take(rows_again), seed[rows_again], first.passes[again] + 1, nominal_jacobian)
        better = second.norm < first.norm[again]
        p[rows_again[better]] = second.p[better]
        passes[rows_again] = second.passes
        status[rows_again] = np.where(second.outcome == CONVERGED, SolveStatus.CONVERGED.value,
                                      SolveStatus.UNREACHABLE.value)
    return Finished(p, status, passes, scalar)
