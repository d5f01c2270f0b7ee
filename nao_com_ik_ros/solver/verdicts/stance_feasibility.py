"""Does any posture exist for a torso orientation and two ankles (free feet, h fixed)?

That depends on the stance alone, not on the COM target: it asks whether the two legs'
feasible sets of torso positions intersect. Each leg's set is described by its joint
space: with ``HipYawPitch`` fixed and the sole flat,

- hip roll r fixes the leg's plane, and with W's vertical n seen in the pelvis frame it
  fixes ankle roll = −asin(n_y(r)) and the foot's total pitch φ(r) (eq. 9, 14), so hip
  roll must lie where both rolls are inside their limits;
- in that plane hip pitch b, knee k and ankle pitch a = φ(r) − b − k must be inside
  theirs: for each knee, an interval of hip pitch;
- the knee gives the hip–ankle distance (eq. 13), and the ankle must lie below the hip.

:func:`feasible_start` samples this joint space of each leg (a grid over hip roll, knee
and hip pitch inside every limit), turns each sample into the torso position it implies
(p = Mᵀ·(q − v), v the ankle relative to the hip), and checks the other leg there, all
samples at once with the closed-form legs on arrays. A sample feasible for both legs is
a posture: the stance is possible. When no roll is admissible for a leg, or the ankles
are farther apart than the legs can span, it is impossible outright. Only the narrow
remaining band — each leg fine alone, no sample fitting both — is settled by a few
projection steps from each of the four samples closest to fitting, when the closest is
within 0.12 rad, and (the paper mode's stances other than the paper's own, where these
thresholds were measured) within 0.6 rad by the caller's closer look: finer samples zoomed
in on the nearest (``stance_witness``), projected from likewise unless they still miss by
0.2 rad. ``stance_refusal_check`` searches every refused stance again far more
thoroughly: of 423 free-feet refusals not for overlapping soles among 4,000 random
requests (seed 79) it found a posture for none. :func:`stance_bindings` runs the same
check on many stances at once, for a batch's rows without a posture.
"""
from __future__ import annotations

from typing import Callable, NamedTuple, Optional

import numpy as np

from ..stances.feasible_set import Evaluation, Stance, TorsoSpace
from ..legs.leg_kinematics import LegBodies, LegFrame

_ROLLS, _KNEES, _PITCHES = 11, 7, 4  #: samples per leg inside every limit (plus the edges)
_CACHED_STANCES = 32  #: stances whose samples are kept (a node or a workspace map reuses one)
SAMPLE_INSET = 1e-6  #: rad kept inside each bound by the samples
_BENT = 0.05  #: rad: the straightest knee sampled inside (beside the straight leg itself)
_EDGE = 0.05  #: fraction of each hip-pitch interval between its ends and the inner samples
_NEAR_MISS = 0.12  #: rad: a nearest miss closer than this is projected from (at 0.03, 3 % of refusals were wrong)
#: rad: a nearest miss closer than this gets the caller's closer look, whose zoomed samples
#: missing by FAR_REFINED refuse the stance (both measured on planted stances, ``stance_verdict``)
FAR_MISS, FAR_REFINED = 0.6, 0.2
_FALLBACK_STEPS = 8  #: projection steps tried from each of the samples closest to fitting both legs
NEAR_STARTS = 4  #: those samples (the closest one alone missed 2 of 1,073 postures in a refusal check)
_ROWS_PER_CHUNK = 128  #: stances checked per set of array operations (bounds the arrays to a few MB)


class StanceCheck(NamedTuple):
    """The verdict: a feasible posture (``start``) or the constraint that rules one out."""

    start: Optional[Evaluation]
    binding: str  #: what makes the stance impossible ("" when possible)


class LegGrid(NamedTuple):
    """The stance-independent part of a leg's joint-space grid (also the batch's seeds)."""

    roll: np.ndarray  #: (R,) hip roll samples
    cos_roll: np.ndarray
    sin_roll: np.ndarray
    knee: np.ndarray  #: (K,) knee samples, the straight leg first
    s: np.ndarray  #: (K,) hip–ankle distance at each knee (eq. 13)
    beta: np.ndarray  #: (K,) thigh–line angle at each knee
    t: np.ndarray  #: (P,) fractions of each hip-pitch interval, its ends first and last
    interior: np.ndarray  #: (K, P): all but the straight leg at an end of its pitch interval


_GRIDS: dict[tuple, LegGrid] = {}


def leg_grid(leg: LegBodies) -> LegGrid:
    """The grid of the module doc for one leg, made once per set of limits and lengths."""
    key = (leg.lower, leg.upper, leg.thigh, leg.tibia)
    grid = _GRIDS.get(key)
    if grid is None:
        lo, hi, l1, l2 = leg.lower, leg.upper, leg.thigh, leg.tibia
        roll = np.linspace(lo[0] + SAMPLE_INSET, hi[0] - SAMPLE_INSET, _ROLLS)
        straight = max(lo[2], 0.0) + SAMPLE_INSET
        knee = np.concatenate([[straight], np.linspace(straight + _BENT, hi[2] - SAMPLE_INSET, _KNEES)])
        s = np.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * np.cos(knee))
        beta = np.arctan2(l2 * np.sin(knee), l1 + l2 * np.cos(knee))
        t = np.concatenate([[0.0], np.linspace(_EDGE, 1.0 - _EDGE, _PITCHES), [1.0]])
        interior = np.ones((_KNEES + 1, _PITCHES + 2), dtype=bool)
        interior[0, 0] = interior[0, -1] = False
        grid = _GRIDS[key] = LegGrid(roll, np.cos(roll), np.sin(roll), knee, s, beta, t, interior)
    return grid


class Samples(NamedTuple):
    """Feasible torso positions sampled from both legs' joint spaces."""

    p: np.ndarray  #: (K, 3) torso positions in W where both legs are inside every limit
    #: (K,) all but those with a straight leg at a pitch limit: the tip of a thin horn of
    #: the set, a corner no search started there can leave (good seeds, these others)
    interior: np.ndarray
    #: (K, 3) the samples closest to fitting, closest first, when none fits (else None)
    nearest_miss: Optional[np.ndarray]
    miss: float  #: the closest one's largest violation (rad, or 1 + m out of reach)
    binding: str  #: when no leg sample exists at all, the joint that rules the leg out


def sample_postures(space: TorsoSpace, stance: Stance) -> Samples:
    """The samples of the module doc: each leg's joint-space grid turned into torso
    positions, kept where the other leg fits too. They depend on the stance's geometry
    alone (not the target, not the arms), so the last few stances' are kept."""
    key = (stance.r, stance.frames[0].q, stance.frames[1].q)
    cache = space.sample_cache
    samples = cache.get(key)
    if samples is None:
        if len(cache) >= _CACHED_STANCES:
            cache.pop(next(iter(cache)))
        samples = cache[key] = _sample(space, stance)
    return samples


class _PairGrid(NamedTuple):
    """Both legs' grids on a leading axis of two, flattened to one row of R·K·P samples per
    leg (roll slowest, hip-pitch fraction fastest) so that every array operation runs over
    long contiguous rows: on arrays this small numpy's cost is per call and per inner loop."""

    cos_roll: np.ndarray  #: (2, R) hip roll samples
    sin_roll: np.ndarray
    per_roll: int  #: samples per hip roll (K·P: a hip roll's samples are consecutive)
    cos_each: np.ndarray  #: (2, N) cos and sin of each sample's hip roll
    sin_each: np.ndarray
    knee: np.ndarray  #: (2, N) each sample's knee, hip–ankle distance (eq. 13) and thigh–line angle
    s: np.ndarray
    beta: np.ndarray
    t: np.ndarray  #: (N,) each sample's fraction of its hip-pitch interval
    interior: np.ndarray  #: (N,)
    bounds: tuple  #: per leg (2, 1): ankle roll lo + inset, hi − inset, hip pitch ..., ankle pitch hi, lo
    middle: np.ndarray  #: (5, 2, 1) the middle of the other leg's (reversed order) five ranges, for the cross check
    half: np.ndarray  #: (5, 2, 1) their half widths


_PAIR_GRIDS: dict[tuple, _PairGrid] = {}


def _pair_grid(legs: tuple[LegBodies, LegBodies]) -> _PairGrid:
    key = tuple((leg.lower, leg.upper, leg.thigh, leg.tibia) for leg in legs)
    pair = _PAIR_GRIDS.get(key)
    if pair is None:
        grids = [leg_grid(leg) for leg in legs]
        shape = (_ROLLS, _KNEES + 1, _PITCHES + 2)
        roll_of, knee_of, t_of = (index.ravel() for index in np.indices(shape))

        def each(name: str, index: np.ndarray) -> np.ndarray:
            return np.stack([getattr(g, name)[index] for g in grids])

        def per_leg(values: list) -> np.ndarray:
            return np.array(values, dtype=float)[:, None]

        bounds = (per_leg([leg.lower[4] + SAMPLE_INSET for leg in legs]), per_leg([leg.upper[4] - SAMPLE_INSET for leg in legs]),
                  per_leg([leg.lower[1] + SAMPLE_INSET for leg in legs]), per_leg([leg.upper[1] - SAMPLE_INSET for leg in legs]),
                  per_leg([leg.upper[3] - SAMPLE_INSET for leg in legs]), per_leg([leg.lower[3] + SAMPLE_INSET for leg in legs]))
        other = (legs[1], legs[0])
        lower = np.array([leg.lower for leg in other]).T[:, :, None]
        upper = np.array([leg.upper for leg in other]).T[:, :, None]
        pair = _PAIR_GRIDS[key] = _PairGrid(
            np.stack([g.cos_roll for g in grids]), np.stack([g.sin_roll for g in grids]), shape[1] * shape[2],
            each("cos_roll", roll_of), each("sin_roll", roll_of),
            each("knee", knee_of), each("s", knee_of), each("beta", knee_of), grids[0].t[t_of],
            grids[0].interior.ravel()[knee_of * shape[2] + t_of], bounds,
            0.5 * (upper + lower), 0.5 * (upper - lower))
    return pair


_NO_SAMPLES = (np.empty((0, 3)), np.empty(0, dtype=bool), None, np.inf)


class _OwnSamples(NamedTuple):
    """Each leg's joint-space grid inside that leg's own limits, as torso positions (the
    other leg not yet checked there)."""

    p: np.ndarray  #: (2, 3, N) torso positions in W (by coordinate) implied by leg 0's, leg 1's samples
    keep: np.ndarray  #: (2, N) the sample is inside every limit of its own leg
    binding: str  #: when a leg has no sample at all, the joint that rules it out ("" else)


def _own_samples(space: TorsoSpace, stance: Stance) -> _OwnSamples:
    """Each leg's grid (hip roll where the ankle roll fits, per knee the hip-pitch interval
    where the ankle pitch fits, the ankle below the hip) turned into torso positions
    p = Mᵀ·(q − v), v the ankle relative to the hip: both legs in one set of array
    operations, as few as can be."""
    frames = stance.frames
    m = np.array([frames[0].m, frames[1].m]).reshape(2, 3, 3)
    p, keep, flags = _leg_samples(_pair_grid(space.legs), m, np.array([frames[0].q, frames[1].q]))
    joint = _ruling_joint(space.legs, flags)
    if joint:
        return _OwnSamples(np.empty((2, 3, 0)), np.empty((2, 0), dtype=bool), joint)
    return _OwnSamples(p, keep, "")


def _ruling_joint(legs: tuple[LegBodies, LegBodies], flags: tuple) -> str:
    """For one stance's flags of :func:`_leg_samples` ((2,) each), the joint that rules
    out a leg without any sample: its ankle roll, else its ankle pitch, else its hip
    pitch (the ankle above the hip); "" when both legs have samples."""
    for found, joint in zip(flags, (4, 3, 1)):
        if not found.all():
            return legs[int(np.argmin(found))].names[joint]
    return ""


def _leg_samples(g: _PairGrid, m: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple]:
    """:func:`_own_samples` on arrays, for one stance or many on leading axes: ``m`` (…, 2,
    3, 3) each leg's W→P, ``q`` (…, 2, 3) its ankle in P. Returns p (…, 2, 3, N), keep (…,
    2, N) and whether each leg has a hip roll where the ankle roll fits, a sample where
    the ankle pitch fits too, one with the ankle below the hip ((…, 2) each)."""
    roll_lo, roll_hi, pitch_min, pitch_max, ankle_max, ankle_min = g.bounds
    n0, n1, n2 = m[..., 0, 2:], m[..., 1, 2:], m[..., 2, 2:]  # W's vertical in P, (…, 2, 1) each
    ca, sa = g.cos_roll, g.sin_roll  # per hip roll (2, R): the sole's roll and pitch
    ankle_roll = -np.arcsin(np.clip(ca * n1 + sa * n2, -1.0, 1.0))
    fits = (ankle_roll >= roll_lo) & (ankle_roll <= roll_hi)
    f_k = np.arctan2(n0, ca * n2 - sa * n1).repeat(g.per_roll, -1) - g.knee  # the foot's total pitch b + k + a, less k
    pitch_lo = np.maximum(pitch_min, f_k - ankle_max)  # ankle pitch ≤ upper
    pitch_hi = np.minimum(pitch_max, f_k - ankle_min)  # ankle pitch ≥ lower
    ok = (pitch_hi >= pitch_lo) & fits.repeat(g.per_roll, -1)
    angle = pitch_lo + (pitch_hi - pitch_lo) * g.t + g.beta  # hip–ankle line: b + β
    forward, depth = g.s * np.sin(angle), g.s * np.cos(angle)  # −x and ρ of the ankle
    keep = ok & (depth > 1e-6)  # the ankle below the hip
    # p = Mᵀ·q + Mᵀ·(−x, −ρ·sin r, ρ·cos r): one batched product over the samples
    base = np.einsum("...lk,...lkj->...lj", q, m)[..., None]
    ankle = np.stack([forward, -depth * g.sin_each, depth * g.cos_each], axis=-2)  # (…, 2, 3, N)
    return base + np.matmul(m.swapaxes(-1, -2), ankle), keep, (fits.any(-1), ok.any(-1), keep.any(-1))


def other_leg_violation(space: TorsoSpace, stance: Stance, p: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """For torso positions p (2, 3, N) — row 0 from leg 0's samples, row 1 from leg 1's —
    the largest violation (rad, or 1 + m out of reach) of the *other* leg's limits there,
    by ``leg_angles``'s closed form in that leg's frame: (2, N), ≤ 0 where it fits, inf
    where not ``keep``."""
    frames = stance.frames
    return _violation(space, np.array([frames[1].m, frames[0].m]).reshape(2, 3, 3),
                      np.array([frames[1].q, frames[0].q]), np.array([frames[1].n, frames[0].n]), p, keep)


def _violation(space: TorsoSpace, om: np.ndarray, oq: np.ndarray, on: np.ndarray,
               p: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """:func:`other_leg_violation` on arrays, for one stance or many on leading axes: the
    other legs' ``om`` (…, 2, 3, 3), ``oq`` and ``on`` (…, 2, 3)."""
    g = _pair_grid(space.legs)
    v = oq[..., None] - np.matmul(om, p)  # the other ankle seen from its hip
    ox, oy, oz = v[..., 0, :], v[..., 1, :], v[..., 2, :]  # (…, 2, N) each
    on0, on1, on2 = on[..., 0, None], on[..., 1, None], on[..., 2, None]
    l1, l2 = space.legs[0].thigh, space.legs[0].tibia  # NAO's legs: the same lengths
    s2 = ox * ox + oy * oy + oz * oz
    reach = np.sqrt(s2) - (l1 + l2)
    if not (keep & (reach <= 0.0)).any():  # (an impossible stance, mostly) no angles to check
        return np.where(keep, 1.0 + reach, np.inf)
    rows = (slice(None),) + (None,) * (s2.ndim - 2)  # (5, 2, 1) ranges across any leading axes
    angles, _, _ = limit_excess(ox, oy, oz, s2, on0, on1, on2, g.middle[rows], g.half[rows], l1, l2)
    return np.where(keep, np.where(reach > 0.0, 1.0 + reach, angles), np.inf)


def limit_excess(x: np.ndarray, y: np.ndarray, z: np.ndarray, s2: np.ndarray, n0: np.ndarray, n1: np.ndarray,
                 n2: np.ndarray, middle: np.ndarray, half: np.ndarray, thigh: float,
                 tibia: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A leg's closed form (``leg_kinematics.leg_angles``) on arrays, from its ankle seen
    from its hip (x, y, z), s2 = x² + y² + z², and W's vertical (n0, n1, n2) in its pelvis
    frame (broadcast against x): the largest of |angle − middle| − half over its five
    joints (rad, ≤ 0 inside every limit; ``middle`` and ``half`` (5, …) broadcast likewise),
    and the hip roll's cos and sin. The reach is the caller's (the angles mean nothing
    beyond it)."""
    l1, l2 = thigh, tibia
    a = np.empty((5,) + s2.shape)  # the leg's five angles, joint by joint
    roll, pitch, knee, ankle_pitch, ankle_roll = a
    ck = np.clip((s2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0)
    np.arccos(ck, out=knee)
    rho = np.maximum(np.hypot(y, z), 1e-12)  # the ankle's distance from the hip-roll axis
    cr, sr = -z / rho, y / rho  # cos and sin of the hip roll atan2(y, −z)
    np.arctan2(y, -z, out=roll)
    np.subtract(np.arctan2(-x, rho), np.arctan2(l2 * np.sqrt(1.0 - ck * ck), l1 + l2 * ck), out=pitch)
    np.subtract(np.arctan2(n0, cr * n2 - sr * n1) - pitch, knee, out=ankle_pitch)
    np.negative(np.arcsin(np.clip(cr * n1 + sr * n2, -1.0, 1.0)), out=ankle_roll)
    a -= middle  # the largest of max(a − upper, lower − a) = |a − middle| − half
    return (np.abs(a, out=a) - half).max(axis=0), cr, sr


def _sample(space: TorsoSpace, stance: Stance) -> Samples:
    """Each leg's own samples, kept where the other leg fits too. When a leg has no
    sample, the joint that rules it out."""
    own = _own_samples(space, stance)
    if own.binding:
        return Samples(*_NO_SAMPLES, own.binding)
    p, interior = own.p, _pair_grid(space.legs).interior
    over = other_leg_violation(space, stance, p, own.keep)
    fit = over <= 0.0
    if fit.any():
        return Samples(np.concatenate([p[0][:, fit[0]], p[1][:, fit[1]]], axis=1).T,
                       np.concatenate([interior[fit[0]], interior[fit[1]]]), None, 0.0, "")
    nearest = np.argsort(over, axis=None)[:NEAR_STARTS]
    leg, sample = np.divmod(nearest, over.shape[1])
    return Samples(*_NO_SAMPLES[:2], p[leg, :, sample], float(over.flat[nearest[0]]), "")


def stance_bindings(space: TorsoSpace, frames: tuple[LegFrame, LegFrame]) -> list[Optional[str]]:
    """The sampled stance check of M stances at once (a batch's rows without a posture),
    ``frames`` with entries of M rows: per row the constraint that makes the stance
    impossible, named as :func:`feasible_start` names it, or None where a sample fits
    both legs (a posture exists) or the nearest miss is close enough that only a closer
    look can tell. The nominal torso position is the caller's to check first."""
    m = np.stack([np.stack(f.m, -1).reshape(-1, 3, 3) for f in frames], 1)  # (M, 2, 3, 3)
    q = np.stack([np.stack(f.q, -1) for f in frames], 1)  # (M, 2, 3)
    n = np.stack([np.stack(f.n, -1) for f in frames], 1)
    g, legs = _pair_grid(space.legs), space.legs
    names: list[Optional[str]] = [None] * len(m)
    for first in range(0, len(m), _ROWS_PER_CHUNK):
        rows = slice(first, first + _ROWS_PER_CHUNK)
        p, keep, flags = _leg_samples(g, m[rows], q[rows])
        decided = ~flags[2].all(-1)  # a leg without any sample (keep ⊆ ok ⊆ fits)
        for i in np.flatnonzero(decided).tolist():
            names[first + i] = _ruling_joint(legs, tuple(found[i] for found in flags))
        over = _violation(space, m[rows, ::-1], q[rows, ::-1], n[rows, ::-1], p, keep).reshape(len(p), -1)
        nearest = over.argmin(-1)
        miss = over[np.arange(len(p)), nearest]
        for i in np.flatnonzero(~decided & (miss >= _NEAR_MISS)).tolist():
            leg, sample = divmod(int(nearest[i]), keep.shape[-1])
            row = tuple(LegFrame(tuple(m[first + i, k].ravel().tolist()), tuple(q[first + i, k].tolist()),
                                 tuple(n[first + i, k].tolist())) for k in (0, 1))
            stance = Stance((), row, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # only the legs' frames matter here
            start = tuple(p[i, leg, :, sample].tolist())
            names[first + i] = space.binding_name(space.evaluate(stance, start).binding)
    return names


def feasible_start(space: TorsoSpace, stance: Stance, nominal: tuple[float, float, float],
                   closer: Optional[Callable[[], list]] = None) -> StanceCheck:
    """A feasible posture for the stance (the nominal torso position if it is one), or
    the verdict that none exists and the constraint that says so. ``closer``, if given, is
    the closer look of a stance whose samples miss by less than :data:`FAR_MISS`: it
    returns torso positions (finer samples) to check and project from before refusing."""
    ev = space.evaluate(stance, nominal)
    if ev.feasible:
        return StanceCheck(ev, "")
    samples = sample_postures(space, stance)
    if len(samples.p):
        # the fitting sample nearest the nominal torso position: a posture like the usual one
        best = samples.p[np.argmin(((samples.p - np.array(nominal)) ** 2).sum(axis=1))]
        return StanceCheck(space.evaluate(stance, tuple(best.tolist())), "")
    if samples.nearest_miss is None:
        return StanceCheck(None, samples.binding)
    starts = [tuple(p.tolist()) for p in samples.nearest_miss]
    if samples.miss < _NEAR_MISS:  # maybe a sliver between the samples: look closer
        for start in starts:
            ev = space.project(stance, start, steps=_FALLBACK_STEPS)
            if ev is not None:
                return StanceCheck(ev, "")
    if closer is not None and samples.miss < FAR_MISS:
        for start in closer():
            ev = space.project(stance, start, steps=_FALLBACK_STEPS)
            if ev is not None:
                return StanceCheck(ev, "")
    return StanceCheck(None, space.binding_name(space.evaluate(stance, starts[0]).binding))


def max_ankle_distance(space: TorsoSpace, hip_offset_y: float) -> float:
    """The widest stance the legs can ever span: both straight out sideways (m)."""
    leg = space.legs[0]
    return 2.0 * (hip_offset_y + leg.thigh + leg.tibia)
