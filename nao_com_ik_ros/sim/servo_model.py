"""NAO's position-controlled joint servos, simulated (used by ``nao_sim_driver`` and, as the
reference generator of the physics servos, by :mod:`nao_com_ik_ros.sim.physics_nao`).

Each joint follows its commanded position with a first-order lag of time constant τ
(exact discretisation: the remaining error shrinks by exp(−dt/τ) per step; τ = 0
jumps), its speed capped at the joint's velocity limit from the model times
``velocity_scale``. Commands are clamped to the joint limits, so the simulated
positions never leave them.

``LHipYawPitch`` and ``RHipYawPitch`` are one motor on NAO: a command for either moves
both; when a command names both with different values, ``LHipYawPitch`` wins (as on
the real robot) and the conflict is reported.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..exceptions import InvalidInputError
from ..model import ALL_JOINT_NAMES, NaoModel

HIP_YAW_PITCH = ("LHipYawPitch", "RHipYawPitch")

#: NAO's bent-knee stand (rad): soles flat (hip + knee + ankle pitch = 0), arms down.
STAND_POSTURE: Mapping[str, float] = {
    "LHipPitch": -0.4, "LKneePitch": 0.8, "LAnklePitch": -0.4,
    "RHipPitch": -0.4, "RKneePitch": 0.8, "RAnklePitch": -0.4,
    "LShoulderPitch": 1.45, "LShoulderRoll": 0.15, "LElbowYaw": -1.2, "LElbowRoll": -0.5,
    "RShoulderPitch": 1.45, "RShoulderRoll": -0.15, "RElbowYaw": 1.2, "RElbowRoll": 0.5,
}
#: Named initial postures for the ``initial_posture`` parameter (joints not listed: 0 rad).
POSTURES: Mapping[str, Mapping[str, float]] = {"stand": STAND_POSTURE, "zero": {}}


@dataclass(frozen=True)
class CommandOutcome:
    """What :meth:`ServoModel.command` did with a command."""

    clamped: tuple[str, ...] = ()  #: joints whose command was outside the limits
    hip_yaw_pitch_conflict: bool = False  #: both HipYawPitch commanded, different values


class ServoModel:
    """The 26 (or ``names``) joints of a simulated NAO, advanced by :meth:`step`."""

    def __init__(self, model: NaoModel, time_constant: float = 0.03, velocity_scale: float = 1.0,
                 initial: Mapping[str, float] | None = None,
                 names: tuple[str, ...] = ALL_JOINT_NAMES) -> None:
        if not (math.isfinite(time_constant) and time_constant >= 0.0):
            raise InvalidInputError("time_constant", f"must be >= 0 s, got {time_constant}")
        if not (math.isfinite(velocity_scale) and velocity_scale > 0.0):
            raise InvalidInputError("velocity_scale", f"must be > 0, got {velocity_scale}")
        self.model = model
        self.names = tuple(names)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.time_constant = float(time_constant)
        self.lower = np.array([model.joints[n].lower for n in self.names])
        self.upper = np.array([model.joints[n].upper for n in self.names])
        hyp = [self.index[n] for n in HIP_YAW_PITCH if n in self.index]
        if len(hyp) == 2:  # one motor: both names share the intersection of their limits
            self.lower[hyp] = self.lower[hyp].max()
            self.upper[hyp] = self.upper[hyp].min()
        self.max_velocity = np.array([model.joints[n].velocity for n in self.names]) * velocity_scale
        self.positions = np.zeros(len(self.names))
        self.velocities = np.zeros(len(self.names))
        self.targets = np.zeros(len(self.names))
        self.reset(initial or {})

    def reset(self, positions: Mapping[str, float]) -> None:
        """Put every joint at ``positions`` (clamped; unlisted joints at 0), at rest."""
        self.positions[:] = 0.0
        self.positions[:] = self._apply(self.positions, positions)[0]
        self.targets[:] = self.positions
        self.velocities[:] = 0.0

    def command(self, targets: Mapping[str, float]) -> CommandOutcome:
        """Set new position targets for the named joints (names must be known, values finite)."""
        self.targets[:], outcome = self._apply(self.targets, targets)
        return outcome

    def _apply(self, base: np.ndarray, targets: Mapping[str, float]) -> tuple[np.ndarray, CommandOutcome]:
        new = base.copy()
        for name, value in targets.items():
            new[self.index[name]] = float(value)
        conflict = False
        if all(n in self.index for n in HIP_YAW_PITCH):
            left, right = (self.index[n] for n in HIP_YAW_PITCH)
            if HIP_YAW_PITCH[0] in targets:
                conflict = HIP_YAW_PITCH[1] in targets and targets[HIP_YAW_PITCH[1]] != targets[HIP_YAW_PITCH[0]]
                new[right] = new[left]
            elif HIP_YAW_PITCH[1] in targets:
                new[left] = new[right]
        clamped_new = np.clip(new, self.lower, self.upper)
        clamped = tuple(self.names[i] for i in np.flatnonzero(clamped_new != new))
        return clamped_new, CommandOutcome(clamped, conflict)

    def step(self, dt: float) -> None:
        """Advance the servos by ``dt`` seconds."""
        if not dt > 0.0:
            return
        error = self.targets - self.positions
        if self.time_constant > 0.0:
            delta = error * -math.expm1(-dt / self.time_constant)
        else:
            delta = error
        limit = self.max_velocity * dt
        delta = np.clip(delta, -limit, limit)
        self.positions = np.clip(self.positions + delta, self.lower, self.upper)
        self.velocities = delta / dt

    def position_dict(self) -> dict[str, float]:
        """Current positions by joint name."""
        return dict(zip(self.names, self.positions.tolist()))


def validate_model_and_posture(model: str, posture: str) -> None:
    """InvalidInputError naming ``model`` or ``initial_posture`` when either is unknown."""
    from ..model import MODEL_VERSIONS

    if model not in MODEL_VERSIONS:
        raise InvalidInputError("model", f"unknown NAO model {model!r}; expected one of "
                                         f"{', '.join(MODEL_VERSIONS)}")
    if posture not in POSTURES:
        raise InvalidInputError("initial_posture", f"unknown posture {posture!r}; "
                                                   f"expected one of {', '.join(POSTURES)}")
