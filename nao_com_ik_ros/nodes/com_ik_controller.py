"""What the ``com_ik`` node does, without ROS: one solver tick of the command in force.

:class:`ComIkController` holds the command in force (:class:`~.com_ik_commands.ComIkCommands`:
COM target in W, torso orientation, stance), the measured head/arm angles and the last
solution. The node feeds it message fields and publishes what :meth:`ComIkController.tick`
returns.

What a tick solves is :meth:`ComIkController.tick_request`, in one place: the command in
force (``motion: direct``), or the planned motion's reference at this tick's time
(``motion: smooth``, the default: :mod:`.com_ik_motion`). Behaviour in direct mode:

* Each tick solves the tick's request warm-started from the last solution, within
  ``max_passes_per_tick`` passes and ``time_budget_per_tick`` seconds; a target that
  needs more keeps converging over the next ticks (status WARN "not yet converged").
  A solve that needs more than that in one go (the cold solve of an unreachable
  verdict) runs in slices of the same budget over the next ticks (``sliced_solve``);
  meanwhile the last posture is held. Every published posture is the solver's output:
  feasible, inside the limits, no NaN.
* A refused command (see :mod:`.com_ik_commands`) changes nothing: the previous command
  stays in force and keeps being served; the refusal is on the status for a hold time.
* An unreachable target is served with the feasible posture whose COM is closest
  (status WARN, naming the binding joint or leg). A posture whose COM projection is less
  than ``min_support_margin`` inside the support polygon is not served: the command that
  led to it is refused and the last good one restored.
* ``joint_states``: head and arm angles count in the COM (last value per joint;
  missing joints at 0 rad). Unknown names are ignored.
* :meth:`ComIkController.start` (the node's enable): with ``feedback`` (on by default)
  and measured leg angles, the measured posture's COM becomes the command and the first
  solve starts from the measured leg angles, so enabling does not move the robot; else
  the ``initial_*`` command. The status reports the tracking error (largest
  |measured − commanded| leg angle). ``feedback`` off: measured leg angles are not used.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..exceptions import InvalidInputError
from ..model import ALL_JOINT_NAMES, LEG_JOINT_NAMES
from ..solver.support_polygon import planted_stance_polygon, signed_distance
from .com_ik_commands import TOPIC_FIELDS, UPPER_BODY_RESOLUTION, ComIkCommands, Rejection
from .com_ik_motion import ComIkMotion
from .tick_output import TickOutput
from .com_ik_runtime_settings import ComIkRuntimeSettings
from .com_ik_settings import ComIkSettings
from .com_ik_status import ERROR, OK, STALE, WARN, StatusReport, status_level, status_report
from .measured_com import measured_com_in_w
from .sliced_solve import SlicedRunner, call_within
from .stance_command import StanceCommand

__all__ = ["ComIkController", "ComIkSettings", "TickOutput", "TickRequest", "Rejection",
           "StatusReport", "OK", "WARN", "ERROR", "STALE"]

STALL_IMPROVEMENT = 1e-6  #: m of COM error a tick must gain, else the request is solved cold
#: m of COM error the last STALL_TICKS ticks must gain together, far from the tolerance, else
#: the request is solved cold: a crawl along a curved limit that one tick's budget cuts short
STALL_GAIN, STALL_TICKS = 1e-4, 5


@dataclass(frozen=True)
class TickRequest:
    """What one tick solves: a COM (m, W), a torso orientation (rad) and a stance."""

    target: np.ndarray
    torso_rpy: tuple[float, float, float]
    stance: StanceCommand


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


class ComIkController(ComIkMotion, ComIkRuntimeSettings, ComIkCommands):
    """The com_ik node's state and tick, independent of ROS.

    ``clock`` (s) stamps rejections and times their hold; ``solve_clock`` (s) measures each
    tick's solving slice (tests inject fake ones). :meth:`close` ends a pending solve and
    its thread.
    """

    def __init__(self, settings: ComIkSettings | None = None, clock=time.monotonic,
                 solve_clock: Callable[[], float] = time.perf_counter) -> None:
        from ..solver import ComIkSolver  # noqa: PLC0415  (keeps this module importable alone)

        self.settings = settings = settings or ComIkSettings()
        settings.validate()
        # The solver keeps its own full pass budget for cold verdicts; each tick passes its
        # per-tick budget explicitly.
        self.solver = ComIkSolver(model=settings.model, tolerance=settings.tolerance,
                                  hip_yaw_pitch=settings.hip_yaw_pitch)
        self.model = self.solver.model
        self.hardware_id = f"nao_{settings.model}"
        self.last_result = None
        self._init_commands(clock)
        self._polygons: dict = {}  #: support polygon per planted stance
        self.joint_positions: dict[str, float] | None = None  # last good command
        self.com: np.ndarray | None = None
        self.served_margin: float | None = None  #: m, the served posture's stability margin
        self.passes_since_command = 0
        self.last_solve_error: str | None = None
        self.solver_status = "none"
        self._final_key: tuple | None = None
        self._solving_key: tuple | None = None
        #: the COM error after each of the last STALL_TICKS ticks of the current command
        self._recent_errors: list[float] = []
        self._solve_clock = solve_clock
        self._runner = SlicedRunner(solve_clock, name="com_ik-solve")
        self._job: _Job | None = None  #: the cold solve in progress over ticks
        self._solving = 0.0  #: s spent in the solver so far in this tick
        self._init_motion()
        # The initial command must describe a stance that exists: refuse to start otherwise.
        try:
            self._trial(self.target, self.torso_rpy, self.stance)
        except InvalidInputError as exc:
            param = {"com": "initial_target_com_x/y/z", "torso_rpy": "initial_body_roll/pitch/yaw"}.get(
                exc.field.split(".")[0], "initial_ankle_distance / initial_body_roll/pitch/yaw")
            raise InvalidInputError(param, f"the initial command is refused by the solver: {exc}") from exc

    @property
    def solver_reason(self) -> str:
        """The last result's explanation (worked out when asked for, not every tick); in
        smooth motion to an unreachable target, the solver's verdict on the target."""
        verdict = self._unreachable_goal()
        if verdict is not None:
            return verdict.reason
        return self.last_result.reason if self.last_result is not None else ""

    # --- starting ---------------------------------------------------------------------------

    def measured_com(self) -> np.ndarray | None:
        """The measured posture's COM (m) in W of the stance in force, None without a
        measurement of every leg joint."""
        if not all(n in self.measured_legs for n in LEG_JOINT_NAMES):
            return None
        q = {n: 0.0 for n in ALL_JOINT_NAMES}
        q.update(self.upper_body)
        q.update(self.measured_legs)
        stance = self.stance
        return measured_com_in_w(self.model, q, stance.support, stance.other_ankle)

    def start(self) -> str:
        """Begin a run from the robot as it stands (the node's enable): forget the last
        solution and take the measured posture's COM as the command (``feedback`` on and
        every leg joint measured), else the ``initial_*`` target. Returns which, in words."""
        self._cancel()
        self.last_result, self.joint_positions, self.com = None, None, None
        self._forget_tick_history()
        self.served_margin, self.solver_status, self.last_solve_error = None, "none", None
        self._final_key = self._solving_key = None
        measured = self.measured_com() if self.settings.feedback else None
        if measured is not None:
            self.target, origin = measured, "the measured posture's COM"
        else:
            self.target, origin = self.initial_target.copy(), "the initial target"
        self._accepted_target = self.target.copy()
        self._restart_motion()
        t = self.target
        return f"{origin} ({t[0]:.4f}, {t[1]:.4f}, {t[2]:.4f}) m in W"

    def stop(self) -> None:
        """End a run (the node's disable): a solve in progress is dropped."""
        self._cancel()

    # --- the tick -------------------------------------------------------------------------

    def tick_request(self) -> TickRequest:
        """What this tick solves: the command in force, or in smooth motion the reference now."""
        reference = self.reference
        if reference is not None:
            return TickRequest(np.asarray(reference.com), reference.torso_rpy, self.reference_stance())
        return TickRequest(self.target, self.torso_rpy, self.stance)

    def _command_key(self, request: TickRequest | None = None) -> tuple:
        """What the solution depends on; arm/head angles quantised to UPPER_BODY_RESOLUTION."""
        request = request or self.tick_request()
        upper = tuple(sorted((n, round(v / UPPER_BODY_RESOLUTION)) for n, v in self.upper_body.items()))
        return (tuple(request.target.tolist()), request.torso_rpy, request.stance, upper)

    @property
    def pending_ticks(self) -> int:
        """Ticks the cold solve in progress has ended without an answer (0: none in progress)."""
        return self._job.ticks if self._job is not None else 0

    def tick(self, now: float | None = None, plan: bool = True) -> TickOutput:
        """Solve the current command (warm start, per-tick budget) and report. ``now`` (s, the
        node's clock): in smooth motion the reference is the motion's at that time (None: one
        tick, 1/rate, after the last); ``plan`` False: the motion's planning does not run in
        the tick (give it its time after publishing, with ``plan_motion``).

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
        if self.smooth:
            return self._tick_smooth(now, plan)
        request = self.tick_request()
        key = self._command_key(request)
        if self._job is not None and self._job.key[:3] != key[:3]:
            self._cancel()  # a new command: the answer to the old one is not wanted any more
        if self._job is None and self._final_key is not None and key == self._final_key:
            return TickOutput(self)
        clock = self._solve_clock
        end = clock() + self.settings.time_budget_per_tick
        self._solving = 0.0
        out = self._solve_here(key, request) if self._job is None else None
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

    def _solve_here(self, key: tuple, request: TickRequest) -> TickOutput | None:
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
        target = request.target.copy()
        keywords = dict(self._request(target, request.torso_rpy, request.stance), initial=initial,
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
            self._start_cold(key, request, new_command)
            return None
        status = _status_of(result)
        if initial is not None and not new_command and self._stalled(result):
            self.passes_since_command += int(result.iterations)
            self._start_cold(key, request, False)
            return None
        out = self._record(key, new_command, result)
        if initial is None and status == "unreachable" and self.last_result is result:
            # a cold solve cut short by the tick's budget may have skipped a restart: serve
            # its posture, but the verdict is solve()'s
            self._start_cold(key, request, False)
            return None
        return out

    def _start_cold(self, key: tuple, request: TickRequest, new_command: bool) -> None:
        """Hand ``solve()`` of the tick's request (no warm start, the solver's own pass
        budget, no deadline) to the worker; it runs in the next slices."""
        target = request.target.copy()
        keywords = dict(self._request(target, request.torso_rpy, request.stance),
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
        self.served_margin = None if margin is None else float(margin)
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
        self._close_motion()

    def _margin(self, result, stance: StanceCommand | None = None) -> float | None:
        """The static stability margin (m) of a result in ``stance`` (default: the one in
        force), checked every tick: with planted feet from the stance's own polygon (the
        feet's yaws are fixed; kept per stance), else the result's (free feet: the polygon
        turns with the solved foot yaws)."""
        stance = stance or self.stance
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
            TOPIC_FIELDS[topic], f"the solved posture puts the COM projection {where} the support "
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

    def status_level(self) -> int:
        """The status's level now (cheap: nothing formatted)."""
        return status_level(self)

    def status(self, result=None, solve_time: float | None = None) -> StatusReport:
        """The diagnostic of the current state (see :func:`~.com_ik_status.status_report`)."""
        return status_report(self, result, solve_time)
