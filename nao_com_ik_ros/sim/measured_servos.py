"""The kinematic servo model's face on the MuJoCo NAO: what a node reads from its servos."""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping

import numpy as np

from .servo_model import CommandOutcome

if TYPE_CHECKING:  # only for the annotations
    from .physics_nao import PhysicsNao


class MeasuredServos:
    """The :class:`ServoModel` attributes a node reads, for a :class:`PhysicsNao`: ``names``,
    ``positions`` / ``velocities`` measured (rad, rad/s), ``targets`` the commanded ones,
    ``command`` / ``position_dict`` / ``time_constant`` as on the kinematic servo model."""

    def __init__(self, sim: "PhysicsNao") -> None:
        self._sim = sim
        self.names = sim.names
        self.index = {n: i for i, n in enumerate(self.names)}

    @property
    def positions(self) -> np.ndarray:
        return self._sim.joint_positions()

    @property
    def velocities(self) -> np.ndarray:
        return self._sim.joint_velocities()

    @property
    def targets(self) -> np.ndarray:
        return self._sim.reference.targets

    @property
    def time_constant(self) -> float:
        return self._sim.time_constant

    @time_constant.setter
    def time_constant(self, value: float) -> None:
        self._sim.set_time_constant(value)

    def command(self, targets: Mapping[str, float]) -> CommandOutcome:
        return self._sim.set_targets(targets)

    def position_dict(self) -> dict[str, float]:
        return self._sim.position_dict()
