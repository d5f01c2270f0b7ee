"""The reference profile: a quintic from a state (position, velocity, acceleration) to rest.

Each channel follows p(t) = Σ cₖ tᵏ, k = 0…5, over [0, T], with p, ṗ, p̈ at t = 0 the
given state and at t = T the target at rest (ṗ = p̈ = 0); after T it holds the target.
From rest this is the minimum-jerk profile p0 + (pf − p0)·σ(t/T), σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵,
whose peak speed is 1.875·D/T and peak acceleration (10/√3)·D/T² ≈ 5.774·D/T².

Why a quintic and not a jerk-limited (seven-phase) profile: the quintic is C² from any
state with one free parameter T, so re-planning from the current reference state keeps
velocity and acceleration continuous by construction and the shortest T is a
one-dimensional search; its peak acceleration is 5.774·D/T² against bang-bang's 4·D/T²,
so where an acceleration bound binds it needs √(5.774/4) ≈ 1.20 × the time-optimal T*.
A jerk-limited profile would gain part of that 20 % but is not C² at its phase switches'
jerk steps and needs a multi-parameter search per re-plan.
"""
from __future__ import annotations

import numpy as np

#: peak of σ'(τ) and of |σ''(τ)| for the rest-to-rest minimum-jerk profile
PEAK_SPEED_FACTOR = 1.875
PEAK_ACCELERATION_FACTOR = 10.0 / np.sqrt(3.0)


class Quintic:
    """Quintic per channel from (p0, v0, a0) at t = 0 to (pf, 0, 0) at t = ``duration`` (s).

    Arrays of shape (n,) for n channels; :meth:`evaluate` takes times (s, any shape) and
    returns position, velocity, acceleration of shape (len(t), n).
    """

    def __init__(self, p0, v0, a0, pf, duration: float) -> None:
        p0, v0, a0, pf = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (p0, v0, a0, pf))
        self.start, self.target, self.duration = p0, pf, float(duration)
        T = max(self.duration, 1e-9)
        h = pf - p0
        self.coefficients = np.stack([
            p0, v0, 0.5 * a0,
            (20.0 * h - 12.0 * v0 * T - 3.0 * a0 * T * T) / (2.0 * T ** 3),
            (-30.0 * h + 16.0 * v0 * T + 3.0 * a0 * T * T) / (2.0 * T ** 4),
            (12.0 * h - 6.0 * v0 * T - a0 * T * T) / (2.0 * T ** 5),
        ])  # (6, n)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) at times ``t`` (s), each (m, n); t clamped to
        [0, duration] for the position and zero rate beyond the end."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        moving = t < self.duration
        tc = np.clip(t, 0.0, self.duration)[:, None]
        c = self.coefficients
        p = c[0] + tc * (c[1] + tc * (c[2] + tc * (c[3] + tc * (c[4] + tc * c[5]))))
        v = c[1] + tc * (2 * c[2] + tc * (3 * c[3] + tc * (4 * c[4] + tc * 5 * c[5])))
        a = 2 * c[2] + tc * (6 * c[3] + tc * (12 * c[4] + tc * 20 * c[5]))
        v = v * moving[:, None]
        a = a * moving[:, None]
        return p, v, a

    def jerk(self, t) -> np.ndarray:
        """Third derivative at ``t`` (s), (m, n); 0 beyond the end."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tc = np.clip(t, 0.0, self.duration)[:, None]
        c = self.coefficients
        return (6 * c[3] + tc * (24 * c[4] + tc * 60 * c[5])) * (t < self.duration)[:, None]
