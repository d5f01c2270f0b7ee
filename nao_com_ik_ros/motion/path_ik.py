"""The IK solutions along a planned path, and the joint speeds they imply.

Joint speeds are checked on solutions, not on a linear model: the path is sampled, each
sample solved warm-started from the previous one, and the leg angles' differences give
dq/ds along the path. From rest to rest a straight path's geometry does not depend on the
duration, so with s = σ(t/T) every joint's speed is (dq/ds)·σ'(t/T)/T and the shortest T
for a speed bound follows at once: T = 1.875·max|dq/ds| / (fraction · limit).
"""
from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

import numpy as np

from ..model import LEG_JOINT_NAMES
from ..solver.stance_spec import StanceSpec
from .quintic import PEAK_SPEED_FACTOR

#: × the finite-difference slope when the samples are uniform in time, not along the path
#: (a moving start): an interval's mean speed under-reads the peak inside it
TIME_GRID_SAFETY = 1.1


def solver_request(stance: StanceSpec, torso_rpy: Sequence[float]) -> dict[str, Any]:
    """``ComIkSolver.solve`` keywords for a stance and torso orientation (planted feet: roll
    and pitch given, the yaw solved)."""
    keywords: dict[str, Any] = {"feet": stance.feet, "support": stance.support,
                                "other_ankle": tuple(stance.other_ankle)}
    if stance.feet == "planted":
        if stance.other_foot_yaw:
            keywords["other_foot_yaw"] = stance.other_foot_yaw
        keywords["torso_rpy"] = tuple(float(v) for v in torso_rpy[:2])
    else:
        keywords["torso_rpy"] = tuple(float(v) for v in torso_rpy)
    return keywords


def leg_vector(result) -> np.ndarray:
    return np.array([result.joint_positions[n] for n in LEG_JOINT_NAMES])


def velocity_limits(model) -> np.ndarray:
    """The 12 leg joints' velocity limits (rad/s), LEG_JOINT_NAMES order."""
    return np.array([model.joints[n].velocity for n in LEG_JOINT_NAMES])


def solve_samples(solver, coms: np.ndarray, rpys: np.ndarray, ankles: np.ndarray, stance: StanceSpec,
                  initial=None, upper_body: Optional[Mapping[str, float]] = None, checkpoint=None) -> list:
    """Solve each sample (COM, torso rpy, other ankle) warm-started from the previous one;
    ``checkpoint()``, if given, is called before each (it may pause or end the planning)."""
    results = []
    for com, rpy, ankle in zip(coms, rpys, ankles):
        sample_stance = StanceSpec(stance.feet, stance.support, tuple(float(v) for v in ankle),
                                   stance.other_foot_yaw)
        if checkpoint is not None:
            checkpoint()
        initial = solver.solve(com=tuple(com), initial=initial, upper_body=upper_body, checkpoint=checkpoint,
                               **solver_request(sample_stance, rpy))
        results.append(initial)
    return results


def duration_for_speeds(q: np.ndarray, limits: np.ndarray, fraction: float, along_path: bool) -> float:
    """Shortest duration (s) keeping every joint under ``fraction`` of its limit.

    ``q`` (k+1, 12): the solutions at uniform steps of the path parameter s (``along_path``:
    rest to rest, speed (dq/ds)·σ'(τ)/T, σ' ≤ 1.875) or of normalised time τ (a moving
    start: speed (dq/dτ)/T)."""
    if len(q) < 2:
        return 0.0
    slope = np.abs(np.diff(q, axis=0)) * (len(q) - 1)  # |dq/ds| or |dq/dτ| per interval
    factor = PEAK_SPEED_FACTOR if along_path else TIME_GRID_SAFETY
    return float(factor * np.max(slope / (fraction * limits)))


def sample_times_and_rates(q: np.ndarray, duration: float, along_path: bool) -> tuple[np.ndarray, np.ndarray]:
    """The times (s) of solutions ``q`` (k+1, 12) taken at uniform steps of the path parameter
    s of a rest-to-rest minimum-jerk segment (``along_path``) or of normalised time, and the
    joint velocities there (rad/s): (dq/ds)·ṡ or dq/dt."""
    grid = np.linspace(0.0, 1.0, len(q))
    if not along_path:
        times = grid * duration
        return times, np.gradient(q, times, axis=0) if len(q) > 1 else np.zeros_like(q)
    tau = np.array([_inverse_min_jerk(s) for s in grid])
    slope = np.gradient(q, grid, axis=0) if len(q) > 1 else np.zeros_like(q)
    rate = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / max(duration, 1e-9)  # ṡ = σ'(τ)/T
    return tau * duration, slope * rate[:, None]


def _inverse_min_jerk(s: float) -> float:
    """τ in [0, 1] with σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵ = s (bisection: σ is increasing)."""
    low, high = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (low + high)
        if mid ** 3 * (10.0 + mid * (-15.0 + 6.0 * mid)) < s:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)
