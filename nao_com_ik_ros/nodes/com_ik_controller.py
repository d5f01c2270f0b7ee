"""What the ``com_ik`` node does, without ROS: commands in, one solver tick, status out.

:class:`ComIkController` holds the commanded target (COM in W), torso orientation and
ankle distance, the measured head/arm angles, and the last solution. The node feeds
it message fields and publishes what :meth:`ComIkController.tick` returns.

Behaviour (DESIGN §6–§7):

* Each tick solves the current command warm-started from the last solution, within
  ``max_passes_per_tick`` passes and ``time_budget_per_tick`` seconds; a target that
  needs more keeps converging over the next ticks (status WARN "not yet converged").
  A solve that needs more than that in one go (the cold solve of an unreachable
  verdict) runs in slices of the same budget over the next ticks (``sliced_solve``);
  meanwhile the last posture is held. Every published posture is the solver's output:
  feasible, inside the limits, no NaN.
* A rejected command (non-finite, wrong frame, bad quaternion, ankle distance out of
  range, or an orientation / ankle distance for which no double-support posture
  exists) changes nothing: the previous command stays in force and keeps being
  served. The rejection is reported as ERROR until the next accepted command on any
  command topic.
* An unreachable target is served with the feasible posture whose COM is closest
  (status WARN, naming the binding joint or leg).
* ``joint_states``: head and arm angles count in the COM (last value per joint;
  missing joints at 0 rad). A malformed JointState is ignored and shown as ERROR for
  one second after the last bad one (the driver's next good message does not hide it
  at once). Unknown names are ignored.
* ``feedback`` (on by default): before the first solution the solver is warm-started
  from the measured leg angles, so the node starts from where the robot stands, and the
  status reports the tracking error (largest |measured − commanded| leg angle). Off:
  measured leg angles are not used at all. The solution itself does not depend on the
  warm start (the posture is determined by the command); measured arm/head angles are
  used either way.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace
from typing import Callable, Mapping, Sequence

import numpy as np

from .command_validation import (SUPPORT_FRAME, orientation_to_rpy, read_joint_state,
                                 target_in_support, validate_ankle_distance)
from ..exceptions import InvalidInputError
from ..model import ALL_JOINT_NAMES, LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES
from ..solver.support_polygon import planted_stance_polygon, signed_distance
from .com_ik_settings import ComIkSettings
from .motion_follower import MotionFollower
from .sliced_solve import SlicedRunner, call_within
from .stance_command import FEET_MODES, SUPPORT_MODES, StanceCommand, choice

# diagnostic_msgs/DiagnosticStatus levels
OK, WARN, ERROR = 0, 1, 2
JOINT_STATE_ERROR_HOLD = 1.0  #: s an ignored JointState stays on the status
STALL_IMPROVEMENT = 1e-6  #: m of COM error a tick must gain, else the request is solved cold
#: m of COM error the last STALL_TICKS ticks must gain together, far from the tolerance, else
#: the request is solved cold: a crawl along a curved limit that one tick's budget cuts short
STALL_GAIN, STALL_TICKS = 1e-4, 5
#: smooth motion: a measured leg angle this far (rad) from the command for REANCHOR_TICKS ticks
#: means the robot is not where the reference is (set down, reset, fallen and stood up): the
#: reference starts again from the measured posture
REANCHOR_TRACKING, REANCHOR_TICKS = 0.15, 5
UPPER_BODY_RESOLUTION = 1e-3  #: rad; smaller arm/head motions (COM shift ~ 6 µm) do not trigger a new solve


@dataclass(frozen=True)
class Rejection:
    """A refused input: which topic, which field, why."""

    topic: str
    field: str
    message: str
    time: float

    @property
    def text(self) -> str:
        return f"rejected {self.field}: {self.message}"


@dataclass(frozen=True)
class StatusReport:
    """The content of the one DiagnosticStatus on ``~/status``."""

    level: int
    message: str
    values: tuple[tuple[str, str], ...]


class TickOutput:
    """What a tick produced; ``joint_positions`` is None only before any solution.

    ``status`` (the :class:`StatusReport`) is worked out on first access: formatting it and
    the result's explanations costs more than a tick's solve, and ``~/status`` goes out at
    ``status_rate`` only.
    """

    __slots__ = ("joint_positions", "com", "result", "solve_time", "reference", "zmp", "_controller", "_status")

    def __init__(self, controller: "ComIkController", result=None, solve_time: float = 0.0) -> None:
        self.joint_positions: Mapping[str, float] | None = controller.joint_positions
        self.com: np.ndarray | None = controller.com
        reference = controller.reference
        #: smooth motion: the moving COM reference (m, W) and its planned ZMP (x, y, floor z)
        self.reference: np.ndarray | None = None if reference is None else reference.com
        self.zmp: np.ndarray | None = None if reference is None else np.array(
            [reference.zmp[0], reference.zmp[1], -controller.model.legs.foot_height])
        self.result = result  #: the solver's ComIkResult that ended in this tick, if any
        self.solve_time = solve_time  #: s this tick spent solving (0.0 when nothing was solved)
        self._controller = controller
        self._status: StatusReport | None = None

    @property
    def status(self) -> StatusReport:
        if self._status is None:
            self._status = self._controller.status(self.result, self.solve_time)
        return self._status


class _Job:
    """A cold solve handed to the sliced runner: what it is for and how far it has come."""

    __slots__ = ("key", "target", "new_command", "ticks")

    def __init__(self, key: tuple, target: np.ndarray, new_command: bool) -> None:
        self.key = key  #: the command key it solves (arm/head angles as they were at its start)
        self.target = target  #: the target it solves (m, W)
        self.new_command = new_command  #: the first answer of a new command
        self.ticks = 0  #: ticks it has ended without an answer


def _status_of(result) -> str:
    return str(getattr(result.status, "value", result.status))


def _fmt(values: Sequence[float], digits: int = 4) -> str:
    return ", ".join(f"{v:.{digits}f}" for v in values)


# The message field a solver-side refusal of a command is reported under.
_TOPIC_FIELDS = {"target_com": "target_com.point", "body_orientation": "body_orientation.quaternion",
                 "ankle_distance": "ankle_distance.data", "support": "support.data",
                 "other_ankle": "other_ankle.point"}


class ComIkController:
    """The com_ik node's state and tick, independent of ROS.

    ``clock`` (s) stamps rejections; ``solve_clock`` (s) measures each tick's solving
    slice (tests inject fake ones). :meth:`close` ends a pending solve and its thread.
    """

    def __init__(self, settings: ComIkSettings | None = None, clock=time.monotonic,
                 solve_clock: Callable[[], float] = time.perf_counter) -> None:
        from ..solver import ComIkSolver  # noqa: PLC0415  (keeps this module importable alone)

        self.settings = settings = settings or ComIkSettings()
        settings.validate()
        self._clock = clock
        # The solver keeps its own full pass budget for cold verdicts; each tick passes its
        # per-tick budget explicitly.
        self.solver = ComIkSolver(model=settings.model, tolerance=settings.tolerance,
                                  hip_yaw_pitch=settings.hip_yaw_pitch)
        self.model = self.solver.model
        self.hardware_id = f"nao_{settings.model}"
        self.target = np.array([settings.target_com_x, settings.target_com_y, settings.target_com_z])
        self.torso_rpy = (float(settings.body_roll), float(settings.body_pitch), float(settings.body_yaw))
        self.stance = StanceCommand.from_distance(choice(settings.feet, FEET_MODES, "feet"),
                                                  choice(settings.support, SUPPORT_MODES, "support"),
                                                  settings.ankle_distance, settings.other_foot_yaw)
        self.refused_margin: float | None = None  #: the margin of the last refused posture
        self._good_command = (self.torso_rpy, self.stance)  #: of the last posture served
        self._last_topic = "target_com"  #: the command topic accepted last
        self._polygons: dict = {}  #: support polygon per planted stance
        self.upper_body: dict[str, float] = {}
        self.measured_legs: dict[str, float] = {}
        self.last_result = None
        self.joint_positions: dict[str, float] | None = None  # last good command
        self.com: np.ndarray | None = None
        self.input_error: Rejection | None = None
        self.joint_state_error: Rejection | None = None
        self.ignored_joint_names: set[str] = set()
        self.passes_since_command = 0
        self.last_solve_error: str | None = None
        self.solver_status = "none"
        self._final_key: tuple | None = None
        self._solving_key: tuple | None = None
        #: the COM error after each of the last STALL_TICKS ticks of the current command
        self._recent_errors: list[float] = []
        self._accepted_target = self.target.copy()
        self._solve_clock = solve_clock
        self._runner = SlicedRunner(solve_clock, name="com_ik-solve")
        self._job: _Job | None = None  #: the cold solve in progress over ticks
        #: smooth motion: the planned reference, advanced by one tick per tick
        self.follower = MotionFollower(self.solver, settings.motion_limits(), 1.0 / settings.rate)
        self._off_reference = 0  #: ticks the measured legs have been far from the command
        self.reanchored = 0  #: times the reference started again from the measured posture
        self._solving = 0.0  #: s spent in the solver so far in this tick
        # The defaults must describe a stance that exists: refuse to start otherwise.
        try:
            self._trial(self.target, self.torso_rpy, self.stance)
        except InvalidInputError as exc:
            param = {"com": "target_com_x/y/z", "torso_rpy": "body_roll/pitch/yaw"}.get(
                exc.field.split(".")[0], "ankle_distance / body_roll/pitch/yaw")
            raise InvalidInputError(param, f"the default command is refused by the solver: {exc}") from exc

    @property
    def solver_reason(self) -> str:
        """The last result's explanation (worked out when asked for, not every tick); in
        smooth motion to an unreachable target, the verdict on the target."""
        verdict = self._unreachable_goal()
        if verdict is not None:
            return verdict.reason
        return self.last_result.reason if self.last_result is not None else ""

    def _unreachable_goal(self):
        """Smooth motion: the solver's result for the command's target when that is
        unreachable (the motion goes to its closest feasible COM), else None."""
        if self.settings.motion != "smooth" or not self.follower.started:
            return None
        report = self.follower.motion.segments[-1].report
        return report.get("end_result_of_target") if report.get("retargeted") else None

    # --- parameters set at run time -------------------------------------------------------

    #: Parameters that command the stance, orientation or target when set at run time.
    _COMMAND_PARAMETERS = {"ankle_distance": "ankle_distance", "support": "support",
                           "feet": "feet", "other_foot_yaw": "other_foot_yaw",
                           "body_roll": "torso_rpy", "body_pitch": "torso_rpy", "body_yaw": "torso_rpy",
                           "target_com_x": "com", "target_com_y": "com", "target_com_z": "com"}

    def _changed(self, settings: ComIkSettings) -> list[str]:
        old = self.settings
        return [f.name for f in fields(settings) if getattr(settings, f.name) != getattr(old, f.name)]

    def check_settings(self, settings: ComIkSettings) -> None:
        """Raise InvalidInputError (naming the parameter) if ``settings`` cannot be taken on now.

        Read-only parameters must not change; a changed stance or orientation must admit a
        double-support posture (one trial pass, as for the command topics).
        """
        settings.validate()
        changed = self._changed(settings)
        for name in changed:
            spec = next(f for f in fields(settings) if f.name == name).metadata.get("parameter")
            if spec is not None and spec.read_only:
                raise InvalidInputError(name, "is read-only: set it at start-up")
        stance = {"ankle_distance", "body_roll", "body_pitch", "body_yaw", "feet", "support",
                  "other_foot_yaw"}
        if stance.intersection(changed):
            rpy = tuple(float(getattr(settings, n)) if n in changed else self.torso_rpy[i]
                        for i, n in enumerate(("body_roll", "body_pitch", "body_yaw")))
            try:
                self._trial(self._accepted_target, rpy, self._stance_from(settings, changed)[0])
            except InvalidInputError as exc:
                names = [n for n in changed if self._COMMAND_PARAMETERS.get(n) == exc.field.split(".")[0]]
                raise InvalidInputError(names[0] if names else sorted(stance.intersection(changed))[0],
                                        f"refused by the solver: {exc}") from exc

    def _stance_from(self, settings: ComIkSettings, changed: list[str]) -> tuple[StanceCommand, np.ndarray]:
        """The stance in force with the changed stance parameters applied, and the shift of
        W that a support change brings (see :meth:`StanceCommand.with_support`)."""
        stance, shift = self.stance, np.zeros(3)
        if "support" in changed:
            stance, shift = stance.with_support(settings.support, field="support")
        if "ankle_distance" in changed:
            stance = stance.with_distance(settings.ankle_distance)
        if "feet" in changed:
            stance = replace(stance, feet=choice(settings.feet, FEET_MODES, "feet"))
        if "other_foot_yaw" in changed:
            stance = replace(stance, other_foot_yaw=float(settings.other_foot_yaw))
        return stance, shift

    def apply_settings(self, settings: ComIkSettings) -> list[str]:
        """Take on ``settings`` (checked by :meth:`check_settings`) from the next tick on.

        Returns the names of the parameters that changed. A changed tolerance rebuilds the
        solver; a changed ``ankle_distance``, ``body_*`` or ``target_com_*`` replaces that
        value (that coordinate) of the command in force.
        """
        from ..solver import ComIkSolver  # noqa: PLC0415

        changed = self._changed(settings)
        if changed:
            self._cancel()  # solved under the old settings: not wanted any more
        old, self.settings = self.settings, settings
        if settings.tolerance != old.tolerance:
            self.solver = ComIkSolver(model=settings.model, tolerance=settings.tolerance,
                                      hip_yaw_pitch=settings.hip_yaw_pitch)
        # Each parameter set replaces its own coordinate of the command in force (which the
        # command topics may have changed since), not the whole command.
        rpy = list(self.torso_rpy)
        for i, name in enumerate(("body_roll", "body_pitch", "body_yaw")):
            if name in changed:
                rpy[i] = float(getattr(settings, name))
        self.torso_rpy = tuple(rpy)
        self.stance, shift = self._stance_from(settings, changed)
        target = self.target.copy() + shift
        for i, name in enumerate(("target_com_x", "target_com_y", "target_com_z")):
            if name in changed:
                target[i] = float(getattr(settings, name))
        self.target = target
        self._final_key = None  # the next tick solves again under the new settings
        self.follower.solver = self.solver
        self.follower.limits = settings.motion_limits()
        if "motion" in changed:
            self.follower = MotionFollower(self.solver, settings.motion_limits(), 1.0 / settings.rate)
        return changed

    # --- commands -------------------------------------------------------------------------

    @property
    def ankle_distance(self) -> float:
        """m between the ankles on the ground (the stance's)."""
        return self.stance.ankle_distance

    def _request(self, target, rpy, stance: StanceCommand) -> dict:
        """The solver's keywords for a command (planted mode: roll and pitch only)."""
        keywords = {"com": target, "torso_rpy": rpy[:2] if stance.feet == "planted" else rpy,
                    **stance.solver_keywords()}
        return keywords

    def _trial(self, target, rpy, stance: StanceCommand):
        """One solver pass, just to learn whether the solver accepts this stance."""
        return self.solver.solve(**self._request(target, rpy, stance),
                                 initial=self.last_result, upper_body=self.upper_body or None,
                                 max_iterations=1)

    @staticmethod
    def _solver_failure(topic: str, exc: Exception) -> InvalidInputError:
        return InvalidInputError(_TOPIC_FIELDS[topic],
                                 f"the solver failed on it ({type(exc).__name__}: {exc})")

    def _reject(self, topic: str, exc: InvalidInputError) -> Rejection:
        field = exc.field if exc.field.startswith(topic + ".") else _TOPIC_FIELDS[topic]
        message = str(exc)
        prefix = f"{exc.field}: "
        if message.startswith(prefix):
            message = message[len(prefix):]
        self.input_error = Rejection(topic, field, message, self._clock())
        return self.input_error

    def _accepted(self, topic: str = "target_com") -> None:
        self.input_error = None
        self._last_topic = topic

    def _command_stance(self, topic: str, build) -> Rejection | None:
        """Take the stance ``build()`` returns, as (stance, shift of W), once the solver accepts
        it at the current target; refused (and nothing changed) otherwise."""
        try:
            stance, shift = build()
            if stance != self.stance:
                self._trial(self._accepted_target + shift, self.torso_rpy, stance)
        except InvalidInputError as exc:
            return self._reject(topic, exc)
        except Exception as exc:  # noqa: BLE001  a solver error must not escape a callback
            return self._reject(topic, self._solver_failure(topic, exc))
        self.stance, self.target = stance, self.target + shift
        self._accepted(topic)
        return None

    def command_support(self, text: str) -> Rejection | None:
        """Which feet bear weight, from ``~/support`` (``double``, ``left``, ``right``).

        W's origin is the support ankle: switching to or from right support re-expresses the
        target and the other ankle, so the COM stays where it is on the ground.
        """
        def build():
            stance = self.stance
            if self.settings.motion == "smooth" and stance.other_ankle[2] != 0.0 \
                    and str(text).strip().lower() == "double":
                # smooth motion lands the swing foot below where it is, then shifts the weight
                stance = replace(stance, other_ankle=(stance.other_ankle[0], stance.other_ankle[1], 0.0))
            return stance.with_support(text)

        return self._command_stance("support", build)

    def command_other_ankle(self, frame_id: str, point: Sequence[float]) -> Rejection | None:
        """Where the other ankle goes, from ``~/other_ankle`` (frame ``support``): a step
        stance in double support, the swing foot in single support."""
        return self._command_stance(
            "other_ankle", lambda: (self.stance.with_other_ankle(frame_id, point), np.zeros(3)))

    def command_ankle_distance(self, value: float) -> Rejection | None:
        """An ankle distance from ``~/ankle_distance`` (ankles side by side); None when accepted."""
        def build():
            distance = validate_ankle_distance(value, self.settings.min_ankle_distance,
                                               self.settings.max_ankle_distance)
            return self.stance.with_distance(distance), np.zeros(3)

        return self._command_stance("ankle_distance", build)

    def command_target(self, frame_id: str, point: Sequence[float]) -> Rejection | None:
        """A COM target from ``~/target_com``; None when accepted."""
        try:
            target = target_in_support(frame_id, point, self.ankle_distance)
        except InvalidInputError as exc:
            return self._reject("target_com", exc)
        self.target = target
        self._accepted()
        return None

    def command_orientation(self, frame_id: str, quaternion: Sequence[float]) -> Rejection | None:
        """A torso orientation from ``~/body_orientation``; None when accepted."""
        try:
            rpy = orientation_to_rpy(frame_id, quaternion, self.settings.quaternion_tolerance)
            if rpy != self.torso_rpy:  # a repeat needs no new feasibility check
                self._trial(self._accepted_target, rpy, self.stance)
        except InvalidInputError as exc:
            return self._reject("body_orientation", exc)
        except Exception as exc:  # noqa: BLE001  a solver error must not escape a callback
            return self._reject("body_orientation", self._solver_failure("body_orientation", exc))
        self.torso_rpy = rpy
        self._accepted("body_orientation")
        return None

    def measured_joint_state(self, names: Sequence[str], positions: Sequence[float],
                             velocities: Sequence[float] = (), efforts: Sequence[float] = (),
                             ) -> tuple[Rejection | None, tuple[str, ...]]:
        """A measured JointState; returns (rejection or None, names ignored as unknown)."""
        try:
            reading = read_joint_state(names, positions, velocities, efforts, ALL_JOINT_NAMES)
        except InvalidInputError as exc:
            message = str(exc)[len(exc.field) + 2:]
            self.joint_state_error = Rejection("joint_states", exc.field, message, self._clock())
            return self.joint_state_error, ()
        for name, value in reading.positions.items():
            if name in UPPER_BODY_JOINT_NAMES:
                self.upper_body[name] = value
            else:
                self.measured_legs[name] = value
        self.ignored_joint_names.update(reading.unknown_names)
        return None, reading.unknown_names

    # --- the tick -------------------------------------------------------------------------

    def _command_key(self) -> tuple:
        """What the solution depends on; arm/head angles quantised to UPPER_BODY_RESOLUTION."""
        upper = tuple(sorted((n, round(v / UPPER_BODY_RESOLUTION)) for n, v in self.upper_body.items()))
        return (tuple(self.target.tolist()), self.torso_rpy, self.stance, upper)

    @property
    def pending_ticks(self) -> int:
        """Ticks the cold solve in progress has ended without an answer (0: none in progress)."""
        return self._job.ticks if self._job is not None else 0

    @property
    def reference(self):
        """Smooth motion: the reference now (``ReferencePoint``), None before the first tick or
        in direct mode."""
        if self.settings.motion != "smooth" or not self.follower.started:
            return None
        return self.follower.reference

    def _start_point(self) -> np.ndarray:
        """Where the reference starts: the COM of the measured posture when every leg joint
        has been measured, else the command's target."""
        from ..kinematics.forward_kinematics import com_in_support  # noqa: PLC0415

        if self.settings.feedback and all(n in self.measured_legs for n in LEG_JOINT_NAMES):
            q = {**{n: 0.0 for n in UPPER_BODY_JOINT_NAMES}, **self.upper_body, **self.measured_legs}
            com = com_in_support(self.model, q)
            if np.all(np.isfinite(com)):
                return com
        return self.target.copy()

    def _tick_smooth(self) -> TickOutput:
        """Smooth motion: plan to a new command from the reference state now, advance the
        reference by one tick and solve its IK warm-started within the tick's budget."""
        s, follower = self.settings, self.follower
        started = time.perf_counter()
        upper = dict(self.upper_body) or None
        initial = self.last_result
        if initial is None and s.feedback and all(n in self.measured_legs for n in LEG_JOINT_NAMES):
            initial = {n: self.measured_legs[n] for n in LEG_JOINT_NAMES}
        measured = all(n in self.measured_legs for n in LEG_JOINT_NAMES)
        tracking = self.tracking_error() if s.feedback else None
        self._off_reference = self._off_reference + 1 if tracking is not None and tracking > REANCHOR_TRACKING else 0
        if self._off_reference >= REANCHOR_TICKS:
            self.follower = follower = MotionFollower(self.solver, s.motion_limits(), 1.0 / s.rate)
            self._off_reference, self.reanchored = 0, self.reanchored + 1
            initial = {n: self.measured_legs[n] for n in LEG_JOINT_NAMES}
        if not follower.started and s.feedback and not measured:
            # the reference starts where the robot stands: nothing is commanded before that is known
            return TickOutput(self, None, time.perf_counter() - started)
        try:
            if not follower.started:
                follower.start(self._start_point(), self.torso_rpy, self.stance)
            if follower.wants(self.target, self.torso_rpy, self.stance):
                follower.plan(self.target, self.torso_rpy, self.stance, initial, upper)
                self._good_command = (self.torso_rpy, self.stance)
                self._accepted_target = self.target.copy()
        except InvalidInputError as exc:
            self._refuse_motion(exc)
        except Exception as exc:  # noqa: BLE001  a planner error must not stop the node
            self._refuse_motion(self._solver_failure(self._last_topic, exc))
        if not follower.started:
            self._solving = time.perf_counter() - started
            return TickOutput(self, None, self._solving)
        ref = follower.advance()
        from ..motion.path_ik import solver_request  # noqa: PLC0415

        try:
            result = self.solver.solve(com=tuple(float(v) for v in ref.com), initial=initial, upper_body=upper,
                                       max_iterations=s.max_passes_per_tick, time_budget=s.time_budget_per_tick,
                                       **solver_request(ref.stance, ref.torso_rpy))
        except Exception as exc:  # noqa: BLE001
            self.last_solve_error = f"solver failed: {type(exc).__name__}: {exc}"
            return TickOutput(self, None, time.perf_counter() - started)
        self.last_solve_error = None
        self.passes_since_command += int(result.iterations)
        self.solver_status = _status_of(result)
        if self.solver_status == "converged" and self._unreachable_goal() is not None:
            self.solver_status = "unreachable"  # the reference is on its way to the closest COM
        self.last_result = result
        self.joint_positions = dict(result.joint_positions)
        self.com = np.asarray(result.com, dtype=float).copy()
        return TickOutput(self, result, time.perf_counter() - started)

    def _refuse_motion(self, exc: InvalidInputError) -> None:
        """A command the planner refused: back to the command the motion in force goes to."""
        topic = self._last_topic
        message = str(exc)
        if message.startswith(f"{exc.field}: "):
            message = message[len(exc.field) + 2:]
        self._reject(topic, InvalidInputError(_TOPIC_FIELDS[topic], message))
        self.torso_rpy, self.stance = self._good_command
        self.target = self._accepted_target.copy()
        if self.follower.goal is not None:
            self.target = self.follower.goal[0].copy()

    def tick(self) -> TickOutput:
        """Smooth motion (``motion`` = smooth): see :meth:`_tick_smooth`. Direct: solve the current command (warm start, per-tick budget) and report.

        A final answer (converged, or unreachable) is held without solving again until
        the command, a parameter or the measured arm/head angles change. A target that
        needs more passes than one tick allows keeps converging over the next ticks
        ("max_iterations"). The unreachable verdict and its posture are ``solve()``'s for
        the request: a warm-started solve that ends unreachable is the solver's cold
        re-solve, and should a warm chain stop gaining (less than STALL_IMPROVEMENT over a
        tick, or STALL_GAIN over STALL_TICKS ticks far from the tolerance) the request is
        solved cold. No tick solves for longer than its time budget (up to the end of the
        solver's pass in the paper's mode, of the posture it looks at in the stance modes):
        a cold solve that needs more runs on in the next ticks' slices
        (``sliced_solve``), while the last posture is held with status "max_iterations";
        a new command or parameter cancels it.
        """
        if self.settings.motion == "smooth":
            return self._tick_smooth()
        key = self._command_key()
        if self._job is not None and self._job.key[:3] != key[:3]:
            self._cancel()  # a new command: the answer to the old one is not wanted any more
        if self._job is None and self._final_key is not None and key == self._final_key:
            return TickOutput(self)
        clock = self._solve_clock
        end = clock() + self.settings.time_budget_per_tick
        self._solving = 0.0
        out = self._solve_here(key) if self._job is None else None
        if out is None:  # a cold solve, on the worker, with what is left of the budget
            left = end - clock()
            started = time.perf_counter()
            ended = left > 0.0 and self._runner.run(left)
            self._solving += time.perf_counter() - started
            if ended:
                job, self._job = self._job, None
                try:
                    result = self._runner.result()
                except Exception as exc:  # noqa: BLE001  a solver error must not stop the node
                    out = self._failed(job.target, exc)
                else:
                    out = self._record(job.key, job.new_command, result)
            else:
                out = self._pending()
        out.solve_time = self._solving
        return out

    def _solve_here(self, key: tuple) -> TickOutput | None:
        """This tick's warm-started solve, on this thread, within the per-tick budget. None
        when the verdict is left to a cold solve (started, see :meth:`_start_cold`)."""
        s = self.settings
        initial = self.last_result
        # A new command, not merely moved arms (measured arm angles jitter on a physical robot;
        # counting afresh on every jitter would never let a verdict form).
        new_command = self._solving_key is None or key[:3] != self._solving_key[:3]
        if new_command and initial is not None and _status_of(initial) != "converged":
            # A solve that ended at a limit leaves a poor Broyden estimate behind: start the
            # new command from that posture, with fresh solver state.
            initial = dict(initial.joint_positions)
        if initial is None and s.feedback and all(n in self.measured_legs for n in LEG_JOINT_NAMES):
            initial = {n: self.measured_legs[n] for n in LEG_JOINT_NAMES}
        self.last_solve_error = None
        target = self.target.copy()
        keywords = dict(self._request(target, self.torso_rpy, self.stance), initial=initial,
                        upper_body=dict(self.upper_body) or None,
                        max_iterations=s.max_passes_per_tick, time_budget=s.time_budget_per_tick)
        solve = self.solver.solve
        started = time.perf_counter()
        try:
            # stopped at its first checkpoint: only a part without deadline has any, here the
            # solver's cold re-solve after a stall, which is solve() of the request
            ended, result = call_within(lambda checkpoint: solve(**keywords, checkpoint=checkpoint),
                                        0.0, self._solve_clock)
        except Exception as exc:  # noqa: BLE001  a solver error must not stop the node
            return self._failed(target, exc)
        finally:
            self._solving += time.perf_counter() - started
        if not ended:
            self._start_cold(key, new_command)
            return None
        status = _status_of(result)
        if initial is not None and not new_command and self._stalled(result):
            self.passes_since_command += int(result.iterations)
            self._start_cold(key, False)
            return None
        out = self._record(key, new_command, result)
        if initial is None and status == "unreachable" and self.last_result is result:
            # a cold solve cut short by the tick's budget may have skipped a restart: serve
            # its posture, but the verdict is solve()'s
            self._start_cold(key, False)
            return None
        return out

    def _start_cold(self, key: tuple, new_command: bool) -> None:
        """Hand ``solve()`` of the current command (no warm start, the solver's own pass
        budget, no deadline) to the worker; it runs in the next slices."""
        target = self.target.copy()
        keywords = dict(self._request(target, self.torso_rpy, self.stance),
                        upper_body=dict(self.upper_body) or None)  # a copy: joint_states go on arriving
        solve = self.solver.solve  # not self: the worker thread must not keep the controller alive
        self._runner.start(lambda checkpoint: solve(**keywords, checkpoint=checkpoint))
        self._job = _Job(key, target, new_command)

    def _stalled(self, result) -> bool:
        """Whether a warm result shows this command's chain no longer gaining."""
        recent = self._recent_errors
        if _status_of(result) != "max_iterations" or not recent:
            return False
        error = float(result.com_error)
        crawling = (len(recent) >= STALL_TICKS and error - STALL_GAIN > self.settings.tolerance
                    and recent[-STALL_TICKS] - error < STALL_GAIN)
        return recent[-1] - error < STALL_IMPROVEMENT or crawling

    def _pending(self) -> TickOutput:
        """The tick ends with the cold solve unfinished: the last posture is held, not final."""
        self._job.ticks += 1
        self.solver_status = "max_iterations" if self.last_result is not None else "none"
        self._final_key = None
        return TickOutput(self)

    def _failed(self, target: np.ndarray, exc: Exception) -> TickOutput:
        """The solver raised on ``target``. Orientation and ankle distance were
        solver-checked on arrival: a new target that makes it fail is rejected like invalid
        input (the accepted one is solved from the next tick on); else the error is shown."""
        if not np.array_equal(target, self._accepted_target):
            if not isinstance(exc, InvalidInputError):
                exc = self._solver_failure("target_com", exc)
            self._reject("target_com", exc)
            self.target = self._accepted_target.copy()
        else:
            self.last_solve_error = f"solver failed: {type(exc).__name__}: {exc}"
        return TickOutput(self)

    def _record(self, key: tuple, new_command: bool, result) -> TickOutput:
        """Serve a finished solve of command ``key`` (unless its support margin is too small)."""
        s = self.settings
        if new_command:  # start counting afresh
            self._solving_key, self.passes_since_command, self._recent_errors = key, 0, []
        status = _status_of(result)
        margin = self._margin(result)
        if margin is not None and margin < s.min_support_margin and self.joint_positions is not None:
            return self._refuse_unstable(float(margin))
        self.passes_since_command += int(result.iterations)
        self._recent_errors = (self._recent_errors + [float(result.com_error)])[-STALL_TICKS:]
        self.solver_status = status
        self._final_key = key if status in ("converged", "unreachable") else None
        self.last_result = result
        self.joint_positions = dict(result.joint_positions)
        self.com = np.asarray(result.com, dtype=float).copy()
        self._accepted_target = self.target.copy()
        self._good_command = (self.torso_rpy, self.stance)
        self.refused_margin = None
        return TickOutput(self, result)

    def _cancel(self) -> None:
        """Drop the cold solve in progress (its thread unwinds before this returns)."""
        if self._job is not None:
            self._runner.cancel()
            self._job = None

    def close(self) -> None:
        """End any solve in progress and the solver's thread (the node does on shutdown)."""
        self._job = None
        self._runner.close()

    def _margin(self, result) -> float | None:
        """The static stability margin (m) of a result, checked every tick: with planted feet
        from the stance's own polygon (the feet's yaws are fixed; kept per stance), else the
        result's (free feet: the polygon turns with the solved foot yaws)."""
        stance = self.stance
        if stance.feet != "planted":
            return getattr(result, "support_margin", None)
        polygon = self._polygons.get(stance)
        if polygon is None:
            polygon = self._polygons[stance] = planted_stance_polygon(
                stance.support, stance.other_ankle, stance.other_foot_yaw, self.settings.model)
        return signed_distance(result.com, polygon)

    def _refuse_unstable(self, margin: float) -> TickOutput:
        """The command's posture is below ``min_support_margin``: refuse the command that led
        to it (back to the last good one) and keep serving the last good posture."""
        minimum = self.settings.min_support_margin
        where = (f"{-1000.0 * margin:.1f} mm outside" if margin < 0
                 else f"only {1000.0 * margin:.1f} mm inside")
        topic = self._last_topic
        self._reject(topic, InvalidInputError(
            _TOPIC_FIELDS[topic], f"the solved posture puts the COM projection {where} the support "
                                  f"polygon, below min_support_margin ({1000.0 * minimum:.1f} mm)"))
        self.refused_margin = margin
        self.target = self._accepted_target.copy()
        self.torso_rpy, self.stance = self._good_command
        self._final_key = self._command_key() if self.solver_status in ("converged", "unreachable") else None
        return TickOutput(self)

    # --- status ---------------------------------------------------------------------------

    def tracking_error(self) -> float | None:
        """Largest |measured − commanded| leg angle (rad), when both are known."""
        if self.joint_positions is None or not all(n in self.measured_legs for n in LEG_JOINT_NAMES):
            return None
        return max(abs(self.measured_legs[n] - self.joint_positions[n]) for n in LEG_JOINT_NAMES)

    def status(self, result=None, solve_time: float | None = None) -> StatusReport:
        """The diagnostic of the current state (``result``: this tick's solver result,
        ``solve_time``: s this tick spent solving).

        While a solve is pending the held posture is reported against the command in
        force: status ``max_iterations``, its COM error to the current target, no binding
        joint or reason (those of the last answer may be another command's).
        """
        r = result if result is not None else self.last_result
        values: list[tuple[str, str]] = []
        pending = self.pending_ticks
        if solve_time is None:
            solve_time = float(result.solve_time) if result is not None else 0.0
        if r is not None:
            solver_status = self.solver_status
            held = pending > 0 and self.com is not None
            com_error = float(np.linalg.norm(self.target - self.com)) if held else float(r.com_error)
            com_error_mm = 1000.0 * com_error
            values += [
                ("status", solver_status),
                ("com_error_mm", f"{com_error_mm:.4f}"),
                ("passes", str(int(r.iterations) if result is not None else 0)),
                ("passes_since_command", str(self.passes_since_command)),
                ("pending_ticks", str(pending)),
                ("solve_time_ms", f"{1000.0 * solve_time:.4f}"),
                ("com", _fmt(self.com if self.com is not None else r.com)),
                ("binding_joint", "" if held else (self._unreachable_goal() or r).binding_joint or ""),
                ("reason", "" if held else self.solver_reason or ""),
                ("foot_yaw", _fmt(r.foot_yaw)),
                ("solved_torso_rpy", _fmt(getattr(r, "torso_rpy", self.torso_rpy))),
            ]
            margin = getattr(r, "support_margin", None)
            if margin is not None:
                values.append(("support_margin_mm", f"{1000.0 * float(margin):.2f}"))
        else:
            solver_status, margin = "none", None
            values.append(("status", solver_status))
        values += [
            ("target", _fmt(self.target)),
            ("frame_id", SUPPORT_FRAME),
            ("torso_rpy", _fmt(self.torso_rpy)),
            ("ankle_distance", f"{self.ankle_distance:.4f}"),
            ("feet", self.stance.feet),
            ("support", self.stance.support),
            ("other_ankle", _fmt(self.stance.other_ankle)),
            ("min_support_margin_mm", f"{1000.0 * self.settings.min_support_margin:.2f}"),
            ("tolerance_mm", f"{1000.0 * self.settings.tolerance:.4f}"),
            ("model", self.settings.model),
        ]
        if self.settings.feedback:
            tracking = self.tracking_error()
            values.append(("tracking_error_rad", "" if tracking is None else f"{tracking:.5f}"))
        if self.ignored_joint_names:
            values.append(("ignored_joint_names", ", ".join(sorted(self.ignored_joint_names))))
        reference = self.reference
        if reference is not None:
            follower = self.follower
            values += [("motion", "moving" if follower.moving else "settled"),
                       ("time_left_s", f"{follower.time_left:.3f}"),
                       ("com_reference", _fmt(reference.com)), ("zmp", _fmt(reference.zmp)),
                       ("reference_support", reference.stance.support),
                       ("reference_restarts", str(self.reanchored)),
                       ("motion_segment", f"{reference.segment + 1}/{len(follower.motion.segments)} "
                                          f"{follower.motion.segments[reference.segment].kind}")]

        now = self._clock()
        js_error = self.joint_state_error
        if js_error is not None and now - js_error.time > JOINT_STATE_ERROR_HOLD:
            self.joint_state_error = js_error = None
        rejection = self.input_error or js_error
        if rejection is not None:
            values += [("rejected_topic", rejection.topic), ("rejected_field", rejection.field),
                       ("rejected_reason", rejection.message)]

        if self.last_solve_error is not None:
            level, message = ERROR, self.last_solve_error + "; keeping the last good command"
        elif rejection is not None:
            level = ERROR
            message = f"invalid input: {rejection.text}; keeping the previous command"
        elif r is None and self.settings.motion == "smooth" and self.settings.feedback \
                and not self.follower.started:
            level, message = WARN, "waiting for joint_states: the motion starts from the measured posture"
        elif r is None:
            level, message = WARN, "no solution yet"
        elif margin is not None and margin < 0.0:
            level = WARN
            message = (f"statically unstable: COM projection {-1000.0 * float(margin):.1f} mm outside "
                       f"the support polygon ({solver_status}, COM error {com_error_mm:.3f} mm)")
        elif solver_status == "converged":
            level, message = OK, f"converged: COM error {com_error_mm:.3f} mm"
        elif solver_status == "unreachable":
            level, message = WARN, f"unreachable: {self.solver_reason}"
        else:
            level = WARN
            message = (f"not yet converged: COM error {com_error_mm:.3f} mm after "
                       f"{self.passes_since_command} passes")
        if reference is not None and level < ERROR:
            message += (f"; moving ({self.follower.time_left:.2f} s left)" if self.follower.moving
                        else "; settled")
        if pending and level == WARN and r is not None:
            message += f"; solving on ({pending} ticks so far), the last posture held"
        return StatusReport(level, message, tuple(values))
