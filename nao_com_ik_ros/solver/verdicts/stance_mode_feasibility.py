"""Impossible planted stances, proved from the geometry without iterating.

A planted stance (``stance_spec``: the torso's roll φ and pitch θ, both ankles in W, each
foot's yaw) has no posture when a *necessary* condition on every posture fails. Each one
below follows from the closed-form leg (``leg_kinematics``, eq. 9–14) and bounds that hold
between grid points (Lipschitz widths), so a stance refused here has no posture at all
and the projections of ``stance_modes`` are skipped; a stance that passes them all is left
to ``stance_verdict`` (a sampled witness posture, or the sampled check) and then to those
projections. Verdicts and postures are those of the projections wherever they find a posture.

**One leg over its flat sole.** With the sole flat, W's vertical seen in the pelvis frame P,
n = Rhyp(h)ᵀ·R₀ᵀ·e_z (R₀ = Ry(θ)·Rx(φ); the torso yaw ψ does not change it), fixes for each
hip roll r the ankle roll a = −asin(n_y·cos r + n_z·sin r) and the sole's total pitch
Φ = b + k + a_p = atan2(n_x, n_z·cos r − n_y·sin r) (eq. 9, 14). In the sole's frame F (W
turned by the foot's yaw) the ankle-to-hip vector is

    (f, t·sin a, t·cos a),   (f, t) = s(k)·(−sin ω, cos ω),   ω = γ(k) + a_p,

s the hip–ankle distance (eq. 13), γ the tibia's angle to the hip–ankle line: the three
pitch joints are parallel, so the hip lies in the plane through the ankle normal to the
ankle-pitch axis, tilted by a from the vertical. Given Φ, each knee leaves
ω ∈ [γ + a_p,lo, γ + a_p,hi] ∩ [Φ − β − b_hi, Φ − β − b_lo] (β = k − γ, b the hip pitch):
a table over Φ (``leg_bounds.pitch_table``) holds whether any knee fits and the ranges of f and t.

**Cells.** h (any value in its range, common to both legs) and each leg's hip roll are
cut into cells. Over a cell, n moves by at most |Δh| (a rotation about the joint's unit
axis) and n_y·cos r + n_z·sin r by at most |Δh| + |Δr|; with
|a| ≤ a_max there, Φ moves by at most tan a_max·|Δr| + |Δh|/cos a_max and a foot's yaw by
at most (1 + tan a_max)·|Δr| + (1 + 1/cos a_max)·|Δh| (the yaw is that of the foot's x axis
Mᵀ·Rx(r)·Ry(Φ)·e_x, a horizontal unit vector). Each bound below is widened by these half
widths at the cell's centre. A cell of a leg is kept when its ankle roll and its Φ can fit;
a pair of cells (one per leg, the same h cell) when

- the feet's yaws at ψ = 0 differ by the wanted yaw_L* − yaw_R* (ψ turns both alike);
  ψ is then yaw_L* less the left foot's yaw at ψ = 0;
- the hips, D = Rz(ψ)·R₀·(o_R − o_L) apart (o the hips in the torso frame), sit over the
  ankles: ankle_R − ankle_L − D = off_L − off_R, off each leg's (f, t·sin a, t·cos a) turned
  by its foot's yaw. Vertically t·cos a's intervals; across the ground a separating-axis
  test on the boxes of (f, t·sin a), whose Minkowski difference has their four edge normals.

No pair left: no posture. Before the cells, the same bound on the hips' offsets with the
whole ranges of a and t (:meth:`StanceGeometry._hips`) refuses far stances in a few µs.

These are necessary conditions only: f and t are bounded apart (not the curve they lie on)
and the cells are finite, so a stance passing them may still have no posture (the
projections then say so, as before).
"""
from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence

import numpy as np

from ..stances.stance_postures import StanceModel
from ..stances.support_polygon import convex_hull, signed_distance
from .leg_bounds import PHI_STEP, SLACK, LegBounds, products

_H_CELLS = 24  #: cells over the HipYawPitch range
_ROLL_CELLS = 12  #: cells over each hip roll range
_CHUNK = 256  #: cell pairs tested for the hips' places at once


_ROLLS = "no hip roll puts the ankle rolls inside their limits with flat soles under this torso roll and pitch"
_PITCHES = ("no hip roll leaves a total pitch of the sole that the hip pitch, knee and ankle pitch can make "
            "inside their limits")
_YAWS = "no HipYawPitch and hip rolls inside their limits hold the feet at their yaws"
_PLACES = "no posture of the legs inside their limits puts both hips, a hip separation apart, over the ankles"


class _Grid(NamedTuple):
    """The cells: h × r per leg."""

    h: np.ndarray  #: (H,) h cell centres
    dh: float  #: h cell width (rad)
    cos_r: np.ndarray  #: (2, 1, R) cos of each leg's hip-roll cell centres
    sin_r: np.ndarray
    spread: float  #: how far n_y·cos r + n_z·sin r moves over a cell
    target: np.ndarray  #: (2, 2, 1, 1) each leg's [lo, hi] of that, widened by ``spread``
    w_yaw: float  #: rad: how far a foot's yaw moves over a cell
    tables: np.ndarray  #: (2, N, 5) each leg's pitch table widened by how far Φ moves over a cell


def _corners(box: tuple[float, float, float, float], yaw: float) -> list[tuple[float, float]]:
    """The box [x0, x1] × [y0, y1] turned by ``yaw``: its four corners in W."""
    c, s = math.cos(yaw), math.sin(yaw)
    x0, x1, y0, y1 = box
    return [(c * x - s * y, s * x + c * y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]


class StanceGeometry:
    """The module doc's necessary conditions for one NAO model (built once per solver)."""

    def __init__(self, sm: StanceModel) -> None:
        self.sm = sm
        self.legs = tuple(LegBounds(leg.lower, leg.upper, leg.thigh, leg.tibia) for leg in sm.legs)
        o_l, o_r = sm.hip_origins
        self.separation = (o_r[0] - o_l[0], o_r[1] - o_l[1], o_r[2] - o_l[2])  #: o_R − o_L, torso frame (m)
        terms = []
        for a in sm.axes:
            n = np.array(a, dtype=float)
            e = np.outer(n, n)
            cross = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
            terms.append(np.stack([e, np.eye(3) - e, -cross]))
        self._hyp_terms = np.stack(terms)  #: (2, 3, 3, 3): per leg E, I − E, −[n]×
        self._roll_lo = np.array([leg.roll[0] for leg in self.legs])[:, None]
        self._roll_hi = np.array([leg.roll[1] for leg in self.legs])[:, None]
        self._target_lo = np.array([leg.target[0] for leg in self.legs])[:, None]
        self._target_hi = np.array([leg.target[1] for leg in self.legs])[:, None]
        self._ankle_roll = np.array([leg.ankle_roll for leg in self.legs]).T[:, :, None, None]  # (2 lo/hi, 2, 1, 1)
        self._phi_count = int(round(2.0 * math.pi / PHI_STEP))
        self._leg = np.arange(2)[:, None, None]
        lo, hi = sm.hyp_lower, sm.hyp_upper
        self._cell_grid = self._grid(lo + (hi - lo) / _H_CELLS * (np.arange(_H_CELLS) + 0.5), (hi - lo) / _H_CELLS,
                                     _ROLL_CELLS)

    def _grid(self, h: np.ndarray, dh: float, count: int) -> _Grid:
        """The cells and their Lipschitz widths (module doc)."""
        centres = np.stack([leg.roll[0] + (leg.roll[1] - leg.roll[0]) / count * (np.arange(count) + 0.5)
                            for leg in self.legs])
        dr = max((leg.roll[1] - leg.roll[0]) / count for leg in self.legs)
        spread = 0.5 * (dh + dr) + SLACK  # n moves by ≤ |Δh|, (cos r, sin r) by ≤ |Δr|
        target = np.stack([self._target_lo - spread, self._target_hi + spread])[:, :, :, None]
        t = min(0.999, max(abs(v) for leg in self.legs for v in leg.target) + 2.0 * spread)  # |sin a| in a cell
        tan_a, sec_a = t / math.sqrt(1.0 - t * t), 1.0 / math.sqrt(1.0 - t * t)
        w_phi = tan_a * 0.5 * dr + sec_a * 0.5 * dh + SLACK
        w_yaw = (1.0 + tan_a) * 0.5 * dr + (1.0 + sec_a) * 0.5 * dh + SLACK
        tables = np.stack([leg.pitch_window(w_phi) for leg in self.legs])
        return _Grid(h, dh, np.cos(centres)[:, None, :], np.sin(centres)[:, None, :], spread, target, w_yaw, tables)

    # ------------------------------------------------------------------ the verdict

    def impossible(self, roll: float, pitch: float, ankles: tuple[Sequence[float], Sequence[float]],
                   yaw_targets: tuple[float, float]) -> Optional[str]:
        """Why the stance has no posture (a sentence), or None when these conditions allow one.

        ``ankles``: (left, right) in W (m); ``yaw_targets``: the feet's yaws (rad)."""
        why = self._hips(roll, pitch, ankles, yaw_targets)
        if why is not None:
            return why
        if roll == 0.0 and pitch == 0.0 and yaw_targets[0] == yaw_targets[1]:
            return None  # upright, parallel feet: the paper's posture (ψ at their yaw, h = 0) if any
        return self._cells(roll, pitch, ankles, yaw_targets)

    def _frames(self, roll: float, pitch: float, h: np.ndarray) -> np.ndarray:
        """M = Rhyp(h)ᵀ·R₀ᵀ per leg (W→P at ψ = 0, R₀ = Ry(θ)·Rx(φ)): (2, 3, 3, H). Rhyp(h)ᵀ =
        E + cos h·(I − E) − sin h·[n]× (Rodrigues by −h about the joint's axis n, E = n·nᵀ),
        so M is three fixed matrices per leg combined by (1, cos h, sin h)."""
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        r0t = np.array([[cp, 0.0, -sp], [sp * sr, cr, cp * sr], [sp * cr, -sr, cp * cr]])  # R₀ᵀ
        t = np.matmul(self._hyp_terms, r0t)[..., None]  # (2, 3, 3, 3, 1): per leg E·R₀ᵀ, (I − E)·R₀ᵀ, −[n]×·R₀ᵀ
        return t[:, 0] + t[:, 1] * np.cos(h) + t[:, 2] * np.sin(h)

    def _roll_fit(self, n1: np.ndarray, n2: np.ndarray, margin: float) -> np.ndarray:
        """Whether some hip roll in range puts n₁·cos r + n₂·sin r inside the ankle-roll target,
        widened by ``margin``: (2, H) for rows (left, right) of n₁, n₂."""
        # A·cos(r − r0) over [r_lo, r_hi]: the ends and, where inside, the peak (r = r0) and
        # the trough (r = r0 + π)
        lo, hi = self._roll_lo, self._roll_hi
        end_lo = n1 * np.cos(lo) + n2 * np.sin(lo)
        end_hi = n1 * np.cos(hi) + n2 * np.sin(hi)
        amp = np.hypot(n1, n2)
        r0 = np.arctan2(n2, n1)
        span = hi - lo
        top = np.where(np.mod(r0 - lo, 2.0 * np.pi) <= span, amp, np.maximum(end_lo, end_hi))
        bottom = np.where(np.mod(r0 + np.pi - lo, 2.0 * np.pi) <= span, -amp, np.minimum(end_lo, end_hi))
        return (top >= self._target_lo - margin) & (bottom <= self._target_hi + margin)

    # ------------------------------------------------------------------ cells of (h, r_L, r_R)

    def _cells(self, roll: float, pitch: float, ankles: tuple[Sequence[float], Sequence[float]],
               yaw_targets: tuple[float, float]) -> Optional[str]:
        """The cell test of the module doc: for every cell of h and pair of hip-roll cells of
        the two legs, whether the rolls, the pitches, the feet's yaws and the hips' places
        can all hold at once."""
        grid = self._cell_grid
        m = self._frames(roll, pitch, grid.h)  # (2, 3, 3, H)
        # coarse first, exactly in r: the h cells where each leg's rolls fit at all
        fits = self._roll_fit(m[:, 1, 2], m[:, 2, 2], 0.5 * grid.dh + SLACK)
        both = fits[0] & fits[1]
        if not both.any():
            return _ROLLS
        m = m[:, :, :, both]
        m = m[..., None]  # (2, 3, 3, Hk, 1)
        cos_r, sin_r = grid.cos_r, grid.sin_r
        n0, n1, n2 = m[:, 0, 2], m[:, 1, 2], m[:, 2, 2]
        ny = n1 * cos_r + n2 * sin_r  # (2, Hk, R): −sin(ankle roll)
        nz = n2 * cos_r - n1 * sin_r
        ok = (ny >= grid.target[0]) & (ny <= grid.target[1])
        if not (ok[0].any() and ok[1].any()):
            return _ROLLS
        inverse = 1.0 / np.maximum(np.sqrt(n0 * n0 + nz * nz), 1e-12)  # 1/cos a
        cp, sp = nz * inverse, n0 * inverse  # the sole's total pitch Φ = atan2(n₀, n_z)
        v1, v2 = sin_r * sp, -cos_r * sp  # Rx(r)·Ry(Φ)·e_x = (cos Φ, v1, v2)
        # Mᵀ·v: the foot's x axis in W at ψ = 0, a horizontal unit vector (cos yaw₀, sin yaw₀)
        x0 = m[:, 0, 0] * cp + m[:, 1, 0] * v1 + m[:, 2, 0] * v2
        x1 = m[:, 0, 1] * cp + m[:, 1, 1] * v1 + m[:, 2, 1] * v2
        index = np.rint((np.arctan2(n0, nz) + math.pi) * (1.0 / PHI_STEP)).astype(np.intp) % self._phi_count
        table = grid.tables[self._leg, index]  # (2, Hk, R, 5)
        ok &= table[..., 0] > 0.0
        if not (ok[0].any() and ok[1].any()):
            return _PITCHES
        t_lo, t_hi, f_lo, f_hi = table[..., 1], table[..., 2], table[..., 3], table[..., 4]
        # the ankle roll a = −asin(ny) over the cell, inside its limits
        spread = grid.spread
        a_lo = np.maximum(-np.arcsin(np.minimum(ny + spread, 1.0)), self._ankle_roll[0])
        a_hi = np.maximum(np.minimum(-np.arcsin(np.maximum(ny - spread, -1.0)), self._ankle_roll[1]), a_lo)
        cos_lo, cos_hi = np.cos(a_lo), np.cos(a_hi)
        lat = products(t_lo, t_hi, np.sin(a_lo), np.sin(a_hi))  # t·sin a: across the sole
        up = products(t_lo, t_hi, np.minimum(cos_lo, cos_hi),
                       np.where((a_lo <= 0.0) & (a_hi >= 0.0), 1.0, np.maximum(cos_lo, cos_hi)))  # t·cos a: above
        (lx, ly, lz), (rx, ry, rz) = ankles
        cr, sr, cpt, spt = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        o = self.separation
        d0 = (cpt * o[0] + spt * sr * o[1] + spt * cr * o[2], cr * o[1] - sr * o[2],
              -spt * o[0] + cpt * sr * o[1] + cpt * cr * o[2])  # R₀·o: the hips' offset at ψ = 0
        pair = ok[0][:, :, None] & ok[1][:, None, :]  # leg L's cells along axis 1, leg R's along axis 2
        qz = (rz - lz) - d0[2]  # = up_L − up_R
        pair &= (qz >= up[0][0][:, :, None] - up[1][1][:, None, :] - SLACK)
        pair &= (qz <= up[1][0][:, :, None] - up[0][1][:, None, :] + SLACK)
        w_yaw = grid.w_yaw
        wanted = yaw_targets[0] - yaw_targets[1]
        cw, sw = math.cos(wanted), math.sin(wanted)
        # cos(yaw₀_L − wanted − yaw₀_R) ≥ cos(2·w_yaw): the feet's yaws can differ as wanted
        agree = ((cw * x0[0] + sw * x1[0])[:, :, None] * x0[1][:, None, :]
                 + (cw * x1[0] - sw * x0[0])[:, :, None] * x1[1][:, None, :])
        pair &= agree >= math.cos(min(2.0 * w_yaw, 0.5 * math.pi))
        if not pair.any():
            return _YAWS
        hk, rl, rr = np.nonzero(pair)
        for start in range(0, len(hk), _CHUNK):  # a stance with a posture usually shows it in the first
            chunk = slice(start, start + _CHUNK)
            if self._places(hk[chunk], rl[chunk], rr[chunk], x0, x1, f_lo, f_hi, lat, d0, ankles, yaw_targets,
                            w_yaw):
                return None
        return _PLACES

    def _places(self, hk: np.ndarray, rl: np.ndarray, rr: np.ndarray, x0: np.ndarray, x1: np.ndarray,
                f_lo: np.ndarray, f_hi: np.ndarray, lat: tuple[np.ndarray, np.ndarray], d0: tuple[float, float, float],
                ankles: tuple[Sequence[float], Sequence[float]], yaw_targets: tuple[float, float],
                w_yaw: float) -> bool:
        """Whether, for some of the cell pairs (h cell ``hk``, roll cells ``rl``, ``rr``), the
        ankles' horizontal offset less the hips' lies in the difference of the two legs' boxes
        of (f, t·sin a) turned by the feet's yaws (a separating-axis test on their 4 normals)."""
        (lx, ly, _), (rx, ry, _) = ankles
        c0, s0 = x0[0][hk, rl], x1[0][hk, rl]
        # ψ = yaw_L* − yaw₀_L (to w_yaw); the feet exactly at their yaws
        yl, yr = yaw_targets
        cpsi, spsi = math.cos(yl) * c0 + math.sin(yl) * s0, math.sin(yl) * c0 - math.cos(yl) * s0
        ex = np.array([math.cos(yl), math.cos(yr)])[:, None]
        ey = np.array([math.sin(yl), math.sin(yr)])[:, None]
        slack = math.hypot(d0[0], d0[1]) * w_yaw + SLACK  # D_h turns with ψ
        qx = (rx - lx) - (cpsi * d0[0] - spsi * d0[1])  # = off_L − off_R across the ground
        qy = (ry - ly) - (spsi * d0[0] + cpsi * d0[1])
        # separating axes: the edges' normals of the two boxes (those of their Minkowski difference)
        ux = np.stack([ex[0], -ey[0], ex[1], -ey[1]])[:, None] * np.ones((1, 2, 1))  # (4, 2 legs, P or 1)
        uy = np.stack([ey[0], ex[0], ey[1], ex[1]])[:, None] * np.ones((1, 2, 1))
        g1 = ux * ex + uy * ey  # u·e₁ of each leg's sole
        g2 = uy * ex - ux * ey  # u·e₂
        index_l, index_r = (hk, rl), (hk, rr)
        f = np.stack([f_lo[0][index_l], f_lo[1][index_r]]), np.stack([f_hi[0][index_l], f_hi[1][index_r]])
        a = np.stack([lat[0][0][index_l], lat[0][1][index_r]]), np.stack([lat[1][0][index_l], lat[1][1][index_r]])
        p, q_ = g1 * f[0], g1 * f[1]
        r, s = g2 * a[0], g2 * a[1]
        low = np.minimum(p, q_) + np.minimum(r, s)  # (4, 2, P): each box's extent along u
        high = np.maximum(p, q_) + np.maximum(r, s)
        along = ux[:, 0] * qx + uy[:, 0] * qy  # (4, P)
        fits = (along >= low[:, 0] - high[:, 1] - slack) & (along <= high[:, 0] - low[:, 1] + slack)
        return bool(fits.all(axis=0).any())


    # ------------------------------------------------------------------ where the hips can be

    def _hips(self, roll: float, pitch: float, ankles: tuple[Sequence[float], Sequence[float]],
              yaw_targets: tuple[float, float]) -> Optional[str]:
        """The hips over their ankles with the whole ranges of a and t (module doc, last
        paragraph but one): the feet at their yaws, ψ free."""
        left, right = self.legs
        (lx, ly, lz), (rx, ry, rz) = ankles
        o = self.separation
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        d_z = -sp * o[0] + cp * sr * o[1] + cp * cr * o[2]
        e = (rz - lz) - d_z  # = up_L − up_R
        if not (left.up[0] - right.up[1] - SLACK <= e <= left.up[1] - right.up[0] + SLACK):
            return (f"the ankles' heights differ by {rz - lz:.4f} m, more than flat soles let the hips, "
                    f"{abs(d_z):.4f} m apart in height under this torso roll and pitch, make up")
        qx, qy = rx - lx, ry - ly
        poly = convex_hull([(a[0] - b[0], a[1] - b[1])
                            for a in _corners((-left.along, left.along, *left.across), yaw_targets[0])
                            for b in _corners((-right.along, right.along, *right.across), yaw_targets[1])])
        ring = math.sqrt(max(0.0, sum(v * v for v in o) - d_z * d_z))
        gap = max(0.0, -signed_distance((qx, qy), poly)) - ring
        if gap > SLACK:
            return (f"the ankles are {math.hypot(qx, qy):.4f} m apart across the ground, {gap:.4f} m more "
                    f"than flat soles at these yaws let the legs lean (ankle roll limits)")
        return None
