"""A posture of a stance found by sampling the legs' joint spaces: a fast proof that the
stance is possible.

``stance_mode_feasibility`` proves planted stances impossible; this module proves them
possible, for any two ankles in W (step stances, single support with the swing foot
lifted): free feet (``free``, the paper's mode's closer look beside its own samples,
``stance_feasibility``) and planted feet, where the torso yaw ψ and ``HipYawPitch`` h are
unknowns too (``planted``).

**One leg's samples.** With the sole flat, W's vertical n seen in the pelvis frame P fixes,
for each hip roll r, the ankle roll a = −asin(n_y·cos r + n_z·sin r) and the sole's total
pitch Φ = atan2(n_x, n_z·cos r − n_y·sin r) (eq. 9, 14). For each knee k (hip–ankle
distance s(k), thigh–line angle β(k), eq. 13) the ankle pitch Φ − b − k is inside its
limits for hip pitch b in an interval; a fraction of that interval picks b. The ankle
seen from the hip in P is then

    v = (−s·sin(b + β), s·cos(b + β)·sin r, −s·cos(b + β)·cos r)   (m),

and the torso origin p = Mᵀ·(q − v), M = W→P, q the ankle in P with the torso at W's
origin (``leg_kinematics.leg_frame``). The other leg's closed form at p gives its five
angles; a sample inside all ten limits is a posture.

**Planted feet.** Each foot's yaw is ψ + yaw₀(h, r) (the yaw at ψ = 0 of the foot's x axis
M₀ᵀ·Rx(r)·Ry(Φ)·e_x, M₀ = Rhyp(h)ᵀ·R₀ᵀ, R₀ = Ry(θ)·Rx(φ)). On a grid of h, the sampled
leg's yaw fixes ψ = yaw* − yaw₀; in the frame W turned by −ψ, M = M₀ and the other ankle is
Rz(−ψ)·(ankle_o − ankle_s) from the sampled one, so the other leg's ankle from its hip is

    v_o = M₀,o·(Rz(−ψ)·(ankle_o − ankle_s) + M₀,sᵀ·(v_s + hip_s)) − hip_o.

Its yaw error e(h) = ψ + yaw₀,o − yaw*_o is 0 between two h samples where it changes
sign: h there by the secant, then a second secant step, and the sample is kept when
both legs are inside their limits with e small. Every witness is checked by the caller's
exact evaluation (``planted_surface.PostureSurface.at`` completes (ψ, h) to the 1e-7 rad
of the planted yaws), so a witness is a posture, never a guess.

**Zooming in** (:meth:`PostureSampler.refine`): around the few least violating samples, a
3ᵈ pattern (d = 3 joint parameters r, k, fraction; 4 with planted h) at a third of the
grid's spacing, then around the best of those at a ninth, and so on: branch-and-bound's
refinement of the cells that survive, without the bound. A sample that fits with margin
(planted: violation + 3·|yaw error| ≤ −1e-4 rad, the completion moving each joint by about
that) goes to the exact check; the least violation seen is the sampler's :attr:`miss`.

The miss of a sample is the other leg's largest limit violation there (rad), a leg out of
reach counting its excess over a 0.1 m lever; planted, at least the other foot's yaw error.
Sampling can miss a posture (a thin sliver of the feasible set); a miss proves nothing.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

from ...kinematics.rotations import rpy_to_matrix
from .stance_feasibility import limit_excess
from ..stances.stance_postures import StanceModel

_ROLLS, _KNEES, _FRACTIONS = 9, 7, 5  #: samples per leg (free feet): hip roll, knee, hip-pitch fraction
_P_ROLLS, _P_KNEES, _P_FRACTIONS, _P_HYPS = 7, 5, 4, 10  #: planted: the same, and h samples
_INSET = 1e-6  #: rad kept inside each bound by the samples
_REACH_LEVER = 0.1  #: m: a leg out of reach by this much misses by 1 rad
_MARGIN = 1e-4  #: rad (m of reach) a sample keeps inside every limit: the exact check moves it a little
_CANDIDATES = 3  #: planted crossings handed to the exact check, least violated first
_REFINED = 3  #: samples :meth:`PostureSampler.refine` zooms in on
_SHRINK = 3.0  #: how much finer each level of :meth:`PostureSampler.refine` samples
REFINE_LEVELS = 3  #: levels of :meth:`PostureSampler.refine` a verdict zooms in by


class Candidate(NamedTuple):
    """A sampled posture: torso position p (m), torso yaw ψ and h (rad), worst slack (rad)."""

    p: tuple[float, float, float]
    psi: float
    hyp: float
    slack: float


class _Grid(NamedTuple):
    """Joint-space samples, last axis the samples ((2, N) each: both legs' grids)."""

    cos_r: np.ndarray
    sin_r: np.ndarray
    knee: np.ndarray
    s: np.ndarray
    beta: np.ndarray
    t: np.ndarray
    roll: np.ndarray


def _rows(legs: Sequence, r: np.ndarray, k: np.ndarray, t: np.ndarray) -> _Grid:
    """Samples at hip roll r, knee k and hip-pitch fraction t (C,) as a grid of (C, 1) rows."""
    l1, l2 = legs[0].thigh, legs[0].tibia
    s = np.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * np.cos(k))
    beta = np.arctan2(l2 * np.sin(k), l1 + l2 * np.cos(k))
    return _Grid(*(a[:, None] for a in (np.cos(r), np.sin(r), k, s, beta, t, r)))


def _grid(sm: StanceModel, rolls: int, knees: int, fractions: int) -> _Grid:
    rows = []
    for leg in sm.legs:
        lo, hi = leg.lower, leg.upper
        r = np.linspace(lo[0] + _INSET, hi[0] - _INSET, rolls)
        straight = max(lo[2], 0.0) + _INSET
        k = np.concatenate([[straight], np.linspace(straight + 0.05, hi[2] - _INSET, knees - 1)])
        t = np.linspace(0.02, 0.98, fractions)
        ri, ki, ti = (i.ravel() for i in np.indices((rolls, knees, fractions)))
        l1, l2 = leg.thigh, leg.tibia
        s = np.sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * np.cos(k))
        beta = np.arctan2(l2 * np.sin(k), l1 + l2 * np.cos(k))
        rows.append((np.cos(r)[ri], np.sin(r)[ri], k[ki], s[ki], beta[ki], t[ti], r[ri]))
    return _Grid(*(np.stack(column) for column in zip(*rows)))


def _steps(sm: StanceModel, rolls: int, knees: int, fractions: int) -> np.ndarray:
    """The grid's spacing per leg: (2, 3) hip roll, knee, fraction."""
    return np.array([[(leg.upper[0] - leg.lower[0]) / (rolls - 1), (leg.upper[2] - max(leg.lower[2], 0.0)) / (knees - 1),
                      0.96 / (fractions - 1)] for leg in sm.legs])


def _hyp_transpose(axis: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Rhyp(h)ᵀ = R(−h) about ``axis`` (Rodrigues, eq. 3) for each h: (H, 3, 3)."""
    e = np.outer(axis, axis)
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    c, s = np.cos(h)[:, None, None], np.sin(h)[:, None, None]
    return e + c * (np.eye(3) - e) - s * cross


class _Limits(NamedTuple):
    """Joint limits (5, …) broadcast against sample arrays: own leg's bounds, other leg's middle and half width."""

    lo: np.ndarray
    hi: np.ndarray
    mid: np.ndarray  #: the other leg's
    half: np.ndarray


class PostureSampler:
    """The module doc's samplers for one NAO model (built once per solver)."""

    def __init__(self, sm: StanceModel, free_grid: tuple[int, int, int] = (_ROLLS, _KNEES, _FRACTIONS),
                 planted_grid: tuple[int, int, int, int] = (_P_ROLLS, _P_KNEES, _P_FRACTIONS, _P_HYPS)) -> None:
        self.axes = np.array([leg.hip_yaw_pitch_axis for leg in sm.legs], dtype=float)  # (2, 3)
        self.origins = np.array([leg.hip_origin for leg in sm.legs], dtype=float)
        self.lengths = (sm.legs[0].thigh, sm.legs[0].tibia)  # NAO's legs: the same lengths
        lower, upper = np.array([leg.lower for leg in sm.legs]).T, np.array([leg.upper for leg in sm.legs]).T
        self._bounds = (lower, upper, 0.5 * (upper + lower)[:, ::-1], 0.5 * (upper - lower)[:, ::-1])  # (5, 2)
        self.hyp_range = (sm.hyp_lower, sm.hyp_upper)
        self._knee_range = np.array([[max(leg.lower[2], 0.0) + _INSET, leg.upper[2] - _INSET] for leg in sm.legs])
        self._roll_range = np.array([[leg.lower[0] + _INSET, leg.upper[0] - _INSET] for leg in sm.legs])
        self._free = _grid(sm, *free_grid)
        self._planted = _grid(sm, *planted_grid[:3])
        self._free_steps, self._planted_steps = _steps(sm, *free_grid), _steps(sm, *planted_grid[:3])
        self.legs = sm.legs
        self._state: Optional[tuple] = None  #: what :meth:`refine` needs of the last call
        self.refined = False  #: set by the caller: :attr:`miss` is after :meth:`refine`
        lo, hi = self.hyp_range
        self._hyps = np.linspace(lo + _INSET, hi - _INSET, planted_grid[3])
        self._hyp_t = np.stack([_hyp_transpose(a, self._hyps) for a in self.axes])  # (2, H, 3, 3)
        self._hips = np.einsum("lhij,lj->lhi", self._hyp_t, self.origins)  # (2, H, 3)
        self._free_limits = self._limits(np.arange(2), 1)
        self._planted_limits = self._limits(np.arange(2), 2)
        self.miss = math.inf  #: the last call's nearest miss (rad) when it found no posture
        self.keep_nearest = 0  #: how many of the least violating samples to keep in :attr:`nearest`
        self.nearest: list[Candidate] = []  #: those samples of the last call (slack: −their miss)

    def _limits(self, legs: np.ndarray, dims: int) -> _Limits:
        """The limits of sampled legs ``legs`` (…,) shaped (5, …, 1 × dims) for the arrays."""
        return _Limits(*(b[:, legs].reshape((5,) + legs.shape + (1,) * dims) for b in self._bounds))

    # ------------------------------------------------------------------ the legs

    def _samples(self, g: _Grid, n: np.ndarray, lim: _Limits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples ``g`` (broadcast against n's leading axes, samples last) for W's
        vertical n (…, 3) in each sampled leg's P: the ankle from the hip v (…, 3, N),
        whether inside the leg's own limits (…, N), and Φ (…, N)."""
        lo, hi = lim.lo, lim.hi
        n0, n1, n2 = n[..., 0, None], n[..., 1, None], n[..., 2, None]
        cos_r, sin_r, knee, s, beta, t, _ = g
        a = -np.arcsin(np.clip(cos_r * n1 + sin_r * n2, -1.0, 1.0))
        phi = np.arctan2(n0, cos_r * n2 - sin_r * n1)
        b_lo = np.maximum(lo[1] + _MARGIN, phi - knee - (hi[3] - _MARGIN))
        b_hi = np.minimum(hi[1] - _MARGIN, phi - knee - (lo[3] + _MARGIN))
        angle = b_lo + (b_hi - b_lo) * t + beta
        depth = s * np.cos(angle)
        keep = (a >= lo[4] + _MARGIN) & (a <= hi[4] - _MARGIN) & (b_hi >= b_lo) & (depth > 1e-6)
        v = np.stack([-s * np.sin(angle), depth * sin_r, -depth * cos_r], axis=-2)
        return v, keep, phi

    def _violation(self, v: np.ndarray, n: np.ndarray, lim: _Limits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closed form (``leg_kinematics.leg_angles``) of the other legs for their
        ankles seen from their hips v (…, 3, N), W's vertical n (…, 3) in their P: the
        largest limit violation (rad; the reach's excess over a 0.1 m lever) and the hip roll's cos and sin."""
        l1, l2 = self.lengths
        x, y, z = v[..., 0, :], v[..., 1, :], v[..., 2, :]
        s2 = x * x + y * y + z * z
        reach = np.sqrt(s2) - (l1 + l2)
        worst, cr, sr = limit_excess(x, y, z, s2, n[..., 0, None], n[..., 1, None], n[..., 2, None],
                                     lim.mid, lim.half, l1, l2)
        return np.maximum(worst, reach * (1.0 / _REACH_LEVER)), cr, sr

    # ------------------------------------------------------------------ free feet

    def free(self, roll: float, pitch: float, psi: float, hyp: float,
             ankles: tuple[Sequence[float], Sequence[float]]) -> Optional[Candidate]:
        """A sampled posture with the torso at (roll, pitch, ψ) and h fixed, or None (then
        :attr:`miss` is the nearest miss): each leg's samples, the other leg checked at the
        torso position they imply."""
        rt = rpy_to_matrix(roll, pitch, psi).T  # W→torso
        ht = np.stack([_hyp_transpose(a, np.array([hyp]))[0] for a in self.axes])  # (2, 3, 3)
        m = ht @ rt  # W→P per leg
        q = np.einsum("lij,lj->li", m, np.asarray(ankles, dtype=float)) - np.einsum("lij,lj->li", ht, self.origins)
        lim = self._free_limits
        v, keep, _ = self._samples(self._free, m[:, :, 2], lim)  # (2, 3, N)
        p = np.matmul(m.swapaxes(-1, -2), q[:, :, None] - v)  # (2, 3, N)
        mo, qo = m[::-1], q[::-1]
        worst, _, _ = self._violation(qo[:, :, None] - np.matmul(mo, p), mo[:, :, 2], lim)
        worst = np.where(keep, worst, np.inf)
        leg, sample = divmod(int(np.argmin(worst)), worst.shape[1])
        self.miss = float(worst[leg, sample])
        best = np.unravel_index(np.argsort(worst, axis=None)[:_REFINED], worst.shape)
        g = self._free
        self._state = ("free", (m, q, psi, hyp), best[0], g.roll[best], g.knee[best], g.t[best], None,
                       self._free_steps[best[0]], None)
        if self.keep_nearest:
            flat = np.argsort(worst, axis=None)[:self.keep_nearest]
            self.nearest = [Candidate(tuple(p[i // worst.shape[1], :, i % worst.shape[1]].tolist()), psi, hyp,
                                      -float(worst.flat[i])) for i in flat.tolist() if np.isfinite(worst.flat[i])]
        if self.miss <= -_MARGIN:
            return Candidate(tuple(p[leg, :, sample].tolist()), psi, hyp, -self.miss)
        return None

    # ------------------------------------------------------------------ planted feet

    def planted(self, roll: float, pitch: float, ankles: tuple[Sequence[float], Sequence[float]],
                yaw_targets: tuple[float, float]) -> list[Candidate]:
        """Sampled planted postures to check (torso yaw ψ and h solved), or none (module doc; then
        :attr:`miss` is the nearest miss, the larger of a limit violation and a yaw error)."""
        rt = rpy_to_matrix(roll, pitch, 0.0).T  # W→torso at ψ = 0
        a = np.asarray(ankles, dtype=float)  # (2, 3)
        targets = np.array(yaw_targets, dtype=float)
        g = _Grid(*(column[:, None, :] for column in self._planted))  # (2, 1, N)
        m = self._hyp_t @ rt  # (2, H, 3, 3): M₀ per sampled leg and h
        lim = self._planted_limits
        v, keep, phi = self._samples(g, m[..., 2], lim)  # (2, H, 3, N)
        e, worst, psi, p = self._evaluate(m, self._hips, m[::-1], self._hips[::-1], v, phi, g, a, a[::-1],
                                          targets[:, None, None], targets[::-1, None, None], lim)
        score = np.where(keep, np.maximum(worst, np.abs(e)), np.inf)
        self.miss = float(score.min())
        best = np.unravel_index(np.argsort(score, axis=None)[:_REFINED], score.shape)
        pg = self._planted
        self._state = ("planted", (rt, a, targets), best[0], pg.roll[best[0], best[2]], pg.knee[best[0], best[2]],
                       pg.t[best[0], best[2]], self._hyps[best[1]], self._planted_steps[best[0]],
                       (self._hyps[1] - self._hyps[0]))
        if self.keep_nearest:
            flat = np.unravel_index(np.argsort(score, axis=None)[:self.keep_nearest], score.shape)
            self.nearest = [Candidate(tuple(p[i, j, :, k].tolist()), float(psi[i, j, k]), float(self._hyps[j]),
                                      -float(score[i, j, k])) for i, j, k in zip(*(f.tolist() for f in flat))
                            if np.isfinite(score[i, j, k])]
        # sign changes of the other foot's yaw error between neighbouring h samples (not a wrap)
        e0, e1 = e[:, :-1], e[:, 1:]
        cross = (keep[:, :-1] & keep[:, 1:] & (np.sign(e0) != np.sign(e1)) & (np.abs(e0 - e1) < 1.0)
                 & (np.minimum(worst[:, :-1], worst[:, 1:]) < 0.1))
        leg, row, sample = np.nonzero(cross)
        if len(leg) == 0:
            return []
        # the crossings whose worse end is least violated first; each one's h, ψ and torso
        # position by linear interpolation between its two h samples
        ea, eb = e0[leg, row, sample], e1[leg, row, sample]
        u = ea / (ea - eb)
        ends = worst[leg, row, sample] * (1.0 - u) + worst[leg, row + 1, sample] * u
        order = np.argsort(ends)[:_CANDIDATES]
        leg, row, sample, ends, u = leg[order], row[order], sample[order], ends[order], u[order, None]
        hs = self._hyps[row] + (self._hyps[row + 1] - self._hyps[row]) * u[:, 0]
        ps = p[leg, row, :, sample] * (1.0 - u) + p[leg, row + 1, :, sample] * u
        dpsi = np.mod(psi[leg, row + 1, sample] - psi[leg, row, sample] + math.pi, 2.0 * math.pi) - math.pi
        psis = psi[leg, row, sample] + dpsi * u[:, 0]
        return [Candidate(tuple(ps[i].tolist()), float(psis[i]), float(hs[i]), float(-ends[i]))
                for i in range(len(hs))]

    # ------------------------------------------------------------------ zooming in

    def refine(self, levels: int) -> list[Candidate]:
        """Finer samples around the last call's least violating ones (adaptive refinement:
        each level a 3ᵈ pattern, d = 3 joint parameters, 4 with planted h, its spacing the
        last one's over :data:`_SHRINK`, around the best few so far). Returns postures to
        check (the best sample once it fits with margin) and leaves :attr:`miss` at the
        least violation seen (rad; planted: the larger of it and the yaw error)."""
        if self._state is None:
            return []
        mode, frame, legs, r, k, t, h, steps, dh = self._state
        planted = mode == "planted"
        d = 4 if planted else 3
        pattern = np.array(np.meshgrid(*([(-1.0, 0.0, 1.0)] * d), indexing="ij")).reshape(d, -1).T  # (3ᵈ, d)
        spacing = np.concatenate([steps, np.full((len(legs), 1), dh)], axis=1) if planted else steps.copy()
        centre = np.stack([r, k, t] + ([h] if planted else []), axis=1)  # (K, d)
        lo_h, hi_h = self.hyp_range
        grid_nearest = list(self.nearest)
        for _ in range(levels):
            spacing = spacing / _SHRINK
            points = (centre[:, None, :] + pattern[None] * spacing[:, None, :]).reshape(-1, d)
            leg = np.repeat(legs, len(pattern))
            points[:, 0] = np.clip(points[:, 0], self._roll_range[leg, 0], self._roll_range[leg, 1])
            points[:, 1] = np.clip(points[:, 1], self._knee_range[leg, 0], self._knee_range[leg, 1])
            points[:, 2] = np.clip(points[:, 2], 0.0, 1.0)
            if planted:
                points[:, 3] = np.clip(points[:, 3], lo_h + _INSET, hi_h - _INSET)
            score, fit, p, psi, hyp = self._points(mode, frame, leg, points)
            order = np.argsort(score)[:len(legs)]
            self.miss = min(self.miss, float(score[order[0]]))
            good = np.flatnonzero(fit <= -_MARGIN)
            if len(good):
                best = good[np.argsort(fit[good])[:_CANDIDATES]]
                return [Candidate(tuple(p[i].tolist()), float(psi[i]), float(hyp[i]), float(-fit[i])) for i in best]
            centre, legs = points[order], leg[order]
            spacing = np.repeat(spacing, len(pattern), axis=0)[order]
            # the least violating so far: better starts for projections than the grid's
            self.nearest = [Candidate(tuple(p[i].tolist()), float(psi[i]), float(hyp[i]), -float(score[i]))
                            for i in order.tolist() if np.isfinite(score[i])] + grid_nearest
        return []

    def _points(self, mode: str, frame: tuple, leg: np.ndarray, points: np.ndarray):
        """Samples at (hip roll, knee, fraction[, h]) points (C, d) of legs ``leg`` (C,): the
        score (the miss of each), a fit (≤ −margin: worth the exact check), p (C, 3), ψ, h."""
        g = _rows(self.legs, points[:, 0], points[:, 1], points[:, 2])
        lim = self._limits(leg, 1)
        if mode == "free":
            m, q, psi, hyp = frame
            m_s, q_s, m_o, q_o = m[leg], q[leg], m[1 - leg], q[1 - leg]
            v, keep, _ = self._samples(g, m_s[:, :, 2], lim)  # (C, 3, 1)
            p = np.matmul(m_s.swapaxes(-1, -2), q_s[:, :, None] - v)
            worst, _, _ = self._violation(q_o[:, :, None] - np.matmul(m_o, p), m_o[:, :, 2], lim)
            score = np.where(keep, worst, np.inf)[:, 0]
            return score, score, p[:, :, 0], np.full(len(leg), psi), np.full(len(leg), hyp)
        rt, a, targets = frame
        h = points[:, 3]
        ht = np.stack([_hyp_transpose(axis, h) for axis in self.axes])  # (2, C, 3, 3)
        hips = np.einsum("lcij,lj->lci", ht, self.origins)
        m = ht @ rt
        c = np.arange(len(h))
        own_m, own_hip, other_m, other_hip = m[leg, c], hips[leg, c], m[1 - leg, c], hips[1 - leg, c]
        v, keep, phi = self._samples(g, own_m[:, :, 2], lim)  # (C, 3, 1)
        e, worst, psi, p = self._evaluate(own_m, own_hip, other_m, other_hip, v, phi, g, a[leg], a[1 - leg],
                                          targets[leg][:, None], targets[1 - leg][:, None], lim)
        e, worst = e[:, 0], worst[:, 0]
        # the exact check moves (ψ, h) by about the yaw error, each joint by up to ~3 times that
        score = np.where(keep[:, 0], np.maximum(worst, np.abs(e)), np.inf)
        fit = np.where(keep[:, 0], worst + 3.0 * np.abs(e), np.inf)
        return score, fit, p[:, :, 0], psi[:, 0], h

    def _evaluate(self, m_s: np.ndarray, hip_s: np.ndarray, m_o: np.ndarray, hip_o: np.ndarray, v: np.ndarray,
                  phi: np.ndarray, g: _Grid, ankle_s: np.ndarray, ankle_o: np.ndarray, target_s: np.ndarray,
                  target_o: np.ndarray, lim: _Limits):
        """Samples v (…, 3, N) of the sampled legs with M₀ m_s, hips hip_s (…, 3, 3), (…, 3),
        the other legs' m_o, hip_o; ankles (…, 3) in W broadcast likewise: the other foot's
        yaw error (…, N), its limit violation, ψ and the torso position (…, 3, N) in W."""
        psi = target_s - _yaw0(m_s, g.cos_r, g.sin_r, phi)  # (…, N)
        c, s = np.cos(psi), np.sin(psi)
        ankle_s = ankle_s.reshape(ankle_s.shape[:-1] + (1,) * (psi.ndim - ankle_s.ndim + 1) + (3,))
        ankle_o = ankle_o.reshape(ankle_o.shape[:-1] + (1,) * (psi.ndim - ankle_o.ndim + 1) + (3,))
        d = ankle_o - ankle_s
        dx, dy = c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]  # Rz(−ψ)·Δ
        # the sampled hip in the turned frame, from the sampled ankle: M₀ᵀ·(v + hip)
        w = np.matmul(np.swapaxes(m_s, -1, -2), v + hip_s[..., None])  # (…, 3, N)
        g_o = np.stack([dx + w[..., 0, :], dy + w[..., 1, :], d[..., 2] + w[..., 2, :]], axis=-2)
        v_o = np.matmul(m_o, g_o) - hip_o[..., None]
        n_o = m_o[..., 2]
        worst, cr, sr = self._violation(v_o, n_o, lim)
        phi_o = np.arctan2(n_o[..., 0, None], cr * n_o[..., 2, None] - sr * n_o[..., 1, None])
        e = np.mod(psi + _yaw0(m_o, cr, sr, phi_o) - target_o + math.pi, 2.0 * math.pi) - math.pi
        # p = Rz(ψ)·(Rz(−ψ)·ankle_s − w)
        ax, ay = c * ankle_s[..., 0] + s * ankle_s[..., 1], -s * ankle_s[..., 0] + c * ankle_s[..., 1]
        px, py, pz = ax - w[..., 0, :], ay - w[..., 1, :], ankle_s[..., 2] - w[..., 2, :]
        p = np.stack([c * px - s * py, s * px + c * py, pz], axis=-2)
        return e, worst, psi, p


def _yaw0(m: np.ndarray, cos_r: np.ndarray, sin_r: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The foot's yaw at ψ = 0: its x axis M₀ᵀ·Rx(r)·Ry(Φ)·e_x = M₀ᵀ·(cos Φ, sin r·sin Φ,
    −cos r·sin Φ) in W, a horizontal vector for a flat sole (``stance_postures.foot_yaw``)."""
    cp, sp = np.cos(phi), np.sin(phi)
    v1, v2 = sin_r * sp, -cos_r * sp
    x0 = m[..., 0, 0, None] * cp + m[..., 1, 0, None] * v1 + m[..., 2, 0, None] * v2
    x1 = m[..., 0, 1, None] * cp + m[..., 1, 1, None] * v1 + m[..., 2, 1, None] * v2
    return np.arctan2(x1, x0)
