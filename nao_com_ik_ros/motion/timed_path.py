"""Timed waypoints: COM and torso poses, each with the time to be there, followed at their
times along a smooth interpolation — re-timed to the bounds where they break them, or
refused with the first offending pose named.

The COM follows a quintic spline through the waypoints (C⁴ between them), starting from
the reference state now (position, velocity and acceleration matched) and ending at rest;
the torso's rotation vector relative to the start, log(R₀ᵀ·R(t)), a spline the same way.
The bounds are a COM segment's (:mod:`.com_planner`): the ZMP inside the support polygon
shrunk by ``zmp_margin`` (with its excursion allowance), |c̈_z| ≤ vertical_load·g, the COM
speed, and every leg joint under ``velocity_fraction`` of its limit on IK solutions of the
path. Re-timing stretches the whole time axis by the smallest factor k ≥ 1 that keeps them.
"""
from __future__ import annotations

import math
from typing import Mapping, Optional, Sequence

import numpy as np
from scipy.interpolate import make_interp_spline

from ..solver.stance_spec import StanceSpec
from .cart_table import PolygonBounds
from .com_planner import MotionRefused, stance_polygon, zmp_bound_margin
from .com_segment import SegmentSamples
from .limits import GRAVITY, MotionLimits
from .orientation import exp_map, log_map, matrix_to_rpy, relative_rates, rpy_to_matrix
from .path_ik import (TIME_GRID_SAFETY, leg_vector, sample_times_and_rates, solve_samples,
                      velocity_limits)
from .state import ReferenceState

SAMPLES_PER_SECOND = 200  #: kinematic checks
IK_PER_SECOND, MAX_IK_SAMPLES = 10, 30
MAX_STRETCH = 20.0


class TimedPathSegment:
    """COM and torso through timed waypoints from ``start``; times (s) from the start,
    multiplied by ``stretch``."""

    kind = "path"

    def __init__(self, start: ReferenceState, times: Sequence[float], coms: np.ndarray, rpys: np.ndarray,
                 stance: StanceSpec, floor_depth: float, stretch: float = 1.0) -> None:
        self.start, self.stance, self.floor_depth, self.stretch = start, stance, float(floor_depth), float(stretch)
        knots = np.concatenate([[0.0], np.asarray(times, dtype=float)]) * stretch
        self.knots = knots
        self.duration = float(knots[-1])
        thetas = np.array([log_map(start.rotation.T @ rpy_to_matrix(*r)) for r in rpys])
        self.com_spline = _spline(knots, np.vstack([start.com, coms]), start.velocity, start.acceleration)
        self.theta_spline = _spline(knots, np.vstack([np.zeros(3), thetas]), start.angular_rate,
                                    start.angular_acceleration)
        self.target = np.asarray(coms[-1], dtype=float).copy()
        self.report: dict = {}

    @property
    def end_other_ankle(self) -> np.ndarray:
        return np.asarray(self.stance.other_ankle, dtype=float)

    def _eval(self, spline, t, order: int = 0) -> np.ndarray:
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        value = spline(t, order)
        if order:
            value = value * (np.atleast_1d(np.asarray(t)) < self.duration)[:, None]
        return value

    def rotation_at(self, t: float) -> np.ndarray:
        return self.start.rotation @ exp_map(self._eval(self.theta_spline, t)[0])

    def state_at(self, t: float) -> ReferenceState:
        if t >= self.duration:
            return self.end_state()
        p, v, a = (self._eval(self.com_spline, t, k)[0] for k in range(3))
        rotation = self.rotation_at(t)
        rate, acceleration = relative_rates(self.rotation_at, float(t), rotation)
        return ReferenceState(p, v, a, rotation, rate, acceleration)

    def end_state(self) -> ReferenceState:
        return ReferenceState(self._eval(self.com_spline, self.duration)[0], rotation=self.rotation_at(self.duration))

    def sample(self, times) -> SegmentSamples:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        p, v, a = (self._eval(self.com_spline, times, k) for k in range(3))
        thetas = self._eval(self.theta_spline, times)
        rpy = np.array([matrix_to_rpy(self.start.rotation @ exp_map(th)) for th in thetas])
        above = p.copy()
        above[:, 2] += self.floor_depth
        zmp = above[:, :2] - above[:, 2:3] * a[:, :2] / (GRAVITY + a[:, 2:3])
        return SegmentSamples(times, p, v, a, zmp, rpy, np.tile(self.end_other_ankle, (len(times), 1)))


def _spline(knots: np.ndarray, values: np.ndarray, velocity, acceleration):
    """Quintic (fewer knots: lower-order) spline through ``values`` at ``knots``, starting with
    ``velocity``/``acceleration`` and ending at rest."""
    v0, a0 = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    zero = np.zeros_like(v0)
    return make_interp_spline(knots, values, k=5, bc_type=([(1, v0), (2, a0)], [(1, zero), (2, zero)]))


def _violation(segment: TimedPathSegment, bounds: PolygonBounds, margin: float, limits: MotionLimits):
    """(time, what) of the first sample breaking a kinematic bound, or None."""
    times = np.linspace(0.0, segment.duration, max(20, int(SAMPLES_PER_SECOND * segment.duration)) + 1)
    samples = segment.sample(times)
    checked = samples.com[:, :2] + limits.zmp_excursion_factor * (samples.zmp - samples.com[:, :2])
    bad = {"the ZMP leaves the support polygon shrunk by zmp_margin": bounds.margins(checked) < margin - 1e-9,
           "the vertical acceleration unloads or overloads the feet":
               np.abs(samples.acceleration[:, 2]) > limits.vertical_load * GRAVITY}
    if limits.max_com_speed > 0.0:
        bad["the COM moves faster than max_com_speed"] = np.linalg.norm(samples.velocity, axis=1) > limits.max_com_speed
    first = None
    for what, mask in bad.items():
        if mask.any():
            t = float(times[np.argmax(mask)])
            if first is None or t < first[0]:
                first = (t, what)
    return first


def _speed_violation(solver, segment, stance, limits, initial, upper_body, checkpoint=None):
    """(time, joint, ratio) of the fastest joint over its bound on IK solutions, or None;
    and the samples' (q, results)."""
    n = int(np.clip(math.ceil(IK_PER_SECOND * segment.duration), 4, MAX_IK_SAMPLES))
    times = np.linspace(0.0, segment.duration, n + 1)
    samples = segment.sample(times)
    results = solve_samples(solver, samples.com, samples.torso_rpy, samples.other_ankle, stance, initial,
                            upper_body, checkpoint)
    q = np.array([leg_vector(r) for r in results])
    speeds = TIME_GRID_SAFETY * np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
    ratio = speeds / (limits.velocity_fraction * velocity_limits(solver.model))
    worst = np.unravel_index(np.argmax(ratio), ratio.shape)
    found = (float(times[worst[0]]), int(worst[1]), float(ratio[worst])) if ratio[worst] > 1.0 else None
    return found, q, results


def plan_timed_path(solver, start: ReferenceState, times: Sequence[float], coms, rpys, stance: StanceSpec,
                    limits: MotionLimits = MotionLimits(), initial=None,
                    upper_body: Optional[Mapping[str, float]] = None, retime: bool = True,
                    checkpoint=None) -> TimedPathSegment:
    """The path through ``coms`` (n, 3; m, W) with torso ``rpys`` (n, 2 or 3; rad) at ``times``
    (s from now, increasing), from the reference state ``start``. Breaking a bound: re-timed
    (``retime``; the report's ``stretch`` > 1) or :class:`MotionRefused` naming the first
    offending pose."""
    times = np.asarray(times, dtype=float)
    coms = np.asarray(coms, dtype=float).reshape(-1, 3)
    rpys = np.array([tuple(r) + (0.0,) * (3 - len(r)) for r in rpys], dtype=float)
    if len(times) == 0 or len(times) != len(coms) or len(rpys) != len(coms):
        raise MotionRefused("com_path.poses", "needs one time, COM and orientation per pose, at least one pose")
    if not np.all(np.isfinite(times)) or times[0] <= 0.0 or np.any(np.diff(times) <= 0.0):
        raise MotionRefused("com_path.poses", "pose times must be finite, after now and increasing")
    floor_depth = solver.model.legs.foot_height
    bounds = PolygonBounds(stance_polygon(stance, solver.model.version))
    margin, _ = zmp_bound_margin(bounds, start, coms[-1], limits, floor_depth)

    def first_problem(segment):
        kinematic = _violation(segment, bounds, margin, limits)
        speed, q, results = _speed_violation(solver, segment, stance, limits, initial, upper_body, checkpoint)
        problems = [p for p in (kinematic, None if speed is None else
                                (speed[0], f"{_joint(speed[1])} exceeds velocity_fraction of its limit "
                                           f"({speed[2]:.2f}×)")) if p is not None]
        return (min(problems) if problems else None), q, results

    stretch, lower = 1.0, 1.0
    segment = TimedPathSegment(start, times, coms, rpys, stance, floor_depth)
    problem, q, results = first_problem(segment)
    if problem is not None and not retime:
        t, what = problem
        index = int(np.searchsorted(times, t, side="left"))
        raise MotionRefused("com_path.poses", f"pose {min(index, len(times) - 1)} (t = {times[min(index, len(times) - 1)]:.3f} s): "
                                              f"on the way to it at t = {t:.3f} s {what}")
    while problem is not None and stretch < MAX_STRETCH:  # grow, then bisect
        lower, stretch = stretch, stretch * 1.5
        segment = TimedPathSegment(start, times, coms, rpys, stance, floor_depth, stretch)
        problem, q, results = first_problem(segment)
    if problem is not None:
        raise MotionRefused("com_path.poses", f"even {MAX_STRETCH:g}× slower: {problem[1]}")
    if stretch > 1.0:
        for _ in range(4):
            mid = math.sqrt(lower * stretch)
            trial = TimedPathSegment(start, times, coms, rpys, stance, floor_depth, mid)
            trial_problem, trial_q, trial_results = first_problem(trial)
            if trial_problem is None:
                stretch, segment, q, results = mid, trial, trial_q, trial_results
            else:
                lower = mid
    ik_times, ik_rates = sample_times_and_rates(q, segment.duration, along_path=False)
    segment.report = {"duration": segment.duration, "stretch": stretch, "retimed": stretch > 1.0,
                      "binding": "path times" if stretch == 1.0 else "retimed to the bounds",
                      "target": segment.target, "end_result": results[-1], "ik_times": ik_times, "ik_q": q,
                      "ik_qdot": ik_rates, "retargeted": False}
    return segment


def _joint(index: int) -> str:
    from ..model import LEG_JOINT_NAMES

    return LEG_JOINT_NAMES[index]
