"""The simulated NAO behind ``nao_sim_driver``, without ROS: servos, commands, measured COM.

:class:`SimulatedNao` takes JointState-shaped commands (checked by
:func:`~nao_com_ik_ros.command_validation.read_joint_state`), drives a
:class:`~nao_com_ik_ros.sim.servo_model.ServoModel` of all 26 joints, and reports the
measured whole-body COM in the support frame W recovered from the posture itself
(:func:`~nao_com_ik_ros.kinematics.forward_kinematics.com_in_support`).

A malformed command (mismatched arrays, duplicate names, NaN/inf positions) is rejected
whole: the servos keep their previous targets. Unknown joint names are ignored and the
rest of the command is applied. Targets outside the limits are clamped. Problems stay
on the status for ``PROBLEM_HOLD`` seconds after the last occurrence.

The stance it measures in is the one com_ik accepted (:meth:`SimulatedNao.follow_stance`,
from com_ik's latched ``~/stance``): double support until one arrives.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .command_validation import read_joint_state
from ..exceptions import InvalidInputError
from ..model import ALL_JOINT_NAMES, MODEL_VERSIONS, load_model
from ..sim.servo_model import POSTURES, ServoModel, validate_model_and_posture
from .measured_com import measured_com_in_w
from .parameter_spec import parameter
from .stance_command import StanceCommand

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
PROBLEM_HOLD = 2.0  #: s a rejected or partly ignored command stays on the status


@dataclass(frozen=True)
class SimSettings:
    """``nao_sim`` parameters (as in ``config/nao_sim.yaml``) and their defaults."""

    rate: float = parameter(100.0, "Hz of simulation time: each tick advances the simulation by "
                                   "1/rate s and publishes joint_states and ~/com",
                            minimum=1.0, maximum=1000.0, read_only=True)
    real_time_factor: float = parameter(1.0, "simulated s per wall-clock s (0.0: as fast as the "
                                             "machine runs it)", minimum=0.0, maximum=1000.0)
    publish_clock: bool = parameter(False, "true: publish /clock (rosgraph_msgs/Clock) from "
                                           "simulation time and stamp with it, so nodes run on "
                                           "use_sim_time:=true", read_only=True)
    model: str = parameter("v50", "NAO version (V6 uses v50)", read_only=True,
                           constraints="one of: " + ", ".join(MODEL_VERSIONS))
    time_constant: float = parameter(0.03, "s: first-order servo lag (0.0: rate limit only)",
                                     minimum=0.0, maximum=10.0)
    command_extrapolation: float = parameter(
        0.05, "s: while the next command is late, a command that carries velocities goes on along "
              "them for up to this long, then holds (0.0: hold its positions at once)",
        minimum=0.0, maximum=1.0)
    velocity_scale: float = parameter(1.0, "x the model's joint velocity limits (the servo speed cap)",
                                      minimum=1e-3, maximum=1000.0, read_only=True)
    initial_posture: str = parameter("stand", "posture at start-up: stand (bent knees, soles flat, "
                                              "arms down) or zero", read_only=True,
                                     constraints="one of: " + ", ".join(POSTURES))
    status_rate: float = parameter(1.0, "Hz: the node's status on /diagnostics (a change of "
                                        "level is sent at once)",
                                   minimum=0.01, maximum=1000.0)
    physics: bool = parameter(True, "true: rigid-body physics with MuJoCo (ground contact, centre "
                                    "of pressure, falls); false, or mujoco not installed: the "
                                    "kinematic servo model", read_only=True)

    def validate(self) -> None:
        for name in ("rate", "velocity_scale", "status_rate"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInputError(name, f"must be a finite number > 0, got {value!r}")
        rtf = self.real_time_factor
        if not (isinstance(rtf, (int, float)) and math.isfinite(rtf) and rtf >= 0):
            raise InvalidInputError("real_time_factor", f"must be a finite number >= 0, got {rtf!r}")
        if not (isinstance(self.time_constant, (int, float)) and math.isfinite(self.time_constant)
                and self.time_constant >= 0):
            raise InvalidInputError("time_constant", f"must be >= 0 s, got {self.time_constant!r}")
        extrapolation = self.command_extrapolation
        if not (isinstance(extrapolation, (int, float)) and math.isfinite(extrapolation) and extrapolation >= 0):
            raise InvalidInputError("command_extrapolation", f"must be >= 0 s, got {extrapolation!r}")
        validate_model_and_posture(self.model, self.initial_posture)

    @classmethod
    def parameter_defaults(cls) -> dict[str, object]:
        from dataclasses import fields

        return {f.name: f.default for f in fields(cls)}


@dataclass(frozen=True)
class CommandProblem:
    """A rejected command (``rejected``) or the ignored part of an accepted one."""

    rejected: bool
    field: str
    message: str
    time: float

    @property
    def text(self) -> str:
        what = "rejected joint_commands" if self.rejected else "ignored part of joint_commands"
        return f"{what}: {self.field}: {self.message}"


class _CarriedCommand:
    """A command's positions and velocities, due at ``due`` (s, the simulator's clock)."""

    __slots__ = ("positions", "velocities", "due")

    def __init__(self, positions: dict[str, float], velocities: dict[str, float], due: float) -> None:
        self.positions, self.velocities, self.due = positions, velocities, due

    def targets_at(self, now: float, horizon: float) -> dict[str, float]:
        """The positions carried on along the velocities to ``now`` (up to ``horizon`` s past
        ``due``; never back before it)."""
        elapsed = min(max(now - self.due, 0.0), horizon)
        return {n: q + self.velocities.get(n, 0.0) * elapsed for n, q in self.positions.items()}


class SimulatedNao:
    """26 simulated servos plus the bookkeeping of the nao_sim node.

    A command whose velocities are not all zero (com_ik's in smooth motion) is a point of a
    trajectory, due at its stamp: each step follows it on along its velocities to the step's
    time, for up to ``command_extrapolation`` s, until the next command arrives. A commander
    and a simulator on separate timers deliver none in one step and two in the next, and a
    servo reference that stops for a step and then jumps two jolts the robot on its stiff
    joints. A posture (no velocities) is held as it came.
    """

    def __init__(self, settings: SimSettings | None = None, clock=time.monotonic) -> None:
        self.settings = settings = settings or SimSettings()
        settings.validate()
        self._clock = clock
        self.model = load_model(settings.model)
        self.hardware_id = f"nao_{settings.model}"
        self.servos = ServoModel(self.model, settings.time_constant, settings.velocity_scale,
                                 initial=POSTURES[settings.initial_posture])
        self.commands_received = 0
        self.commands_rejected = 0
        self.problem: CommandProblem | None = None
        self.ignored_names: set[str] = set()
        self.clamped_names: set[str] = set()
        #: the stance com_ik accepted (``~/stance``); None until one arrives (double support)
        self.stance: StanceCommand | None = None
        self._carried: _CarriedCommand | None = None

    def command(self, names: Sequence[str], positions: Sequence[float],
                velocities: Sequence[float] = (), efforts: Sequence[float] = (),
                due: float | None = None) -> CommandProblem | None:
        """Apply a joint_commands JointState; returns the problem, if any. ``due`` (s, the
        clock :meth:`step` is given): when its positions are meant for (None: as they come,
        its velocities unused)."""
        self.commands_received += 1
        now = self._clock()
        try:
            reading = read_joint_state(names, positions, velocities, efforts, ALL_JOINT_NAMES,
                                       field="joint_commands")
        except InvalidInputError as exc:
            self.commands_rejected += 1
            message = str(exc)[len(exc.field) + 2:]
            self.problem = CommandProblem(True, exc.field, message, now)
            return self.problem
        outcome = self.servos.command(reading.positions)
        moving = {n: v for n, v in reading.velocities.items() if n in reading.positions and v != 0.0}
        self._carried = (_CarriedCommand(dict(reading.positions), moving, due)
                         if moving and due is not None else None)
        self.clamped_names.update(outcome.clamped)
        problem = None
        if reading.unknown_names:
            self.ignored_names.update(reading.unknown_names)
            problem = CommandProblem(False, "joint_commands.name",
                                     f"unknown joints {list(reading.unknown_names)} ignored", now)
        elif outcome.hip_yaw_pitch_conflict:
            problem = CommandProblem(False, "joint_commands.position",
                                     "LHipYawPitch and RHipYawPitch are one motor and were commanded "
                                     "differently; LHipYawPitch wins", now)
        if problem is not None:
            self.problem = problem
        return problem

    def reset(self) -> None:
        """Back to the initial posture, at rest (``~/reset``)."""
        s = self.settings
        self.servos = ServoModel(self.model, s.time_constant, s.velocity_scale,
                                 initial=POSTURES[s.initial_posture])
        self._carried = None

    def apply_settings(self, settings: SimSettings) -> None:
        """Take on parameters set at run time (read-only ones are refused before this):
        the servo time constant from the next step on."""
        settings.validate()
        self.settings = settings
        self.servos.time_constant = float(settings.time_constant)

    @property
    def support(self) -> str:
        """Which feet bear weight: the followed stance's, double support before one arrived."""
        return self.stance.support if self.stance is not None else "double"

    @property
    def other_ankle(self) -> tuple[float, float, float]:
        """m in W: the followed stance's other ankle (W's heading in a step stance)."""
        return self.stance.other_ankle if self.stance is not None else (0.0, -0.1, 0.0)

    def follow_stance(self, stance: StanceCommand) -> None:
        """The stance com_ik accepted: W for the measured COM is its support frame."""
        self.stance = stance

    def step(self, dt: float, now: float | None = None) -> None:
        """Advance the simulation by ``dt`` s from ``now`` (s, the clock commands are due on;
        None: the commands as they came)."""
        carried = self._carried
        if carried is not None and now is not None:
            self.servos.command(carried.targets_at(now, float(self.settings.command_extrapolation)))
        self._advance(dt)

    def _advance(self, dt: float) -> None:
        self.servos.step(dt)

    def joint_names(self) -> tuple[str, ...]:
        return self.servos.names

    def measured_com(self) -> np.ndarray:
        """Whole-body COM (m) in W, recovered from the current posture in the followed
        stance (:func:`~.measured_com.measured_com_in_w`)."""
        return measured_com_in_w(self.model, self.servos.position_dict(), self.support,
                                 self.other_ankle)

    def _current_problem(self) -> CommandProblem | None:
        problem = self.problem
        if problem is not None and self._clock() - problem.time > PROBLEM_HOLD:
            self.problem = problem = None
        return problem

    def status_level(self) -> int:
        """The level :meth:`status` would give now, cheaply."""
        problem = self._current_problem()
        return OK if problem is None else (ERROR if problem.rejected else WARN)

    def status(self) -> tuple[int, str, tuple[tuple[str, str], ...]]:
        """(level, message, key-values) for the node's diagnostics."""
        problem = self._current_problem()
        tracking = float(np.max(np.abs(self.servos.targets - self.servos.positions)))
        values = [
            ("joints", str(len(self.servos.names))),
            ("model", self.settings.model),
            ("commands_received", str(self.commands_received)),
            ("commands_rejected", str(self.commands_rejected)),
            ("max_tracking_error_rad", f"{tracking:.5f}"),
            ("time_constant_s", f"{self.settings.time_constant:g}"),
            ("velocity_scale", f"{self.settings.velocity_scale:g}"),
            ("support", self.support),
            ("other_ankle", ", ".join(f"{v:.4f}" for v in self.other_ankle)),
            ("stance_received", "true" if self.stance is not None else "false"),
        ]
        if self.ignored_names:
            values.append(("ignored_joint_names", ", ".join(sorted(self.ignored_names))))
        if self.clamped_names:
            values.append(("clamped_joints", ", ".join(sorted(self.clamped_names))))
        if problem is None:
            return OK, "servos running", tuple(values)
        values += [("problem_field", problem.field), ("problem", problem.message)]
        return (ERROR if problem.rejected else WARN), problem.text, tuple(values)
