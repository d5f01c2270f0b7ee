"""One leg's bounds for the stance verdicts' necessary conditions (``stance_mode_feasibility``).

With the sole flat, the ankle-to-hip vector in the sole's frame is (f, t·sin a, t·cos a),
(f, t) = s(k)·(−sin ω, cos ω), ω = γ(k) + a_p (s the hip–ankle distance, eq. 13; γ the
tibia's angle to the hip–ankle line). :class:`LegBounds` holds a leg's ranges of t and of
the hip offset, and :func:`pitch_table` whether any knee fits a total sole pitch Φ and the
ranges of f and t it leaves. Every bound is widened by :data:`SLACK`, so that rounding never
refuses a posture.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

GRID = 4001  #: knee samples for t_min
PHI_STEP = 2.0 * math.pi / 1024  #: rad: the pitch table's grid of total pitch
SLACK = 1e-6  #: m (rad) every bound is widened by: rounding, and the planted yaws' 1e-7 rad, never refuse a posture


def product_range(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    """{x·y : x ∈ a, y ∈ b} for intervals a, b (a bilinear function: the corners)."""
    c = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(c), max(c)


def products(a_lo: np.ndarray, a_hi: np.ndarray, b_lo: np.ndarray,
              b_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`product_range` elementwise on arrays of intervals."""
    c = (a_lo * b_lo, a_lo * b_hi, a_hi * b_lo, a_hi * b_hi)
    return (np.minimum(np.minimum(c[0], c[1]), np.minimum(c[2], c[3])),
            np.maximum(np.maximum(c[0], c[1]), np.maximum(c[2], c[3])))


class LegBounds:
    """What the conditions need of one leg: roll ranges, t's range, the hip offset's box."""

    def __init__(self, lower: Sequence[float], upper: Sequence[float], thigh: float, tibia: float) -> None:
        self.roll = (lower[0], upper[0])  #: hip roll range (rad)
        self.ankle_roll = (lower[4], upper[4])  #: ankle roll range (rad)
        self.target = (-math.sin(upper[4]), -math.sin(lower[4]))  #: n_y·cos r + n_z·sin r for a inside
        self.reach = thigh + tibia  #: s_max (m)
        # t = s(k)·cos(γ(k) + a_p) is least, for each knee k, at an end of the ankle-pitch
        # range (γ + a_p stays inside (−π, π) on NAO); the knee of the closed form is ≥ 0
        k = np.linspace(0.0, max(upper[2], 0.0), GRID)
        s = np.sqrt(thigh * thigh + tibia * tibia + 2.0 * thigh * tibia * np.cos(k))
        beta = np.arctan2(tibia * np.sin(k), thigh + tibia * np.cos(k))
        gamma = k - beta
        t = s * np.minimum(np.cos(gamma + lower[3]), np.cos(gamma + upper[3]))
        # between knee samples t moves by at most |dt/dk|·Δk ≤ (|s'| + s·|γ'|)·Δk ≤ 2·s_max·Δk
        t_min = float(t.min()) - 2.0 * self.reach * float(k[1] - k[0]) - SLACK
        t_range = (t_min, self.reach + SLACK)
        sin_a = (math.sin(lower[4]), math.sin(upper[4]))
        cos_a = (min(math.cos(lower[4]), math.cos(upper[4])),
                 1.0 if lower[4] <= 0.0 <= upper[4] else max(math.cos(lower[4]), math.cos(upper[4])))
        self.across = product_range(t_range, sin_a)  #: t·sin a: the hip's offset across the sole (m)
        self.up = product_range(t_range, cos_a)  #: t·cos a: the hip above the ankle (m)
        self.along = self.reach + SLACK  #: |f| (m)
        key = self._key = (tuple(lower), tuple(upper), thigh, tibia)
        if key not in _PITCH_TABLES:
            _PITCH_TABLES[key] = pitch_table(lower, upper, thigh, tibia)
        self.pitch = _PITCH_TABLES[key]  #: (admissible, t_lo, t_hi, f_lo, f_hi) over Φ

    def pitch_window(self, half: float) -> np.ndarray:
        """The pitch table with each entry the union over ±``half`` rad of Φ around it, as
        (N, 5) floats: admissible (1/0), t_lo, t_hi, f_lo, f_hi (kept per leg and width)."""
        width = int(math.ceil(half / PHI_STEP)) + 1
        key = (self._key, width)
        table = _PITCH_WINDOWS.get(key)
        if table is None:
            adm, t_lo, t_hi, f_lo, f_hi = self.pitch
            out = [adm.copy(), t_lo.copy(), t_hi.copy(), f_lo.copy(), f_hi.copy()]
            for shift in range(-width, width + 1):
                out[0] |= np.roll(adm, shift)
                out[1] = np.minimum(out[1], np.roll(t_lo, shift))
                out[2] = np.maximum(out[2], np.roll(t_hi, shift))
                out[3] = np.minimum(out[3], np.roll(f_lo, shift))
                out[4] = np.maximum(out[4], np.roll(f_hi, shift))
            out[0] = out[0].astype(float)
            table = _PITCH_WINDOWS[key] = np.stack(out, axis=1)
        return table


_PITCH_TABLES: dict[tuple, tuple[np.ndarray, ...]] = {}  #: per leg's limits and lengths (one per model)
_PITCH_WINDOWS: dict[tuple, np.ndarray] = {}


def pitch_table(lower: Sequence[float], upper: Sequence[float], thigh: float,
                 tibia: float) -> tuple[np.ndarray, ...]:
    """For the sole's total pitch Φ = b + k + a_p on a grid of N values over [−π, π) (the
    closed form's Φ is an atan2): whether hip pitch b, knee k and ankle pitch a_p fit inside
    their limits, and the ranges of the ankle-to-hip vector (f, t) in the leg's plane.

    With ω = γ(k) + a_p the hip–ankle line's angle to the sole's normal in that plane,
    (f, t) = s(k)·(−sin ω, cos ω) and Φ = ω + α, α = b + β(k) its angle below the hip, so
    for each k, ω ∈ [γ + a_p,lo, γ + a_p,hi] ∩ [Φ − β − b_hi, Φ − β − b_lo]. Each entry
    holds for every Φ within half a grid step and every k between knee samples: the ω
    interval is widened by that much (β and γ move at most as fast as k), and t, f by the
    most s can change (|s'| = l₁l₂·sin k / s)."""
    n, kn = int(round(2.0 * math.pi / PHI_STEP)), 129
    phi = -math.pi + PHI_STEP * np.arange(n)[:, None]  # (N, 1)
    k_hi = max(upper[2], 0.0)
    k = np.linspace(0.0, k_hi, kn)[None, :]
    dk = k_hi / (kn - 1)
    s = np.sqrt(thigh * thigh + tibia * tibia + 2.0 * thigh * tibia * np.cos(k))
    beta = np.arctan2(tibia * np.sin(k), thigh + tibia * np.cos(k))
    gamma = k - beta
    widen = 0.5 * PHI_STEP + 0.5 * dk + SLACK
    lo = np.maximum(gamma + lower[3], phi - beta - upper[1]) - widen
    hi = np.minimum(gamma + upper[3], phi - beta - lower[1]) + widen
    ok = lo <= hi
    hi = np.maximum(hi, lo)
    c_lo, c_hi = np.cos(lo), np.cos(hi)
    cos_max = np.where((lo <= 0.0) & (hi >= 0.0), 1.0, np.maximum(c_lo, c_hi))
    cos_min = np.where((lo <= -math.pi) | (hi >= math.pi), -1.0, np.minimum(c_lo, c_hi))
    s_lo, s_hi = np.sin(lo), np.sin(hi)
    sin_max = np.where((lo <= 0.5 * math.pi) & (hi >= 0.5 * math.pi), 1.0, np.maximum(s_lo, s_hi))
    sin_min = np.where((lo <= -0.5 * math.pi) & (hi >= -0.5 * math.pi), -1.0, np.minimum(s_lo, s_hi))
    ds = thigh * tibia / float(s.min()) * 0.5 * dk + SLACK
    big = np.inf
    # s·cos ω, s within ds of s(k) and |cos| ≤ 1: [s·cos_min − ds, s·cos_max + ds]
    t_lo = np.where(ok, s * cos_min - ds, big).min(axis=1)
    t_hi = np.where(ok, s * cos_max + ds, -big).max(axis=1)
    f_lo = np.where(ok, -s * sin_max - ds, big).min(axis=1)
    f_hi = np.where(ok, -s * sin_min + ds, -big).max(axis=1)
    return ok.any(axis=1), t_lo, t_hi, f_lo, f_hi
