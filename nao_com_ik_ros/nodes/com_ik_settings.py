"""The com_ik node's parameters, without ROS: names, defaults, ranges, validation.

:class:`ComIkSettings` is what ``config/com_ik.yaml`` sets; each field carries its
:class:`~.parameter_spec.ParameterSpec`, from which the node declares the ROS parameter.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from ..exceptions import InvalidInputError
from ..model import MODEL_VERSIONS
from .command_validation import DEFAULT_QUATERNION_TOLERANCE, finite_float, validate_ankle_distance
from .parameter_spec import parameter
from .stance_command import FEET_MODES, SUPPORT_MODES, choice

MOTION_MODES = ("smooth", "direct")


@dataclass(frozen=True)
class ComIkSettings:
    """The node's parameters (names as in ``config/com_ik.yaml``), defaults and specs.

    ``read_only`` ones are fixed at start-up; the others may be set while the node runs
    and take effect at the next tick. Setting ``ankle_distance``, ``body_*`` or
    ``target_com_*`` at run time commands that stance / orientation / target, as the
    command topics do.
    """

    rate: float = parameter(100.0, "Hz: solver ticks, joint_commands and ~/com",
                            minimum=1.0, maximum=1000.0, read_only=True)
    model: str = parameter("v50", "NAO version (V6 uses v50)", read_only=True,
                           constraints="one of: " + ", ".join(MODEL_VERSIONS))
    tolerance: float = parameter(0.0001, "m: COM error counted as converged",
                                 minimum=1e-7, maximum=0.01)
    max_passes_per_tick: int = parameter(10, "solver passes per tick at most", minimum=1, maximum=1000)
    time_budget_per_tick: float = parameter(0.001, "s: no further solver pass starts after this "
                                                   "much of a tick", minimum=1e-5, maximum=1.0)
    hip_yaw_pitch: float = parameter(0.0, "rad: the fixed shared LHipYawPitch/RHipYawPitch",
                                     minimum=-1.14529, maximum=0.740718, read_only=True)
    ankle_distance: float = parameter(0.1, "m: ankle distance d, the right ankle at (0, -d, 0) in W "
                                           "(also set by ~/ankle_distance)", minimum=0.0, maximum=1.0,
                                      constraints="inside [min_ankle_distance, max_ankle_distance]")
    body_roll: float = parameter(0.0, "rad: torso roll in W, R = Rz(yaw) Ry(pitch) Rx(roll) "
                                      "(also set by ~/body_orientation)", minimum=-3.141593, maximum=3.141593)
    body_pitch: float = parameter(0.0, "rad: torso pitch in W", minimum=-3.141593, maximum=3.141593)
    body_yaw: float = parameter(0.0, "rad: torso yaw in W", minimum=-3.141593, maximum=3.141593)
    target_com_x: float = parameter(0.01, "m: COM target x in W, frame support "
                                          "(also set by ~/target_com)", minimum=-10.0, maximum=10.0)
    target_com_y: float = parameter(-0.05, "m: COM target y in W (-d/2: above the ankle midpoint)",
                                    minimum=-10.0, maximum=10.0)
    target_com_z: float = parameter(0.22, "m: COM target z in W", minimum=-10.0, maximum=10.0)
    feedback: bool = parameter(True, "true: the first solve starts from the measured leg angles "
                                     "and ~/status reports the tracking error")
    quaternion_tolerance: float = parameter(DEFAULT_QUATERNION_TOLERANCE,
                                            "|q|^2 - 1 beyond this: ~/body_orientation rejected "
                                            "(smaller deviations are normalised)",
                                            minimum=1e-9, maximum=0.5)
    min_ankle_distance: float = parameter(0.08, "m: ~/ankle_distance below is rejected "
                                                "(NAO's ~9 cm wide soles would overlap)",
                                          minimum=1e-3, maximum=1.0,
                                          constraints="<= max_ankle_distance")
    max_ankle_distance: float = parameter(0.30, "m: ~/ankle_distance above is rejected",
                                          minimum=1e-3, maximum=1.0)
    status_rate: float = parameter(10.0, "Hz: ~/status (also sent at once when it changes)",
                                   minimum=0.01, maximum=1000.0)
    feet: str = parameter("planted", "planted: both feet flat with fixed yaw, the torso yaw solved "
                                     "(a robot standing on the floor); free: the paper's "
                                     "formulation, each foot's yaw an output",
                          constraints="one of: free, planted")
    support: str = parameter("double", "which feet bear weight: double, left or right (also set by "
                                       "~/support); W's origin is the support ankle",
                             constraints="one of: double, left, right")
    other_foot_yaw: float = parameter(0.0, "rad: planted mode, the other foot's yaw in W",
                                      minimum=-3.141593, maximum=3.141593)
    min_support_margin: float = parameter(0.0, "m: targets whose solved posture puts the COM "
                                               "projection less than this inside the support "
                                               "polygon are refused (negative: allow unstable "
                                               "postures, e.g. -1.0 turns the check off)",
                                          minimum=-10.0, maximum=0.2)

    motion: str = parameter("smooth", "smooth: each command is reached along a planned motion (ZMP "
                                      "and speed bounded, support changes sequenced); direct: the "
                                      "command is solved as given (for users who stream their own "
                                      "trajectory)", constraints="one of: smooth, direct")
    zmp_margin: float = parameter(0.01, "m: smooth motion keeps the planned ZMP this far inside the "
                                        "support polygon", minimum=0.0, maximum=0.05)
    velocity_fraction: float = parameter(0.5, "smooth motion keeps every leg joint under this fraction "
                                              "of its velocity limit", minimum=0.001, maximum=1.0)
    max_com_speed: float = parameter(0.0, "m/s: smooth motion's COM speed bound (0: none)",
                                     minimum=0.0, maximum=10.0)

    def validate(self) -> None:
        """Raise InvalidInputError naming the first bad parameter."""
        def positive(name: str) -> None:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInputError(name, f"must be a finite number > 0, got {value!r}")

        for name in ("rate", "tolerance", "time_budget_per_tick", "quaternion_tolerance",
                     "min_ankle_distance", "max_ankle_distance", "status_rate"):
            positive(name)
        if self.model not in MODEL_VERSIONS:
            raise InvalidInputError("model", f"unknown NAO model {self.model!r}; expected one of "
                                             f"{', '.join(MODEL_VERSIONS)}")
        if isinstance(self.max_passes_per_tick, bool) or not isinstance(self.max_passes_per_tick, int) \
                or self.max_passes_per_tick < 1:
            raise InvalidInputError("max_passes_per_tick",
                                    f"must be an integer >= 1, got {self.max_passes_per_tick!r}")
        for name in ("hip_yaw_pitch", "body_roll", "body_pitch", "body_yaw",
                     "target_com_x", "target_com_y", "target_com_z"):
            finite_float(getattr(self, name), name)
        if self.min_ankle_distance > self.max_ankle_distance:
            raise InvalidInputError("min_ankle_distance", "must not exceed max_ankle_distance")
        validate_ankle_distance(self.ankle_distance, self.min_ankle_distance,
                                self.max_ankle_distance, field="ankle_distance")
        if not isinstance(self.feedback, bool):
            raise InvalidInputError("feedback", f"must be true or false, got {self.feedback!r}")
        choice(self.feet, FEET_MODES, "feet")
        choice(self.support, SUPPORT_MODES, "support")
        finite_float(self.other_foot_yaw, "other_foot_yaw")
        finite_float(self.min_support_margin, "min_support_margin")
        choice(self.motion, MOTION_MODES, "motion")
        self.motion_limits()

    def motion_limits(self):
        """The smooth motion's bounds (``MotionLimits``) from these parameters."""
        from ..motion import MotionLimits  # noqa: PLC0415

        return MotionLimits(zmp_margin=self.zmp_margin, velocity_fraction=self.velocity_fraction,
                            max_com_speed=self.max_com_speed,
                            min_support_margin=min(0.05, max(-10.0, self.min_support_margin))).validate()

    @classmethod
    def parameter_defaults(cls) -> dict[str, object]:
        """Parameter name -> default value (its Python type is the ROS parameter type)."""
        return {f.name: f.default for f in fields(cls)}

    def as_dict(self) -> dict[str, object]:
        return asdict(self)
