"""The batch rows eq. 8 could not finish, finished on arrays: starts, seeds, restarts.

A row is handed over when its error stops falling (an unreachable target, mostly) or
when eq. 8's first posture already lay outside the feasible set. Each gets what the
single solve does (``PaperMode._run``), on numpy arrays of all of them:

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
construction; ``stance_feasibility.leg_grid`` itself), turned into torso positions p = Mᵀ·(q − v), v the
ankle from the hip in the pelvis frame P: each inside its own leg's limits. As in
``restarts``, they are ranked by the rough COM ‖p + R·(fixed moment)/M − X_tc‖ (here
from each leg's own samples alone, in float32, those out of the other leg's reach
dropped), the best-ranked checked against the other leg's limits (_CANDIDATES of them,
more where too few fit) and the first _EXACT feasible ones evaluated exactly.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..numerics.array_ops import ARRAY
from .constrained import (_CANDIDATES, _EXACT, _IMPROVEMENT, CONVERGED, FAR_OUTSIDE, STALLED, UNFINISHED,
                                descend)
from .rows import Rows, angles_at, com_of, feasible, legs_at
from ..legs.leg_kinematics import LegFrame, leg_angles
from ..results.result_types import SolveStatus
from ..verdicts.stance_feasibility import SAMPLE_INSET, LegGrid, leg_grid

if TYPE_CHECKING:
    from ..modes.paper_mode import PaperMode

_RANKING = np.float32  #: the samples are ranked in single precision


def _matrix(frame: LegFrame) -> np.ndarray:
    """M (W→P) of each row, (M, 3, 3)."""
    return np.stack([np.asarray(v) for v in frame.m], -1).reshape(-1, 3, 3)  # W→P, (M, 3, 3)


def best_samples(solver: "PaperMode", rows: Rows, thorough: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row the feasible sample whose COM is closest (M, 3) and its COM error (M,),
    inf where none of the checked candidates is feasible (all samples checked where
    ``thorough``, (M,) bool).

    With v = (x, ρ·sin r, −ρ·cos r) the ankle from the hip (‖v‖ = s) and c = Mᵀ·q +
    R·(fixed moment)/M − X_tc, the rough COM error is ‖c − Mᵀ·v‖² = ‖c‖² − 2·(M·c)·v + s²;
    the other leg's hip–ankle distance likewise ‖e − v‖, e = q − M·(its Mᵀ·q): both from
    two trig functions per sample, and the samples out of the other leg's reach dropped."""
    m = len(rows.target)
    frames, mats = rows.frames, [_matrix(fr) for fr in rows.frames]
    qs = [np.stack([np.asarray(v) for v in fr.q], -1) for fr in frames]
    centres = [np.einsum("nji,nj->ni", mat, q) for mat, q in zip(mats, qs)]  # Mᵀ·q: hip on the ankle
    starts, spans, rough = [], [], []  # per leg each (row, roll, knee)'s hip-pitch interval
    base = centres[0] + rows.offset - rows.target
    for i, (leg, fr) in enumerate(zip(solver.legs, frames)):
        gr, lo, hi = leg_grid(leg), leg.lower, leg.upper
        n0, n1, n2 = (np.asarray(v)[:, None] for v in fr.n)
        ca, sa = gr.cos_roll, gr.sin_roll
        ankle_roll = -np.arcsin(np.clip(ca * n1 + sa * n2, -1.0, 1.0))  # (M, R), eq. 9
        fits = (ankle_roll >= lo[4] + SAMPLE_INSET) & (ankle_roll <= hi[4] - SAMPLE_INSET)
        f = np.arctan2(n0, -sa * n1 + ca * n2)[:, :, None] - gr.knee  # hip pitch + ankle pitch, eq. 14
        pitch_lo = np.maximum(lo[1] + SAMPLE_INSET, f - (hi[3] - SAMPLE_INSET))  # ankle pitch ≤ upper
        pitch_hi = np.minimum(hi[1] - SAMPLE_INSET, f - (lo[3] + SAMPLE_INSET))
        ok = (pitch_hi >= pitch_lo) & fits[:, :, None]  # (M, R, K)
        # the samples in float32 (ranking only: positions are worked out again in float64)
        lo32, span = pitch_lo.astype(_RANKING), (pitch_hi - pitch_lo).astype(_RANKING)
        angle = lo32[..., None] + span[..., None] * gr.t.astype(_RANKING) + gr.beta[:, None].astype(_RANKING)
        s32 = gr.s[:, None].astype(_RANKING)
        sn, rho = np.sin(angle), np.cos(angle)  # (M, R, K, P); x = −s·sin, ρ = s·cos
        sn *= s32
        rho *= s32
        c = centres[i] + rows.offset - rows.target
        w = np.einsum("nij,nj->ni", mats[i], c)
        e = qs[i] - np.einsum("nij,nj->ni", mats[i], centres[1 - i])
        s2 = s32 * s32

        def twice_minus_dot(u: np.ndarray, constant: np.ndarray) -> np.ndarray:  # −2·u·v + constant, each sample
            u = u.astype(_RANKING)
            lateral = (-2.0 * (u[:, 1, None] * sa - u[:, 2, None] * ca)).astype(_RANKING)[:, :, None, None]
            out = (2.0 * u[:, 0, None, None, None]) * sn
            out += rho * lateral
            out += constant
            return out

        keep = ok[..., None] & (rho > 1e-6) & gr.interior  # the ankle below the hip
        # the other leg's reach: ‖e‖² − 2·e·v + s² ≤ (thigh + tibia)²
        keep &= twice_minus_dot(e, s2) <= ((leg.thigh + leg.tibia) ** 2 - (e * e).sum(axis=1)).astype(
            _RANKING)[:, None, None, None]
        # ‖c − Mᵀ·v‖² less the left leg's ‖c‖², a constant of the row (large for far targets)
        shift = ((c * c).sum(axis=1) - (base * base).sum(axis=1)).astype(_RANKING)[:, None, None, None]
        rough.append(np.where(keep, twice_minus_dot(w, s2 + shift), np.inf).reshape(m, -1))
        starts.append((pitch_lo + gr.beta).reshape(m, -1))
        spans.append((pitch_hi - pitch_lo).reshape(m, -1))
    start, span, rough = np.concatenate(starts, 1), np.concatenate(spans, 1), np.concatenate(rough, 1)
    best, error = np.zeros((m, 3)), np.full(m, np.inf)
    ranked = np.isfinite(rough).sum(axis=1)  # samples inside the own leg's limits and the other's reach
    live = np.flatnonzero(ranked > 0)  # (none: an impossible stance, most likely; the single solver says)
    # rows with too few feasible among the best-ranked: more candidates (_EXACT, then any), the
    # whole grid only where a posture is known to exist (an impossible stance has no sample)
    for stage, count in enumerate(_CANDIDATES + (rough.shape[1],)):
        if stage == len(_CANDIDATES):
            live = live[thorough[live]]
        if not live.size:
            break
        found, feasible_found = _closest(solver, rows.take(live), [mat[live] for mat in mats],
                                         [c[live] for c in centres], start[live], span[live], rough[live],
                                         min(count, int(ranked[live].max())))
        best[live], error[live] = found
        live = live[(feasible_found < (_EXACT if stage == 0 else 1)) & (ranked[live] > count)]
    return best, error


def _positions(grids: list[LegGrid], mats: list[np.ndarray], centres: list[np.ndarray], start: np.ndarray,
               span: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """p = Mᵀ·(q − v) of the samples at ``flat`` (M, C) indices (M, C, 3), in float64:
    a straight leg is a few 1e-14 m inside its reach, below float32's rounding."""
    g = grids[0]
    pitches, knees = g.t.size, g.knee.size
    per_leg = start.shape[1] // 2 * pitches  # samples per leg
    leg, within = flat // per_leg, flat % per_leg
    roll, knee, pitch = within // (knees * pitches), (within // pitches) % knees, within % pitches
    line = leg * (per_leg // pitches) + within // pitches  # the (leg, roll, knee) column of start/span
    angle = np.take_along_axis(start, line, 1) + np.take_along_axis(span, line, 1) * g.t[pitch]
    p = np.empty(flat.shape + (3,))
    for i, (grid, centre, mat) in enumerate(zip(grids, centres, mats)):  # each sample by its own leg
        at = np.nonzero(leg == i)
        r, k = roll[at], knee[at]
        x, rho = -grid.s[k] * np.sin(angle[at]), grid.s[k] * np.cos(angle[at])
        m = mat[at[0]]
        p[at] = centre[at[0]] - (x[:, None] * m[:, 0] + (rho * grid.sin_roll[r])[:, None] * m[:, 1]
                                 - (rho * grid.cos_roll[r])[:, None] * m[:, 2])  # Mᵀ·q − Mᵀ·v
    return p


def _closest(solver: "PaperMode", rows: Rows, mats: list[np.ndarray], centres: list[np.ndarray], start: np.ndarray,
             span: np.ndarray, rough: np.ndarray, count: int) -> tuple[tuple[np.ndarray, np.ndarray], np.ndarray]:
    """Of each row's ``count`` best-ranked samples, the first _EXACT feasible evaluated
    exactly: the closest (position, COM error), and how many feasible were found (≤ _EXACT)."""
    m = len(start)
    top = np.argpartition(rough, count - 1, axis=1)[:, :count]
    top = np.take_along_axis(top, np.argsort(np.take_along_axis(rough, top, 1), axis=1), 1)
    cand = _positions([leg_grid(leg) for leg in solver.legs], mats, centres, start, span, top)  # (M, C, 3), best first
    # each sample is inside its own leg's limits by construction: the other leg decides
    fit = np.isfinite(np.take_along_axis(rough, top, 1))
    own, each = top // (rough.shape[1] // 2), np.repeat(np.arange(m), count).reshape(m, count)
    for i, leg in enumerate(solver.legs):
        sel = fit & (own == 1 - i)
        at, frame = cand[sel], rows.packed[i][:, each[sel]]  # that leg's frame alone
        angles = leg_angles(leg, LegFrame(tuple(frame[:9]), tuple(frame[9:12]), tuple(frame[12:])),
                            at[:, 0], at[:, 1], at[:, 2], ARRAY)
        a = np.stack(angles[:5], -1)
        fit[sel] = (angles[5] <= 0) & np.all((a >= np.array(leg.lower)) & (a <= np.array(leg.upper)), axis=1)
    pick = np.argsort(~fit, axis=1, kind="stable")[:, :_EXACT]  # the first few feasible ones
    valid = np.take_along_axis(fit, pick, 1)
    exact = np.take_along_axis(cand, pick[..., None], 1).reshape(-1, 3)
    sub = rows.take(np.repeat(np.arange(m), _EXACT))
    legs = legs_at(solver, sub, exact)
    err = np.linalg.norm(com_of(solver, sub, exact, legs) - sub.target, axis=1)
    err = np.where(valid & feasible(solver, legs).reshape(m, _EXACT), err.reshape(m, _EXACT), np.inf)
    best = np.argmin(err, axis=1)
    return (exact.reshape(m, _EXACT, 3)[np.arange(m), best], err[np.arange(m), best]), valid.sum(axis=1)


class Finished(NamedTuple):
    """What :func:`finish` gives each row."""

    p: np.ndarray  #: (M, 3) feasible torso positions (undefined where ``scalar``)
    status: np.ndarray  #: (M,) SolveStatus values
    passes: np.ndarray  #: (M,)
    scalar: np.ndarray  #: (M,) rows left to the single solver


def finish(solver: "PaperMode", rows: Rows, p: np.ndarray, norm: np.ndarray, passes: np.ndarray,
           nominal: np.ndarray) -> Finished:
    """Steps 1–4 of the module doc for M rows: ``p`` (M, 3) where eq. 8 met the boundary
    with COM error ``norm`` (inf where eq. 8 never had a feasible posture), ``passes``
    used, ``nominal`` (M, 3) the nominal torso positions."""
    nominal_jacobian = np.linalg.inv(np.reshape(solver.initial_inverse_jacobian, (3, 3)))
    p, norm, passes = p.copy(), norm.copy(), passes.copy()
    missing = np.flatnonzero(~np.isfinite(norm))
    sub = rows.take(missing)
    at = nominal[missing]
    fine = feasible(solver, angles_at(solver, sub, at))
    known = np.isfinite(norm)  # rows known to have a posture: all samples are worth checking there
    known[missing[fine]] = True
    seed, seed_error = best_samples(solver, rows, known)
    if missing.size:
        at[~fine] = seed[missing[~fine]]
        has = fine | np.isfinite(seed_error[missing])
        err = np.linalg.norm(com_of(solver, sub, at, legs_at(solver, sub, at)) - sub.target, axis=1)
        p[missing[has]], norm[missing[has]], passes[missing[has]] = at[has], err[has], 1
    scalar = ~np.isfinite(norm)
    far = ~scalar & (norm > FAR_OUTSIDE) & (seed_error < norm) & (passes < solver.max_iterations)
    p[far], passes[far] = seed[far], passes[far] + 1
    live = np.flatnonzero(~scalar)
    first = descend(solver, rows.take(live), p[live], passes[live], nominal_jacobian)
    scalar[live[first.outcome == UNFINISHED]] = True
    p[live], passes[live] = first.p, first.passes
    status = np.full(len(p), SolveStatus.MAX_ITERATIONS.value, dtype=object)
    status[live[first.outcome == CONVERGED]] = SolveStatus.CONVERGED.value
    status[live[first.outcome == STALLED]] = SolveStatus.UNREACHABLE.value
    again = (~far[live] & (first.outcome == STALLED) & (seed_error[live] < first.norm - _IMPROVEMENT)
             & (first.passes < solver.max_iterations))
    if again.any():
        rows_again = live[again]
        second = descend(solver, rows.take(rows_again), seed[rows_again], first.passes[again] + 1, nominal_jacobian)
        scalar[rows_again[second.outcome == UNFINISHED]] = True
        better = second.norm < first.norm[again]
        p[rows_again[better]] = second.p[better]
        passes[rows_again] = second.passes
        status[rows_again] = np.where(second.outcome == CONVERGED, SolveStatus.CONVERGED.value,
                                      SolveStatus.UNREACHABLE.value)
    return Finished(p, status, passes, scalar)
