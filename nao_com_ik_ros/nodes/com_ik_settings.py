"""The com_ik node's parameters, without ROS: names, defaults, ranges, validation.

:class:`ComIkSettings` is what ``config/com_ik.yaml`` sets; each field carries its
:class:`~.parameter_spec.ParameterSpec`, from which the node declares the ROS parameter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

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
    and take effect at the next tick. The ``initial_*`` parameters are the command at
    start-up only and read-only: the command topics change the command in force, so a
    parameter that also set it would go stale (and one that followed it would flood
    /parameter_events with every 100 Hz command). ``feet`` and ``other_foot_yaw`` have no
    topic: setting them at run time changes the stance in force.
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
    initial_ankle_distance: float = parameter(
        0.1, "m: ankle distance d at start-up, the right ankle at (0, -d, 0) in W (then "
             "~/ankle_distance)", minimum=0.0, maximum=1.0, read_only=True,
        constraints="inside [min_ankle_distance, max_ankle_distance]")
    initial_body_roll: float = parameter(0.0, "rad: torso roll in W at start-up, R = Rz(yaw) "
                                              "Ry(pitch) Rx(roll) (then ~/body_orientation)",
                                         minimum=-3.141593, maximum=3.141593, read_only=True)
    initial_body_pitch: float = parameter(0.0, "rad: torso pitch in W at start-up",
                                          minimum=-3.141593, maximum=3.141593, read_only=True)
    initial_body_yaw: float = parameter(0.0, "rad: torso yaw in W at start-up",
                                        minimum=-3.141593, maximum=3.141593, read_only=True)
    initial_target_com_x: float = parameter(
        0.01, "m: COM target x in W when enabled without a measured posture (then "
              "~/target_com)", minimum=-10.0, maximum=10.0, read_only=True)
    initial_target_com_y: float = parameter(
        -0.05, "m: COM target y in W when enabled without a measured posture (-d/2: above "
               "the ankle midpoint)", minimum=-10.0, maximum=10.0, read_only=True)
    initial_target_com_z: float = parameter(
        0.22, "m: COM target z in W when enabled without a measured posture",
        minimum=-10.0, maximum=10.0, read_only=True)
    feedback: bool = parameter(True, "true: enabling starts from the measured posture (its COM "
                                     "becomes the command, the solve warm-starts from its leg "
                                     "angles) and /diagnostics reports the tracking error")
    quaternion_tolerance: float = parameter(DEFAULT_QUATERNION_TOLERANCE,
                                            "|q|^2 - 1 beyond this: ~/body_orientation rejected "
                                            "(smaller deviations are normalised)",
                                            minimum=1e-9, maximum=0.5)
    min_ankle_distance: float = parameter(0.082, "m: ~/ankle_distance below is rejected (NAO's "
                                                 "8.8 cm wide soles overlap below 0.0812 m)",
                                          minimum=1e-3, maximum=1.0,
                                          constraints="<= max_ankle_distance")
    max_ankle_distance: float = parameter(0.30, "m: ~/ankle_distance above is rejected",
                                          minimum=1e-3, maximum=1.0)
    status_rate: float = parameter(10.0, "Hz: the node's status on /diagnostics (a change of "
                                         "level is sent at once)",
                                   minimum=0.01, maximum=1000.0)
    feet: str = parameter("planted", "planted: both feet flat with fixed yaw, the torso yaw solved "
                                     "(a robot standing on the floor); free: the paper's "
                                     "formulation, each foot's yaw an output",
                          constraints="one of: free, planted")
    initial_support: str = parameter("double", "which feet bear weight at start-up: double, left or "
                                               "right (then ~/support); W's origin is the support "
                                               "ankle (the left one in double support)",
                                     read_only=True, constraints="one of: double, left, right")
    other_foot_yaw: float = parameter(0.0, "rad: planted mode, the other foot's yaw in W",
                                      minimum=-3.141593, maximum=3.141593)
    min_support_margin: float = parameter(0.0, "m: targets whose solved posture puts the COM "
                                               "projection less than this inside the support "
                                               "polygon are refused (negative: allow unstable "
                                               "postures, e.g. -1.0 turns the check off)",
                                          minimum=-10.0, maximum=0.2)
    autostart: bool = parameter(False, "true: enabled at start-up (commands the initial_* target "
                                       "at once); false: nothing is commanded until ~/enable",
                                read_only=True)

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
    com_path_bounds: str = parameter("retime", "a ~/com_path whose times break the ZMP or speed bounds: "
                                               "retime (slowed down to the bounds, the status says so) "
                                               "or reject (refused whole, naming the first offending pose)",
                                     constraints="one of: retime, reject")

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
        for name in ("hip_yaw_pitch", "initial_body_roll", "initial_body_pitch", "initial_body_yaw",
                     "initial_target_com_x", "initial_target_com_y", "initial_target_com_z"):
            finite_float(getattr(self, name), name)
        if self.min_ankle_distance > self.max_ankle_distance:
            raise InvalidInputError("min_ankle_distance", "must not exceed max_ankle_distance")
        # its range [min, max]_ankle_distance is checked at start-up (ComIkController): the
        # range may change at run time, the read-only start-up value may not
        validate_ankle_distance(self.initial_ankle_distance, 0.0, math.inf,
                                field="initial_ankle_distance")
        for name in ("feedback", "autostart"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(name, f"must be true or false, got {getattr(self, name)!r}")
        choice(self.feet, FEET_MODES, "feet")
        choice(self.initial_support, SUPPORT_MODES, "initial_support")
        finite_float(self.other_foot_yaw, "other_foot_yaw")
        finite_float(self.min_support_margin, "min_support_margin")
        choice(self.motion, MOTION_MODES, "motion")
        choice(self.com_path_bounds, ("retime", "reject"), "com_path_bounds")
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
