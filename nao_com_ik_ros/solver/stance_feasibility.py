"""Does any double-support posture exist for a torso orientation and ankle distance?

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
projection steps from the sample closest to fitting.
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from .array_ops import ARRAY
from .feasible_set import Evaluation, Stance, TorsoSpace
from .leg_kinematics import LegBodies, LegFrame, leg_angles

_ROLLS, _KNEES, _PITCHES = 11, 7, 4  #: samples per leg inside every limit (plus the edges)
_CACHED_STANCES = 32  #: stances whose samples are kept (a node or a workspace map reuses one)
_INSET = 1e-6  #: rad kept inside each bound by the samples
_BENT = 0.05  #: rad: the straightest knee sampled inside (beside the straight leg itself)
_EDGE = 0.05  #: fraction of each hip-pitch interval between its ends and the inner samples
_NEAR_MISS = 0.03  #: rad: a nearest miss closer than this is looked at more closely
_FALLBACK_STEPS = 4  #: projection steps tried from the sample closest to fitting both legs


class StanceCheck(NamedTuple):
    """The verdict: a feasible posture (``start``) or the constraint that rules one out."""

    start: Optional[Evaluation]
    binding: str  #: what makes the stance impossible ("" when possible)


class _LegGrid(NamedTuple):
    """The stance-independent part of a leg's joint-space grid."""

    roll: np.ndarray  #: (R,) hip roll samples
    cos_roll: np.ndarray
    sin_roll: np.ndarray
    knee: np.ndarray  #: (1, K, 1) knee samples, the straight leg first
    s: np.ndarray  #: (1, K, 1) hip–ankle distance at each knee (eq. 13)
    beta: np.ndarray  #: (1, K, 1) thigh–line angle at each knee
    t: np.ndarray  #: (P,) fractions of each hip-pitch interval, its ends first and last
    interior: np.ndarray  #: (1, K, P): all but the straight leg at an end of its pitch interval


_GRIDS: dict[tuple, _LegGrid] = {}


def _grid(leg: LegBodies) -> _LegGrid:
    key = (leg.lower, leg.upper, leg.thigh, leg.tibia)
    grid = _GRIDS.get(key)
    if grid is None:
        lo, hi, l1, l2 = leg.lower, leg.upper, leg.thigh, leg.tibia
        roll = np.linspace(lo[0] + _INSET, hi[0] - _INSET, _ROLLS)
        straight = max(lo[2], 0.0) + _INSET
        knee = np.concatenate([[straight], np.linspace(straight + _BENT, hi[2] - _INSET, _KNEES)])
        knee = knee[None, :, None]
        s = np.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * np.cos(knee))
        beta = np.arctan2(l2 * np.sin(knee), l1 + l2 * np.cos(knee))
        t = np.concatenate([[0.0], np.linspace(_EDGE, 1.0 - _EDGE, _PITCHES), [1.0]])
        interior = np.ones((1, _KNEES + 1, _PITCHES + 2), dtype=bool)
        interior[:, 0, 0] = interior[:, 0, -1] = False
        grid = _GRIDS[key] = _LegGrid(roll, np.cos(roll), np.sin(roll), knee, s, beta, t, interior)
    return grid


def _leg_samples(leg: LegBodies, frame: LegFrame) -> tuple[np.ndarray, np.ndarray, str]:
    """Ankle-relative-to-hip vectors v in P (K, 3) of a grid of the leg's joint space
    inside every limit and which of them are seeds (K,, see ``Samples.interior``), or empty
    arrays and the name of the joint that rules the leg out."""
    lo, hi = leg.lower, leg.upper
    n0, n1, n2 = frame.n
    grid = _grid(leg)
    ca, sa = grid.cos_roll, grid.sin_roll
    ankle_roll = -np.arcsin(np.clip(ca * n1 + sa * n2, -1.0, 1.0))
    fits = (ankle_roll >= lo[4] + _INSET) & (ankle_roll <= hi[4] - _INSET)
    if not fits.any():
        return np.empty((0, 3)), np.empty(0, dtype=bool), leg.names[4]
    roll, ca, sa = grid.roll[fits], ca[fits], sa[fits]
    f = np.arctan2(n0, -sa * n1 + ca * n2)[:, None, None]  # the foot's total pitch b + k + a
    k = grid.knee
    pitch_lo = np.maximum(lo[1] + _INSET, f - k - (hi[3] - _INSET))  # ankle pitch ≤ upper
    pitch_hi = np.minimum(hi[1] - _INSET, f - k - (lo[3] + _INSET))  # ankle pitch ≥ lower
    ok = pitch_hi >= pitch_lo  # (R, K, 1)
    if not ok.any():
        return np.empty((0, 3)), np.empty(0, dtype=bool), leg.names[3]
    angle = pitch_lo + (pitch_hi - pitch_lo) * grid.t + grid.beta  # hip–ankle line: b + β
    s = np.broadcast_to(grid.s, angle.shape)
    x, rho = -s * np.sin(angle), s * np.cos(angle)
    keep = np.broadcast_to(ok, angle.shape) & (rho > 1e-6)  # the ankle below the hip
    if not keep.any():
        return np.empty((0, 3)), np.empty(0, dtype=bool), leg.names[1]
    r = np.broadcast_to(roll[:, None, None], angle.shape)[keep]
    x, rho = x[keep], rho[keep]
    interior = np.broadcast_to(grid.interior, angle.shape)[keep]
    return np.stack([x, rho * np.sin(r), -rho * np.cos(r)], -1), interior, ""


def _torso_positions(frame: LegFrame, v: np.ndarray) -> np.ndarray:
    """p with q − M·p = v: p = Mᵀ·(q − v), M orthogonal (K, 3)."""
    m = np.array(frame.m).reshape(3, 3)
    return (np.array(frame.q) - v) @ m


class Samples(NamedTuple):
    """Feasible torso positions sampled from both legs' joint spaces."""

    p: np.ndarray  #: (K, 3) torso positions in W where both legs are inside every limit
    #: (K,) all but those with a straight leg at a pitch limit: the tip of a thin horn of
    #: the set, a corner no search started there can leave (good seeds, these others)
    interior: np.ndarray
    nearest_miss: Optional[np.ndarray]  #: (3,) the sample closest to fitting, when none fits
    miss: float  #: that sample's largest violation (rad, or 1 + m out of reach)
    binding: str  #: when no leg sample exists at all, the joint that rules the leg out


def sample_postures(space: TorsoSpace, stance: Stance) -> Samples:
    """The samples of the module doc: each leg's joint-space grid turned into torso
    positions, kept where the other leg fits too. They depend on the stance's geometry
    alone (not the target, not the arms), so the last few stances' are kept."""
    key = (stance.r, stance.frames[1].q)
    cache = space.sample_cache
    samples = cache.get(key)
    if samples is None:
        if len(cache) >= _CACHED_STANCES:
            cache.pop(next(iter(cache)))
        samples = cache[key] = _sample(space, stance)
    return samples


def _sample(space: TorsoSpace, stance: Stance) -> Samples:
    fitting, interiors, misses, worst = [], [], [], []
    legs, frames = space.legs, stance.frames
    for i in (0, 1):
        v, interior, binding = _leg_samples(legs[i], frames[i])
        if not len(v):
            return Samples(np.empty((0, 3)), np.empty(0, dtype=bool), None, np.inf, binding)
        p = _torso_positions(frames[i], v)  # inside every limit of leg i by construction
        other, frame = legs[1 - i], frames[1 - i]
        angles = leg_angles(other, frame, p[:, 0], p[:, 1], p[:, 2], ARRAY)
        a = np.stack(angles[:5], -1)
        over = np.maximum(a - np.array(other.upper), np.array(other.lower) - a).max(axis=1)
        over = np.where(angles[5] > 0.0, 1.0 + angles[5], over)
        fitting.append(p[over <= 0.0])
        interiors.append(interior[over <= 0.0])
        misses.append(p[int(np.argmin(over))])
        worst.append(float(over.min()))
    p = np.concatenate(fitting)
    closest = int(np.argmin(worst))
    return Samples(p, np.concatenate(interiors), None if len(p) else misses[closest], worst[closest], "")


def feasible_start(space: TorsoSpace, stance: Stance, nominal: tuple[float, float, float]) -> StanceCheck:
    """A feasible posture for the stance (the nominal torso position if it is one), or
    the verdict that none exists and the constraint that says so."""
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
    start = tuple(samples.nearest_miss.tolist())
    if samples.miss < _NEAR_MISS:  # maybe a sliver between the samples: look closer
        ev = space.project(stance, start, steps=_FALLBACK_STEPS)
        if ev is not None:
            return StanceCheck(ev, "")
    return StanceCheck(None, space.binding_name(space.evaluate(stance, start).binding))


def max_ankle_distance(space: TorsoSpace, hip_offset_y: float) -> float:
    """The widest stance the legs can ever span: both straight out sideways (m)."""
    leg = space.legs[0]
    return 2.0 * (hip_offset_y + leg.thigh + leg.tibia)
