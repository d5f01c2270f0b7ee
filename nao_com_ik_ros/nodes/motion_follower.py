"""The com_ik node's moving reference, without ROS: plans a motion to each new command in
slices of the ticks' time and advances the reference by one tick per tick.

:class:`MotionFollower` keeps the :class:`~nao_com_ik_ros.motion.MotionSequence` in force
and its clock. A command that differs from the one planned for is planned on a worker
(:class:`~.sliced_solve.SlicedRunner`, a slice of each tick's time, so no tick runs over its
budget), from the state the reference in force will have ``lead`` ticks ahead (position,
velocity, acceleration: continuous), in the stance it will be in then. The plan takes over
exactly at that time; one that comes too late is planned again with a longer lead (unless
it starts from the rest the motion in force ends in, which it may take over at any time). Commands
arriving meanwhile wait (the newest replaces an older waiting one) and are planned once the
plan in progress has taken over: a stream of targets faster than the planning is followed
with the planning's latency, every plan continuous with the one before. The planner has a
solver of its own (the tick's solve runs while the planning is paused).
"""
from __future__ import annotations

from typing import Mapping, Optional

import numpy as np

from ..motion import MotionLimits, MotionRefused, ReferenceState
from ..motion.sequence import MotionSequence, ReferencePoint
from ..motion.support_sequence import plan_stance_change
from ..motion.timed_path import plan_timed_path
from ..solver.stance_spec import StanceSpec
from .sliced_solve import SlicedRunner

LEAD_TICKS, MAX_LEAD_TICKS = 3, 200  #: ticks ahead a plan starts (grows when plans come late)


def as_spec(stance) -> StanceSpec:
    """A node stance (feet, support, other_ankle, other_foot_yaw) as the solver's spec."""
    return StanceSpec(stance.feet, stance.support, tuple(float(v) for v in stance.other_ankle),
                      float(stance.other_foot_yaw))


class _Job:
    __slots__ = ("goal", "start_time", "ticks", "builder")

    def __init__(self, goal: tuple, start_time: float, builder) -> None:
        self.goal, self.start_time, self.ticks, self.builder = goal, start_time, 0, builder


class MotionFollower:
    """The planned reference of a com_ik node (``tick`` s per :meth:`advance`); ``solver`` a
    ComIkSolver of its own for the planning."""

    def __init__(self, solver, limits: MotionLimits, tick: float) -> None:
        self.solver, self.limits, self.tick = solver, limits, float(tick)
        self.motion: Optional[MotionSequence] = None
        self.time = 0.0
        self.goal: Optional[tuple] = None  #: (target, rpy, stance) the motion in force goes to
        self.reference: Optional[ReferencePoint] = None
        self.plans = 0  #: motions taken over so far
        self.lead = LEAD_TICKS
        self._job: Optional[_Job] = None
        self._ready: Optional[tuple[_Job, MotionSequence]] = None
        self._queued: Optional[tuple[tuple, object]] = None  #: (goal, builder) waiting its turn
        self._runner = SlicedRunner(name="com_ik-motion")

    @property
    def started(self) -> bool:
        return self.motion is not None

    @property
    def planning(self) -> bool:
        return self._job is not None or self._ready is not None or self._queued is not None

    def start(self, com, torso_rpy, stance) -> None:
        """Start at rest at ``com`` (m, W) — the measured posture's COM — in ``stance`` (planned
        at once: a move of length zero)."""
        spec = as_spec(stance)
        state = ReferenceState.at_rest(com, tuple(torso_rpy)[:3])
        motion = plan_stance_change(self.solver, state, spec, spec, np.asarray(com, dtype=float), tuple(torso_rpy),
                                    self.limits)
        self._take(motion, (np.asarray(com, dtype=float).copy(), tuple(torso_rpy), spec), 0.0)

    def wants(self, target, torso_rpy, stance) -> bool:
        """Whether the command differs from the one planned for (or being planned)."""
        if self._queued is not None:
            goal = self._queued[0]
        elif self._job is not None:
            goal = self._job.goal
        else:
            goal = self._ready[0].goal if self._ready is not None else self.goal
        if goal is None:
            return True
        goal_target, goal_rpy, goal_stance = goal
        return (not np.array_equal(goal_target, target) or tuple(goal_rpy) != tuple(torso_rpy)
                or goal_stance != as_spec(stance))

    def request(self, target, torso_rpy, stance, initial=None,
                upper_body: Optional[Mapping[str, float]] = None) -> None:
        """Plan the way to a command (a support change or step sequenced), from the reference
        state ``lead`` ticks ahead."""
        spec, target, rpy = as_spec(stance), np.asarray(target, dtype=float).copy(), tuple(torso_rpy)

        def build(state, current, checkpoint):
            return plan_stance_change(self.solver, state, current, spec, target, rpy, self.limits, initial,
                                      upper_body, checkpoint=checkpoint)

        self._queued = ((target, rpy, spec), build)

    def request_path(self, times, coms, rpys, stance, initial=None,
                     upper_body: Optional[Mapping[str, float]] = None, retime: bool = True) -> None:
        """Follow timed waypoints (s from now; COM m in W; torso rpy rad), in the stance the
        reference is in (which must be the command's)."""
        spec = as_spec(stance)

        def build(state, current, checkpoint):
            if current != spec:
                raise MotionRefused("com_path.poses", f"a path is followed in one stance: the motion is "
                                                      f"still changing to {spec.support} support")
            lead = self.lead * self.tick
            shifted = [t - lead for t in times]  # the plan starts ``lead`` from now
            if shifted[0] <= 0.0:
                raise MotionRefused("com_path.poses", f"the first pose is due in {times[0]:.3f} s: sooner than "
                                                      f"the planner can start a motion ({lead:.3f} s)")
            return MotionSequence([plan_timed_path(self.solver, state, shifted, coms, rpys, spec, self.limits,
                                                   initial, upper_body, retime=retime, checkpoint=checkpoint)])

        self._queued = ((np.asarray(coms[-1], dtype=float).copy(), tuple(float(v) for v in rpys[-1]), spec), build)

    def _submit(self, goal: tuple, builder, at_rest: bool = False) -> None:
        """Start planning ``goal`` from the state ``lead`` ticks ahead, or (``at_rest``) from
        the end of the motion in force where that comes sooner than the lead."""
        start_time = self.time + self.lead * self.tick
        if at_rest:
            start_time = min(start_time, max(self.time + self.tick, self.motion.duration))
        motion = self.motion  # in force until this job's plan takes over

        def plan(checkpoint):  # on the worker: the start state too is worked out there
            return builder(motion.state_at(start_time), motion.at(start_time).stance, checkpoint)

        self._job = _Job(goal, start_time, builder)
        self._runner.start(plan)

    def work(self, seconds: float) -> Optional[Exception]:
        """Let the planning run for up to ``seconds``; returns the planner's refusal of the
        command (an exception), if that is how it ended."""
        if self._job is None and self._ready is None and self._queued is not None:
            (goal, builder), self._queued = self._queued, None
            self._submit(goal, builder)
        job = self._job
        if job is None:
            return None
        job.ticks += 1
        if not self._runner.run(max(seconds, 0.0)):
            return None
        self._job = None
        try:
            motion = self._runner.result()
        except Exception as exc:  # noqa: BLE001  the planner's refusal (or failure) of the command
            return exc
        if job.start_time < self.time + self.tick - 1e-9:
            if job.start_time >= self.motion.duration - 1e-9:
                # planned from the rest at the end of the motion in force: still where it is
                job.start_time = self.time + self.tick
            else:  # too late to take over continuously: again, from further ahead
                self.lead = min(MAX_LEAD_TICKS, max(self.lead + 1, job.ticks + 2))
                self._submit(job.goal, job.builder, at_rest=True)
                return None
        self._ready = (job, motion)
        self.lead = max(LEAD_TICKS, min(self.lead, job.ticks + 2))  # on time: the lead may shrink again
        return None

    def advance(self, seconds: float | None = None) -> ReferencePoint:
        """The reference ``seconds`` on (None: one tick; held at the end); a finished plan
        takes over at its time."""
        self.time += self.tick if seconds is None else float(seconds)
        if self._ready is not None and self.time >= self._ready[0].start_time - 1e-9:
            job, motion = self._ready
            self._ready = None
            self._take(motion, job.goal, self.time - job.start_time)
        self.reference = self.motion.at(self.time)  # held at the end: the clock runs on
        return self.reference

    def _take(self, motion: MotionSequence, goal: tuple, time: float) -> None:
        self.motion, self.time, self.goal, self.plans = motion, time, goal, self.plans + 1
        self.reference = motion.at(time)

    def cancel(self) -> None:
        """Drop the planning in progress and a plan waiting to take over."""
        if self._job is not None:
            self._runner.cancel()
            self._job = None
        self._ready = self._queued = None

    def close(self) -> None:
        self.cancel()
        self._runner.close()

    @property
    def moving(self) -> bool:
        return self.planning or (self.motion is not None and self.time < self.motion.duration)

    @property
    def time_left(self) -> float:
        return 0.0 if self.motion is None else max(0.0, self.motion.duration - self.time)


__all__ = ["MotionFollower", "MotionRefused", "as_spec"]
