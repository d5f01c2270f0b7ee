"""com_ik's smooth motion (``motion: smooth``), without ROS: each tick advances a planned
reference by 1/rate and solves its IK warm-started.

:class:`ComIkMotion` is a part of :class:`~.com_ik_controller.ComIkController`. A command
that differs from the one the plan goes to (target, torso orientation, stance) is planned
from the reference state now (:class:`~.motion_follower.MotionFollower`): a ZMP- and
speed-bounded COM motion, or a sequenced support change or step. A command the planner
refuses (a target too near the polygon's edge, a weight shift the stance cannot hold) is
refused like bad input, and the motion in force goes on. An unreachable target: the motion
goes to the closest feasible COM, and the status says unreachable, with the solver's reason.

The reference starts at the measured posture's COM (with ``feedback``; nothing is
commanded until every leg joint has been measured), and starts again from it when the
measured legs stay far from the command (``REANCHOR_*``: the robot was set down, reset or
stood up again).
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..model import LEG_JOINT_NAMES
from ..motion.path_ik import solver_request
from .com_ik_commands import TOPIC_FIELDS, Rejection
from .command_validation import orientation_to_rpy, target_in_support
from .motion_follower import MotionFollower
from .stance_command import StanceCommand
from .tick_output import TickOutput

#: a measured leg angle this far (rad) from the command for REANCHOR_TICKS ticks while the
#: reference stands still: the robot is not where the reference is, which starts again from
#: the measured posture
REANCHOR_TRACKING, REANCHOR_TICKS = 0.15, 5
#: ticks the reference may advance at most in one tick (a node held up longer slows the
#: motion rather than jumping it); ticks this much shorter than 1/rate keep the velocities
MAX_ADVANCE_TICKS, MIN_VELOCITY_INTERVAL = 5.0, 0.5
#: s of a tick its solve and the planning may take together where the planning runs in the
#: tick (``tick(plan=True)``; the planning gets at least MIN_PLANNING_SLICE)
PLANNING_TICK_WORK, MIN_PLANNING_SLICE = 1.5e-3, 2e-4
#: of the tick period the node's tick and, once its command is out, the planning take
#: together on the wall clock (on sim time, PLANNING_TICK_WORK)
PLANNING_SHARE = 0.4
PLANNED_ZMP_SAMPLES = 20  #: points of the planned ZMP's path the markers draw


def command_velocities(previous, positions, interval: float, model) -> dict[str, float]:
    """rad/s of each leg joint from the last tick's command to this one's, ``interval`` s
    apart (zero without a last one, and all zero where a joint would outrun its limit: a
    jump, not a motion)."""
    if previous is None or not interval > 0.0:
        return {n: 0.0 for n in LEG_JOINT_NAMES}
    velocities = {n: (positions[n] - previous[n]) / interval for n in LEG_JOINT_NAMES}
    if any(abs(v) > model.joints[n].velocity for n, v in velocities.items()):
        return {n: 0.0 for n in LEG_JOINT_NAMES}
    return velocities


def _status_of(result) -> str:
    return str(getattr(result.status, "value", result.status))


class ComIkMotion:
    """The smooth-motion part of the com_ik controller (state set up by :meth:`_init_motion`)."""

    def _init_motion(self) -> None:
        self._init_motion_follower()
        self._off_reference = 0  #: ticks the measured legs have been far from the command
        self.reanchored = 0  #: times the reference started again from the measured posture
        self._forget_tick_history()

    def _forget_tick_history(self) -> None:
        """Start the joint velocities and the reference's clock afresh (no last tick)."""
        #: smooth motion: rad/s of the leg joints along the reference (published with the
        #: command, so a servo can carry it on while a command is late); None in direct mode
        self.joint_velocities: dict[str, float] | None = None
        #: the previous tick's command and its time (s, the node's clock)
        self._last_tick: tuple[dict[str, float], float] | None = None
        self._last_tick_time: float | None = None  #: s (node's clock) of the last smooth tick

    @property
    def smooth(self) -> bool:
        return self.settings.motion == "smooth"

    @property
    def reference(self):
        """The motion's reference now (``ReferencePoint``); None in direct mode or before the
        motion has started."""
        if not self.smooth or not self.follower.started:
            return None
        return self.follower.reference

    @property
    def planned_zmp(self):
        """The planned ZMP (k×2, m, W's ground plane) from now to the end of the current
        segment, where a motion runs (the markers draw it); None otherwise."""
        reference, motion, now = self.reference, self.follower.motion, self.follower.time
        if reference is None or motion is None or now >= motion.duration:
            return None
        end = min(motion.duration, float(motion.starts[reference.segment + 1]))
        points = [motion.at(t) for t in np.linspace(now, end, PLANNED_ZMP_SAMPLES)]
        return np.array([p.zmp[:2] for p in points if p.segment == reference.segment])

    @property
    def accepted_stance(self) -> StanceCommand:
        """In smooth motion the stance of the reference's segment now (the simulator follows
        it: which feet bear weight, where W is), else the commands' own."""
        if self.reference is None:
            return super().accepted_stance
        spec = self.follower.motion.segments[self.follower.reference.segment].stance
        return StanceCommand(spec.feet, spec.support, tuple(spec.other_ankle), spec.other_foot_yaw)

    def reference_stance(self) -> StanceCommand:
        """The stance the reference is in now (the swing foot where it is on its way)."""
        spec = self.follower.reference.stance
        return StanceCommand(spec.feet, spec.support, tuple(spec.other_ankle), spec.other_foot_yaw)

    def _restart_motion(self) -> None:
        """Forget the plan: the next tick starts the reference from the measured posture."""
        self._init_motion_follower()

    def _init_motion_follower(self) -> None:
        from ..solver import ComIkSolver  # noqa: PLC0415

        s = self.settings
        old = getattr(self, "follower", None)
        if old is not None:
            old.close()
        # the planner's own solver: the tick solves while a planning is paused mid-solve
        solver = ComIkSolver(model=s.model, tolerance=s.tolerance, hip_yaw_pitch=s.hip_yaw_pitch)
        self.follower = MotionFollower(solver, s.motion_limits(), 1.0 / s.rate)

    def _motion_settings_changed(self, changed: list[str]) -> None:
        if "motion" in changed or "tolerance" in changed:
            self._init_motion_follower()
            self._forget_tick_history()
        self.follower.limits = self.settings.motion_limits()

    def _close_motion(self) -> None:
        self.follower.close()

    def _unreachable_goal(self):
        """The solver's result for the command's target when that is unreachable (the motion
        goes to its closest feasible COM), else None."""
        if not self.smooth or not self.follower.started:
            return None
        report = self.follower.motion.segments[-1].report
        return report.get("end_result_of_target") if report.get("retargeted") else None

    def _start_point(self) -> np.ndarray:
        """Where the reference starts: the measured posture's COM, else the command's target."""
        measured = self.measured_com() if self.settings.feedback else None
        if measured is not None and np.all(np.isfinite(measured)):
            return measured
        return self.target.copy()

    def _advance_by(self, now: float | None) -> float:
        """s the reference advances this tick: since the last tick on the node's clock (up to
        MAX_ADVANCE_TICKS ticks), one tick without a clock."""
        tick = 1.0 / self.settings.rate
        last, self._last_tick_time = self._last_tick_time, now
        if now is None or last is None:
            return tick
        return min(max(now - last, 0.0), MAX_ADVANCE_TICKS * tick)

    def _tick_smooth(self, now: float | None = None, plan: bool = True):
        """Plan to a new command from the reference state now, advance the reference to the
        tick's time and solve its IK warm-started within the tick's budget; ``plan``: then
        let the planning run (else the caller gives it its time with :meth:`plan_motion`)."""
        s = self.settings
        started = time.perf_counter()
        advance = self._advance_by(now)
        now = self.follower.time + advance if now is None else now
        previous, self._last_tick = self._last_tick, None
        upper = dict(self.upper_body) or None
        measured = all(n in self.measured_legs for n in LEG_JOINT_NAMES)
        initial = self.last_result
        if initial is None and s.feedback and measured:
            initial = {n: self.measured_legs[n] for n in LEG_JOINT_NAMES}
        tracking = self.tracking_error() if s.feedback else None
        far = tracking is not None and tracking > REANCHOR_TRACKING and not self.follower.moving
        self._off_reference = self._off_reference + 1 if far else 0
        if self._off_reference >= REANCHOR_TICKS:
            self._init_motion_follower()
            self._off_reference, self.reanchored = 0, self.reanchored + 1
            initial, previous = {n: self.measured_legs[n] for n in LEG_JOINT_NAMES}, None
        follower = self.follower
        if not follower.started and s.feedback and not measured:
            return TickOutput(self, None, time.perf_counter() - started)  # where is the robot?
        try:
            if not follower.started:
                follower.start(self._start_point(), self.torso_rpy, self.stance)
            if follower.wants(self.target, self.torso_rpy, self.stance):
                follower.request(self.target, self.torso_rpy, self.stance, initial, upper)
        except InvalidInputError as exc:
            self._refuse_motion(exc)
        except Exception as exc:  # noqa: BLE001  a planner error must not stop the node
            self._refuse_motion(self._solver_failure(self._last_topic, exc))
        if not follower.started:
            return TickOutput(self, None, time.perf_counter() - started)
        plans = follower.plans
        ref = follower.advance(advance)
        if follower.plans != plans:  # a new motion took over: its command is the good one now
            self._take_goal()
        try:
            result = self.solver.solve(com=tuple(float(v) for v in ref.com), initial=initial, upper_body=upper,
                                       max_iterations=s.max_passes_per_tick, time_budget=s.time_budget_per_tick,
                                       **solver_request(ref.stance, ref.torso_rpy))
        except Exception as exc:  # noqa: BLE001  a solver error must not stop the node
            self.last_solve_error = f"solver failed: {type(exc).__name__}: {exc}"
            return TickOutput(self, None, time.perf_counter() - started)
        self.last_solve_error = None
        self.passes_since_command += int(result.iterations)
        self.solver_status = _status_of(result)
        if self.solver_status == "converged" and self._unreachable_goal() is not None:
            self.solver_status = "unreachable"  # on its way to the closest feasible COM
        self.last_result = result
        self.served_margin = self._margin(result, self.reference_stance())
        self.joint_positions = dict(result.joint_positions)
        if previous is not None and now - previous[1] < MIN_VELOCITY_INTERVAL / s.rate:
            self._last_tick = previous  # a tick right after the last: the velocities stand
        else:
            last, interval = (None, 0.0) if previous is None else (previous[0], now - previous[1])
            self.joint_velocities = command_velocities(last, self.joint_positions, interval, self.model)
            self._last_tick = (self.joint_positions, now)
        self.com = np.asarray(result.com, dtype=float).copy()
        if plan:
            self.plan_motion(time.perf_counter() - started)
        return TickOutput(self, result, time.perf_counter() - started)

    def plan_motion(self, elapsed: float, share_of_period: bool = False) -> None:
        """Let the planning of the newest command run after a tick that took ``elapsed`` s,
        for what is left of PLANNING_SHARE of the period (``share_of_period``: a node on the
        wall clock) or of PLANNING_TICK_WORK (a tick that plans itself, or sim time, where the
        wall-clock period is not known); at least MIN_PLANNING_SLICE, to the end of the step
        in progress. A node calls it once a tick's command is out, so the planning fills the
        time until the next tick instead of delaying the command. A command the planner
        refuses is refused here."""
        if not self.smooth or not self.follower.started:
            return
        budget = PLANNING_SHARE / self.settings.rate if share_of_period else PLANNING_TICK_WORK
        refusal = self.follower.work(max(MIN_PLANNING_SLICE, budget - elapsed))
        if refusal is not None:
            self._refuse_motion(refusal if isinstance(refusal, InvalidInputError)
                                else self._solver_failure(self._last_topic, refusal))

    def _take_goal(self) -> None:
        target, rpy, spec = self.follower.goal
        self._accepted_target = np.asarray(target, dtype=float).copy()
        self._good_command = (tuple(rpy), StanceCommand(spec.feet, spec.support, tuple(spec.other_ankle),
                                                        spec.other_foot_yaw))

    def _refuse_motion(self, exc: InvalidInputError) -> None:
        """A command the planner refused: back to the command the motion in force goes to."""
        topic = self._last_topic
        message = str(exc)
        if message.startswith(f"{exc.field}: "):
            message = message[len(exc.field) + 2:]
        self._reject(topic, InvalidInputError(TOPIC_FIELDS[topic], message))
        if self.follower.goal is not None:
            self._take_goal()
        self.torso_rpy, self.stance = self._good_command
        self.target = self._accepted_target.copy()

    def command_path(self, poses: Sequence[tuple[float, str, Sequence[float], Sequence[float]]]) -> Rejection | None:
        """Timed COM and torso poses from ``~/com_path``: (s from now, frame_id, COM xyz,
        torso quaternion xyzw) each, followed at their times (``com_path_bounds``: re-timed to
        the bounds or refused). The last pose becomes the command in force."""
        topic = "com_path"
        try:
            if not self.smooth:
                raise InvalidInputError("com_path.poses", "a timed path is followed with motion smooth "
                                                          "(motion direct: stream the commands yourself)")
            if not self.follower.started:
                raise InvalidInputError("com_path.poses", "the motion has not started yet (no measured posture)")
            times, coms, rpys = [], [], []
            for i, (t, frame, point, quaternion) in enumerate(poses):
                field = f"com_path.poses[{i}]"
                coms.append(target_in_support(frame, point, self.stance.right_ankle, field=f"{field}.pose.position"))
                rpys.append(orientation_to_rpy(frame, quaternion, self.settings.quaternion_tolerance,
                                               field=f"{field}.pose.orientation"))
                times.append(float(t))
        except InvalidInputError as exc:
            return self._reject(topic, exc)
        # planned in the next ticks' slices (a refusal then is reported like any other)
        self.follower.request_path(times, coms, rpys, self.stance, self.last_result, dict(self.upper_body) or None,
                                   retime=self.settings.com_path_bounds == "retime")
        self.target, self.torso_rpy = np.asarray(coms[-1], dtype=float).copy(), tuple(rpys[-1])
        self._accepted(topic)
        return None

    def landing_stance(self, stance: StanceCommand, support: str) -> StanceCommand:
        """``~/support double`` with the swing foot up: smooth motion lands it below where it is
        (then shifts the weight); direct mode refuses it (put it down first)."""
        if self.smooth and stance.other_ankle[2] != 0.0 and str(support).strip().lower() == "double":
            return replace(stance, other_ankle=(stance.other_ankle[0], stance.other_ankle[1], 0.0))
        return stance

    def motion_values(self) -> list[tuple[str, str]]:
        """The status's key-values of the motion (none in direct mode)."""
        reference = self.reference
        if reference is None:
            return []
        follower = self.follower

        def fmt(values) -> str:
            return ", ".join(f"{v:.4f}" for v in values)

        segment = follower.motion.segments[reference.segment]
        path = [("path_stretch", f"{segment.report.get('stretch', 1.0):.3f}")] if segment.kind == "path" else []
        return path + [("motion", "moving" if follower.moving else "settled"),
                ("time_left_s", f"{follower.time_left:.3f}"),
                ("com_reference", fmt(reference.com)), ("zmp", fmt(reference.zmp)),
                ("reference_support", reference.stance.support),
                ("reference_restarts", str(self.reanchored)),
                ("motion_segment", f"{reference.segment + 1}/{len(follower.motion.segments)} {segment.kind}")]

    def motion_message(self) -> str:
        """What the status message adds in smooth motion: moving (time left) or settled."""
        if self.reference is None:
            if self.smooth and self.settings.feedback and self.last_result is None:
                return "; waiting for joint_states: the motion starts from the measured posture"
            return ""
        segment = self.follower.motion.segments[self.reference.segment]
        retimed = (f" along a path slowed {segment.report['stretch']:.2f}× to the bounds"
                   if segment.kind == "path" and segment.report.get("retimed") else "")
        return (f"; moving{retimed} ({self.follower.time_left:.2f} s left)" if self.follower.moving
                else "; settled")
