"""One COM motion in a fixed stance: COM and torso orientation on one quintic clock.

The COM follows a :class:`~.quintic.Quintic` from the start state to the target at rest;
the torso R(t) = R₀·exp(θ(t)) with θ a quintic from the start's rotation rates to
log(R₀ᵀ·R₁) (a slerp on the same clock when starting at rest). The ZMP is the cart-table
model's, the COM height taken above the floor (W's z = 0 is the ankle height above it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..solver.stance_spec import StanceSpec
from .cart_table import zmp
from .orientation import exp_map, log_map, matrix_to_rpy
from .quintic import Quintic
from .state import ReferenceState


@dataclass
class SegmentSamples:
    """A segment sampled at ``times`` (s, segment clock): arrays with one row per time."""

    times: np.ndarray
    com: np.ndarray  #: (n, 3) m in W
    velocity: np.ndarray  #: (n, 3) m/s
    acceleration: np.ndarray  #: (n, 3) m/s²
    zmp: np.ndarray  #: (n, 2) m in W's ground plane
    torso_rpy: np.ndarray  #: (n, 3) rad
    other_ankle: np.ndarray  #: (n, 3) m in W


class ComSegment:
    """COM and torso from ``start`` to ``target`` (m, W) / ``target_rotation`` in ``duration``
    (s), the stance fixed. ``floor_depth`` (m) is how far the floor lies below W's origin."""

    kind = "com"

    def __init__(self, start: ReferenceState, target, target_rotation: np.ndarray, duration: float,
                 stance: StanceSpec, floor_depth: float, inertia: np.ndarray | None = None,
                 mass: float = 1.0) -> None:
        self.start, self.stance, self.floor_depth = start, stance, float(floor_depth)
        self.inertia, self.mass = inertia, float(mass)
        self.target = np.asarray(target, dtype=float).copy()
        self.target_rotation = np.asarray(target_rotation, dtype=float)
        self.duration = float(duration)
        self.com_profile = Quintic(start.com, start.velocity, start.acceleration, self.target, self.duration)
        self.theta_target = log_map(start.rotation.T @ self.target_rotation)
        self.theta_profile = Quintic(np.zeros(3), start.angular_rate, start.angular_acceleration,
                                     self.theta_target, self.duration)
        self.report: dict = {}  #: how the duration was chosen (filled by the planner)

    @property
    def end_other_ankle(self) -> np.ndarray:
        return np.asarray(self.stance.other_ankle, dtype=float)

    def rotation_at(self, t: float) -> np.ndarray:
        theta = self.theta_profile.evaluate(t)[0][0]
        return self.start.rotation @ exp_map(theta)

    def state_at(self, t: float) -> ReferenceState:
        """The reference state at segment time ``t`` (s): what a re-plan starts from."""
        from .orientation import relative_rates

        p, v, a = (x[0] for x in self.com_profile.evaluate(t))
        rotation = self.rotation_at(t)
        rate, acceleration = relative_rates(self.rotation_at, float(t), rotation)
        if t >= self.duration:
            rate, acceleration = np.zeros(3), np.zeros(3)
        return ReferenceState(p, v, a, rotation, rate, acceleration)

    def end_state(self) -> ReferenceState:
        return ReferenceState(self.target.copy(), rotation=self.rotation_at(self.duration))

    def sample(self, times) -> SegmentSamples:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        p, v, a = self.com_profile.evaluate(times)
        thetas, _, theta_acc = self.theta_profile.evaluate(times)
        rpy = np.array([matrix_to_rpy(self.start.rotation @ exp_map(th)) for th in thetas])
        return SegmentSamples(times, p, v, a, self.zmp_at(times, p, a, theta_acc), rpy,
                              np.tile(self.end_other_ankle, (len(times), 1)))

    def zmp_at(self, times: np.ndarray, com: np.ndarray, acceleration: np.ndarray,
               theta_acceleration: np.ndarray | None = None) -> np.ndarray:
        """The planned ZMP (m, (n, 2)) at ``times`` for the COM samples there: the cart-table
        point mass plus the upper body's turning (L̇ ≈ I·θ̈, the torso's angular
        acceleration in W), where ``inertia`` is given."""
        above_floor = com.copy()
        above_floor[:, 2] += self.floor_depth
        rate = None
        if self.inertia is not None:
            if theta_acceleration is None:
                theta_acceleration = self.theta_profile.evaluate(times)[2]
            alpha = theta_acceleration @ self.start.rotation.T  # θ̈ in W
            rate = alpha @ (self.start.rotation @ self.inertia @ self.start.rotation.T).T
        return zmp(above_floor, acceleration, angular_momentum_rate=rate, mass=self.mass)
