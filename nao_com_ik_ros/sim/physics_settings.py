"""The settings of the MuJoCo NAO (:class:`~.physics_nao.PhysicsNao`), and whether MuJoCo is there.

Plain data: imports without ``mujoco``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..exceptions import InvalidInputError
from .mujoco_model import MujocoSettings
from .servo_model import validate_model_and_posture

SUPPORTS = ("double", "left", "right")


def mujoco_available() -> bool:
    """True when the ``mujoco`` module imports."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class PhysicsSettings(MujocoSettings):
    """Settings of :class:`PhysicsNao` (SI units) and their defaults.

    Inherits the model's physical parameters from :class:`~.mujoco_model.MujocoSettings`:
    ``timestep`` (0.001 s), ``kp`` (400 N·m/rad), ``kv`` (4 N·m·s/rad), ``torque_scale``
    (1.0 × URDF effort), ``friction`` (1.0), ``armature_scale`` (1.0).
    """

    model: str = "v50"  #: "v33" | "v40" | "v50"
    time_constant: float = 0.03  #: s, the joints' overall first-order lag (as the kinematic servos)
    velocity_scale: float = 1.0  #: × the joints' velocity limits (reference rate limit)
    initial_posture: str = "stand"  #: a name of ``servo_model.POSTURES``
    integral_gain: float = 5.0  #: 1/s, servo integral action (0: pure PD)
    integral_limit: float = 0.01  #: rad, bound of the integral correction
    support: str = "double"  #: "double" | "left" | "right": which feet should bear weight
    #: W for the COM, CoP and polygons: "foot" (the support sole's frame) or "ankles" (in
    #: double support the frame of the two ankles; the support sole's otherwise)
    com_frame: str = "foot"
    fall_tilt: float = math.radians(45.0)  #: rad, torso tilt from vertical that is a fall
    slip_distance: float = 0.002  #: m, loaded ankle travel on the floor that is a slip
    slip_yaw: float = math.radians(1.0)  #: rad, loaded foot turn on the floor that is a slip
    lift_fraction: float = 0.03  #: × body weight: below it a foot is off the ground
    lift_time: float = 0.05  #: s, a weight-bearing foot off the ground that long has lifted

    def validate(self) -> None:
        super().validate()
        validate_model_and_posture(self.model, self.initial_posture)
        if self.com_frame not in ("foot", "ankles"):
            raise InvalidInputError("com_frame", f"unknown frame {self.com_frame!r}; expected "
                                                 "foot or ankles")
        if self.support not in SUPPORTS:
            raise InvalidInputError("support", f"unknown support {self.support!r}; expected one of "
                                               f"{', '.join(SUPPORTS)}")
        for name in ("time_constant", "integral_gain", "integral_limit", "slip_distance",
                     "slip_yaw", "lift_fraction", "lift_time"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidInputError(name, f"must be a finite number >= 0, got {value!r}")
        if not (isinstance(self.velocity_scale, (int, float)) and math.isfinite(self.velocity_scale)
                and self.velocity_scale > 0):
            raise InvalidInputError("velocity_scale", f"must be > 0, got {self.velocity_scale!r}")
        if not 0.0 < self.fall_tilt < math.pi:
            raise InvalidInputError("fall_tilt", f"must be in (0, pi) rad, got {self.fall_tilt!r}")

    @classmethod
    def parameter_defaults(cls) -> dict[str, object]:
        return {f.name: f.default for f in fields(cls)}
