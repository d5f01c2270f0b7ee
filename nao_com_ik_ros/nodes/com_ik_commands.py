"""The command in force in com_ik, without ROS: COM target, torso orientation and stance.

:class:`ComIkCommands` (the base of :class:`~.com_ik_controller.ComIkController`) takes the
commands of the node's topics, checks each and either takes it or refuses it with a
:class:`Rejection` naming the message field; a refused command changes nothing.

* ``~/target_com``: a point in ``support`` (W) or ``r_ankle_support`` (the right ankle's
  frame in the stance in force, see :mod:`.command_validation`), finite.
* ``~/body_orientation``: a unit quaternion (normalised within ``quaternion_tolerance``) for
  which the solver takes a pass at the current target.
* ``~/support``, ``~/other_ankle``, ``~/ankle_distance``: a stance (see
  :mod:`.stance_command`) whose soles do not overlap (the two sole rectangles at their
  ankles and yaws, :func:`~nao_com_ik_ros.kinematics.sole_outline.soles_overlap`), with the
  ankle distance inside [``min_ankle_distance``, ``max_ankle_distance``], and for which the
  solver takes a pass.
* A refusal stays on the status for :data:`INPUT_ERROR_HOLD` seconds after it happened (a
  healthy node does not show an old error until the next accepted command), a malformed
  ``joint_states`` for :data:`JOINT_STATE_ERROR_HOLD` seconds.

The subclass provides ``settings``, ``solver`` and ``last_result`` (the trial pass uses
them) before :meth:`_init_commands`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..model import ALL_JOINT_NAMES, UPPER_BODY_JOINT_NAMES
from .command_validation import orientation_to_rpy, read_joint_state, target_in_support, validate_ankle_distance
from .stance_command import FEET_MODES, SUPPORT_MODES, StanceCommand, choice

INPUT_ERROR_HOLD = 1.0  #: s a refused command stays on the status after it arrived
JOINT_STATE_ERROR_HOLD = 1.0  #: s an ignored JointState stays on the status
#: rad the measured arm and head angles are held to (the COM moves ~6 µm per step): the solver
#: keeps the upper body's mass moment per angles, which a measurement's noise would miss every tick
UPPER_BODY_RESOLUTION = 1e-3

# The message field a solver-side refusal of a command is reported under.
TOPIC_FIELDS = {"target_com": "target_com.point", "body_orientation": "body_orientation.quaternion",
                "ankle_distance": "ankle_distance.data", "support": "support.data",
                "other_ankle": "other_ankle.point", "com_path": "com_path.poses"}


@dataclass(frozen=True)
class Rejection:
    """A refused input: which topic, which field, why, and when (s, the controller's clock)."""

    topic: str
    field: str
    message: str
    time: float

    @property
    def text(self) -> str:
        return f"rejected {self.field}: {self.message}"


class ComIkCommands:
    """The command in force (``target``, ``torso_rpy``, ``stance``) and the measured arm,
    head and leg angles; the command topics' handlers."""

    def _init_commands(self, clock) -> None:
        s = self.settings
        self._clock = clock
        self.initial_target = np.array([s.initial_target_com_x, s.initial_target_com_y,
                                        s.initial_target_com_z], dtype=float)
        self.target = self.initial_target.copy()
        self.torso_rpy = (float(s.initial_body_roll), float(s.initial_body_pitch),
                          float(s.initial_body_yaw))
        validate_ankle_distance(s.initial_ankle_distance, s.min_ankle_distance, s.max_ankle_distance,
                                field="initial_ankle_distance")
        self.stance = StanceCommand.from_distance(choice(s.feet, FEET_MODES, "feet"),
                                                  choice(s.initial_support, SUPPORT_MODES, "initial_support"),
                                                  s.initial_ankle_distance, s.other_foot_yaw)
        self.stance.check_soles_apart(s.model, "initial_ankle_distance")
        self.refused_margin: float | None = None  #: the margin of the last refused posture
        self._good_command = (self.torso_rpy, self.stance)  #: of the last posture served
        self._last_topic = "target_com"  #: the command topic accepted last
        self._accepted_target = self.target.copy()
        self.upper_body: dict[str, float] = {}
        self.measured_legs: dict[str, float] = {}
        self._input_error: Rejection | None = None
        self._joint_state_error: Rejection | None = None
        self.ignored_joint_names: set[str] = set()

    # --- what is in force -----------------------------------------------------------------

    @property
    def ankle_distance(self) -> float:
        """m between the ankles on the ground (the stance's)."""
        return self.stance.ankle_distance

    @property
    def accepted_stance(self) -> StanceCommand:
        """The stance of the last posture served: the one com_ik publishes on ``~/stance``
        and the measured COM is expressed in. A stance command becomes it with its first
        posture (one below ``min_support_margin`` is refused and never does)."""
        return self._good_command[1]

    def _held(self, name: str, hold: float) -> Rejection | None:
        """The rejection in attribute ``name`` while within ``hold`` s of its time; dropped after."""
        error = getattr(self, name)
        if error is not None and self._clock() - error.time > hold:
            setattr(self, name, None)
            return None
        return error

    @property
    def input_error(self) -> Rejection | None:
        """The last refused command while within :data:`INPUT_ERROR_HOLD`, else None."""
        return self._held("_input_error", INPUT_ERROR_HOLD)

    @property
    def joint_state_error(self) -> Rejection | None:
        """The last malformed joint_states while within :data:`JOINT_STATE_ERROR_HOLD`."""
        return self._held("_joint_state_error", JOINT_STATE_ERROR_HOLD)

    # --- checks ----------------------------------------------------------------------------

    def _request(self, target, rpy, stance: StanceCommand) -> dict:
        """The solver's keywords for a command (planted mode: roll and pitch only)."""
        return {"com": target, "torso_rpy": rpy[:2] if stance.feet == "planted" else rpy,
                **stance.solver_keywords()}

    def _trial(self, target, rpy, stance: StanceCommand):
        """One solver pass, just to learn whether the solver accepts this stance."""
        return self.solver.solve(**self._request(target, rpy, stance),
                                 initial=self.last_result, upper_body=self.upper_body or None,
                                 max_iterations=1)

    @staticmethod
    def _solver_failure(topic: str, exc: Exception) -> InvalidInputError:
        return InvalidInputError(TOPIC_FIELDS[topic],
                                 f"the solver failed on it ({type(exc).__name__}: {exc})")

    def _reject(self, topic: str, exc: InvalidInputError) -> Rejection:
        field = exc.field if exc.field.startswith(topic + ".") else TOPIC_FIELDS[topic]
        message = str(exc)
        prefix = f"{exc.field}: "
        if message.startswith(prefix):
            message = message[len(prefix):]
        self._input_error = Rejection(topic, field, message, self._clock())
        return self._input_error

    def _accepted(self, topic: str = "target_com") -> None:
        self._last_topic = topic

    def _command_stance(self, topic: str, build) -> Rejection | None:
        """Take the stance ``build()`` returns, as (stance, shift of W), once its soles are
        apart and the solver accepts it at the current target; refused (and nothing
        changed) otherwise."""
        try:
            stance, shift = build()
            if stance != self.stance:
                stance.check_soles_apart(self.settings.model, TOPIC_FIELDS[topic])
                self._trial(self._accepted_target + shift, self.torso_rpy, stance)
        except InvalidInputError as exc:
            return self._reject(topic, exc)
        except Exception as exc:  # noqa: BLE001  a solver error must not escape a callback
            return self._reject(topic, self._solver_failure(topic, exc))
        self.stance, self.target = stance, self.target + shift
        self._accepted(topic)
        return None

    # --- the command topics ----------------------------------------------------------------

    def command_support(self, text: str) -> Rejection | None:
        """Which feet bear weight, from ``~/support`` (``double``, ``left``, ``right``).

        W's origin is the support ankle: switching to or from right support re-expresses the
        target and the other ankle, so the COM stays where it is on the ground.
        """
        return self._command_stance("support",
                                    lambda: self.landing_stance(self.stance, text).with_support(text))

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
        """A COM target from ``~/target_com``; None when accepted. A point in
        ``r_ankle_support`` is taken relative to the right ankle of the stance in force."""
        try:
            target = target_in_support(frame_id, point, self.stance.right_ankle)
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
            self._joint_state_error = Rejection("joint_states", exc.field, message, self._clock())
            return self._joint_state_error, ()
        for name, value in reading.positions.items():
            if name in UPPER_BODY_JOINT_NAMES:
                self.upper_body[name] = round(value / UPPER_BODY_RESOLUTION) * UPPER_BODY_RESOLUTION
            else:
                self.measured_legs[name] = value
        self.ignored_joint_names.update(reading.unknown_names)
        return None, reading.unknown_names

    def _stance_with(self, feet: str, other_foot_yaw: float) -> StanceCommand:
        """The stance in force with the ``feet`` / ``other_foot_yaw`` parameters' values."""
        return replace(self.stance, feet=choice(feet, FEET_MODES, "feet"),
                       other_foot_yaw=float(other_foot_yaw))
