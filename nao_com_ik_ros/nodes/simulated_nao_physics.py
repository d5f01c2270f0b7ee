"""The ``nao_sim`` node logic with physics, without ROS: :class:`PhysicsSimulatedNao`.

A drop-in for :class:`~.simulated_nao.SimulatedNao` (same constructor settings, same
``command`` / ``step`` / ``joint_names`` / ``measured_com`` / ``status`` / ``servos``), whose
robot is :class:`~nao_com_ik_ros.sim.physics_nao.PhysicsNao`: ``servos.positions`` and
``servos.velocities`` are the measured joint states, ``measured_com()`` the true COM in the
support foot's frame, and it adds ``cop()``, ``foot_forces()``, ``reset()``,
``follow_stance()`` (the support foot W is attached to) and ``sim_time``. Command validation and problem reporting are
SimulatedNao's.

:func:`make_simulated_nao` picks the physics or the kinematic simulator and says why when
``mujoco`` is missing.
"""
from __future__ import annotations

import dataclasses
import time
from typing import Optional

import numpy as np

from .simulated_nao import ERROR, OK, WARN, SimSettings, SimulatedNao

__all__ = ["PhysicsSimulatedNao", "make_simulated_nao", "MUJOCO_MISSING", "OK", "WARN", "ERROR"]

#: The one message for a missing ``mujoco`` (the node logs it once and runs kinematically).
MUJOCO_MISSING = ("physics requested but the 'mujoco' Python module is not installed; "
                  "running the kinematic servo model instead (pip install 'mujoco>=4.0,<5')")


class PhysicsSimulatedNao(SimulatedNao):
    """SimulatedNao's bookkeeping around a MuJoCo-simulated robot."""

    def __init__(self, settings: SimSettings | None = None, physics=None,
                 clock=time.monotonic) -> None:
        from ..sim.physics_nao import PhysicsNao, PhysicsSettings

        super().__init__(settings, clock)
        s = self.settings
        physics = dataclasses.replace(physics or PhysicsSettings(), model=s.model,
                                      time_constant=float(s.time_constant),
                                      velocity_scale=float(s.velocity_scale),
                                      initial_posture=s.initial_posture)
        self.physics = PhysicsNao(physics)
        self.servos = self.physics.servos  # measured positions; commands go to the physics
        self.hardware_id = self.physics.hardware_id

    def _advance(self, dt: float) -> None:
        self.physics.step(dt)

    def measured_com(self) -> np.ndarray:
        """True whole-body COM (m) in W, the support foot's frame."""
        return self.physics.measured_com()

    def cop(self) -> Optional[np.ndarray]:
        """Centre of pressure (m) in W on the floor; None when no sole touches it."""
        return self.physics.cop()

    def foot_forces(self) -> tuple[float, float]:
        return self.physics.foot_forces()

    @property
    def sim_time(self) -> float:
        return self.physics.sim_time

    def reset(self) -> None:
        """Stand the robot back up (``~/reset``)."""
        self.physics.reset()
        self._carried = None

    def follow_stance(self, stance) -> None:
        super().follow_stance(stance)
        self.physics.set_support(self.support)

    def status_level(self) -> int:
        return max(super().status_level(), self.physics.status_level())

    def status(self) -> tuple[int, str, tuple[tuple[str, str], ...]]:
        level, message, values = super().status()
        p_level, p_message, p_values = self.physics.status()
        if p_level > level:
            level, message = p_level, p_message
        elif p_level != OK:
            message = f"{p_message}; {message}"
        elif level == OK:
            message = f"{p_message} (physics)"
        return level, message, tuple(values) + tuple(p_values)


def make_simulated_nao(settings: SimSettings | None = None, physics: bool = True,
                       physics_settings=None, clock=time.monotonic
                       ) -> tuple[SimulatedNao, Optional[str]]:
    """The simulator a ``nao_sim`` node runs: physics when asked and ``mujoco`` imports, the
    kinematic servo model otherwise. Returns it and a note to log once (None when the choice
    was the one asked for)."""
    if physics:
        from ..sim.physics_nao import mujoco_available

        if mujoco_available():
            return PhysicsSimulatedNao(settings, physics_settings, clock), None
        return SimulatedNao(settings, clock), MUJOCO_MISSING
    return SimulatedNao(settings, clock), None
