"""The com_ik node's moving reference, without ROS: plans a motion to each new command and
advances it by one tick.

:class:`MotionFollower` keeps the planned :class:`~nao_com_ik_ros.motion.MotionSequence` and
its clock. When the command (target, torso orientation, stance) differs from the one the
plan goes to, it re-plans from the reference state at the current time (position,
velocity, acceleration: continuous), in the stance the reference is in then: a COM move
in the same stance, a sequenced support change or step otherwise. Each :meth:`advance`
moves the clock by one tick and returns the reference to solve.
"""
from __future__ import annotations

from typing import Mapping, Optional

import numpy as np

from ..motion import MotionLimits, MotionRefused, ReferenceState
from ..motion.sequence import MotionSequence, ReferencePoint
from ..motion.support_sequence import plan_stance_change
from ..solver.stance_spec import StanceSpec


def as_spec(stance) -> StanceSpec:
    """A node stance (feet, support, other_ankle, other_foot_yaw) as the solver's spec."""
    return StanceSpec(stance.feet, stance.support, tuple(float(v) for v in stance.other_ankle),
                      float(stance.other_foot_yaw))


class MotionFollower:
    """The planned reference of a com_ik node (``tick`` s per :meth:`advance`)."""

    def __init__(self, solver, limits: MotionLimits, tick: float) -> None:
        self.solver, self.limits, self.tick = solver, limits, float(tick)
        self.motion: Optional[MotionSequence] = None
        self.time = 0.0
        self.goal: Optional[tuple] = None  #: (target, rpy, stance) the plan goes to
        self.reference: Optional[ReferencePoint] = None
        self.plans = 0

    @property
    def started(self) -> bool:
        return self.motion is not None

    def start(self, com, torso_rpy, stance) -> None:
        """Start at rest at ``com`` (m, W) — the measured posture's COM — in ``stance``."""
        spec = as_spec(stance)
        state = ReferenceState.at_rest(com, tuple(torso_rpy)[:3])
        self._plan(state, spec, spec, np.asarray(com, dtype=float), tuple(torso_rpy), None, None)

    def wants(self, target, torso_rpy, stance) -> bool:
        """Whether the command differs from the one planned for."""
        if self.goal is None:
            return True
        goal_target, goal_rpy, goal_stance = self.goal
        return (not np.array_equal(goal_target, target) or tuple(goal_rpy) != tuple(torso_rpy)
                or goal_stance != as_spec(stance))

    def plan(self, target, torso_rpy, stance, initial=None,
             upper_body: Optional[Mapping[str, float]] = None) -> MotionSequence:
        """Re-plan from the reference's state now to the command; raises MotionRefused (the
        plan in force stays) when the command cannot be done."""
        now = self.motion.state_at(self.time)
        current = self.reference.stance if self.reference is not None else self.motion.final_stance
        return self._plan(now, current, as_spec(stance), np.asarray(target, dtype=float), tuple(torso_rpy),
                          initial, upper_body)

    def _plan(self, state, current: StanceSpec, new: StanceSpec, target, rpy, initial, upper_body):
        motion = plan_stance_change(self.solver, state, current, new, target, rpy, self.limits, initial,
                                    upper_body)
        self.motion, self.time, self.plans = motion, 0.0, self.plans + 1
        self.goal = (np.asarray(target, dtype=float).copy(), tuple(rpy), new)
        self.reference = motion.at(0.0)
        return motion

    def advance(self) -> ReferencePoint:
        """The reference one tick on (held at the end)."""
        self.time = min(self.time + self.tick, self.motion.duration)
        self.reference = self.motion.at(self.time)
        return self.reference

    @property
    def moving(self) -> bool:
        return self.motion is not None and self.time < self.motion.duration

    @property
    def time_left(self) -> float:
        return 0.0 if self.motion is None else max(0.0, self.motion.duration - self.time)


__all__ = ["MotionFollower", "MotionRefused", "as_spec"]
