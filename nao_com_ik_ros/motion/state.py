"""A reference state: where the COM and torso are, and how they are moving (in W)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .orientation import matrix_to_rpy, rpy_to_matrix


@dataclass(frozen=True)
class ReferenceState:
    """COM position (m), velocity (m/s), acceleration (m/s²) in W; torso rotation (3×3, torso
    to W) with the rates of its rotation vector relative to itself (rad/s, rad/s²)."""

    com: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    angular_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def at_rest(cls, com, torso_rpy=(0.0, 0.0, 0.0)) -> "ReferenceState":
        """At rest at ``com`` (m) with the torso at roll/pitch/yaw ``torso_rpy`` (rad)."""
        rpy = tuple(float(v) for v in torso_rpy) + (0.0,) * (3 - len(torso_rpy))
        return cls(np.asarray(com, dtype=float).copy(), rotation=rpy_to_matrix(*rpy[:3]))

    @property
    def torso_rpy(self) -> tuple[float, float, float]:
        return matrix_to_rpy(self.rotation)

    @property
    def at_rest_now(self) -> bool:
        return not (np.any(self.velocity) or np.any(self.acceleration) or np.any(self.angular_rate)
                    or np.any(self.angular_acceleration))

    def shifted(self, offset) -> "ReferenceState":
        """The same state with positions moved by ``offset`` (m): W re-expressed after a
        change of support foot (axes unchanged, origin moved)."""
        return ReferenceState(self.com + np.asarray(offset, dtype=float), self.velocity, self.acceleration,
                              self.rotation, self.angular_rate, self.angular_acceleration)
