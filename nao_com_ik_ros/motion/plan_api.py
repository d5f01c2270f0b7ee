"""Plan a motion from Python: from a state or a posture, to a target or through timed
waypoints, in any stance; the samples with their COM, ZMP, torso orientation, joint angles
(the batch solver on the samples) and margins.

    from nao_com_ik_ros.motion.plan_api import plan_motion
    plan = plan_motion(start_com=(0.012, -0.05, 0.184), target=(0.012, -0.05, 0.223))
    plan.times, plan.com, plan.zmp, plan.joint_positions, plan.zmp_margin, plan.duration
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..model import LEG_JOINT_NAMES
from ..solver.stance_spec import StanceSpec, stance_spec
from .cart_table import PolygonBounds
from .com_planner import stance_polygon
from .limits import MotionLimits
from .sequence import MotionSequence
from .state import ReferenceState
from .support_sequence import plan_stance_change
from .timed_path import plan_timed_path


@dataclass
class MotionPlan:
    """A planned motion sampled at ``rate``: one row per sample time (s)."""

    motion: MotionSequence
    times: np.ndarray
    com: np.ndarray  #: (n, 3) m, in the W of each sample's stance
    zmp: np.ndarray  #: (n, 2) m
    torso_rpy: np.ndarray  #: (n, 3) rad
    support: list[str]  #: each sample's support
    other_ankle: np.ndarray  #: (n, 3) m
    joint_positions: np.ndarray  #: (n, 12) rad, LEG_JOINT_NAMES order (the batch solver)
    joint_velocities: np.ndarray  #: (n, 12) rad/s, finite differences of the above
    zmp_margin: np.ndarray  #: (n,) m, the planned ZMP's distance inside its support polygon
    support_margin: np.ndarray  #: (n,) m, the COM projection's
    polygons: list[np.ndarray] = field(default_factory=list)  #: each segment's support polygon
    velocity_limits: np.ndarray = field(default_factory=lambda: np.zeros(12))

    @property
    def duration(self) -> float:
        return self.motion.duration

    def to_json(self) -> dict:
        """SI units; segments with how their duration was chosen."""
        segments = [{"kind": s.kind, "support": s.stance.support, "duration": s.duration,
                     "binding": s.report.get("binding"), "t_star": _finite(s.report.get("t_star")),
                     "ratio_to_t_star": _finite(s.report.get("ratio_to_t_star")),
                     "retargeted": bool(s.report.get("retargeted", False))} for s in self.motion.segments]
        return {"duration": self.duration, "segments": segments, "joint_names": list(LEG_JOINT_NAMES),
                "samples": [{"t": float(t), "com": c.tolist(), "zmp": z.tolist(), "torso_rpy": r.tolist(),
                             "support": s, "joint_positions": q.tolist(), "zmp_margin": float(m),
                             "support_margin": float(sm)}
                            for t, c, z, r, s, q, m, sm in zip(self.times, self.com, self.zmp, self.torso_rpy,
                                                              self.support, self.joint_positions, self.zmp_margin,
                                                              self.support_margin)]}


def _finite(value) -> Optional[float]:
    return float(value) if value is not None and np.isfinite(value) else None


def plan_motion(model: str = "v50", *, start_com: Optional[Sequence[float]] = None,
                start_posture: Optional[Mapping[str, float]] = None, start_rpy: Sequence[float] = (0.0, 0.0),
                target: Optional[Sequence[float]] = None, torso_rpy: Sequence[float] = (0.0, 0.0),
                waypoints: Optional[Sequence[tuple[float, Sequence[float], Sequence[float]]]] = None,
                stance: Optional[StanceSpec] = None, new_stance: Optional[StanceSpec] = None,
                limits: MotionLimits = MotionLimits(), rate: float = 100.0, solver=None) -> MotionPlan:
    """Plan from ``start_com`` (m, W; at rest) or from the COM of the leg angles
    ``start_posture``, to ``target`` (with ``torso_rpy``) in ``new_stance`` (default:
    ``stance``, default planted double support, d = 0.1 m), or through ``waypoints``
    [(t s, COM, rpy), ...] in ``stance``."""
    from ..kinematics.forward_kinematics import com_in_support
    from ..solver import ComIkSolver

    solver = solver or ComIkSolver(model=model)
    stance = stance or stance_spec("planted", "double", other_ankle=(0.0, -0.1, 0.0))
    new_stance = new_stance or stance
    if start_posture is not None:
        start_com = com_in_support(solver.model, {**{n: 0.0 for n in solver.model.joints}, **start_posture})
    if start_com is None:
        raise InvalidInputError("start_com", "give start_com or start_posture")
    start = ReferenceState.at_rest(start_com, tuple(start_rpy))
    if waypoints is not None:
        times, coms, rpys = zip(*waypoints)
        motion = MotionSequence([plan_timed_path(solver, start, times, coms, rpys, stance, limits)])
    elif target is not None:
        motion = plan_stance_change(solver, start, stance, new_stance, target, torso_rpy, limits)
    else:
        raise InvalidInputError("target", "give a target or waypoints")
    return sample_plan(solver, motion, limits, rate)


def sample_plan(solver, motion: MotionSequence, limits: MotionLimits, rate: float = 100.0) -> MotionPlan:
    """Sample ``motion`` at ``rate`` Hz; joint angles by the batch solver, per segment."""
    from .path_ik import solver_request, velocity_limits

    times, per_segment = motion.samples(rate)
    rows = {k: [] for k in ("com", "zmp", "rpy", "support", "ankle", "q", "zmp_margin", "margin")}
    polygons = []
    for segment, samples in zip(motion.segments, per_segment):
        polygon = stance_polygon(segment.stance, solver.model.version)
        polygons.append(polygon)
        bounds = PolygonBounds(polygon)
        n = len(samples.times)
        if n == 0:
            continue
        keywords = solver_request(segment.stance, (0.0, 0.0, 0.0))
        keywords.pop("torso_rpy")
        rpys = samples.torso_rpy[:, :2] if segment.stance.feet == "planted" else samples.torso_rpy
        if segment.kind == "swing":  # the other ankle moves: row by row
            q = np.array([[r.joint_positions[j] for j in LEG_JOINT_NAMES] for r in (
                solver.solve(com=tuple(c), **solver_request(StanceSpec(segment.stance.feet, segment.stance.support,
                                                                      tuple(a), segment.stance.other_foot_yaw), r_))
                for c, r_, a in zip(samples.com, samples.torso_rpy, samples.other_ankle))])
        else:
            batch = solver.solve_batch(samples.com, rpys, **keywords)
            q = np.asarray(batch.joint_positions)
        rows["com"].append(samples.com)
        rows["zmp"].append(samples.zmp)
        rows["rpy"].append(samples.torso_rpy)
        rows["support"] += [segment.stance.support] * n
        rows["ankle"].append(samples.other_ankle)
        rows["q"].append(q)
        rows["zmp_margin"].append(bounds.margins(samples.zmp))
        rows["margin"].append(bounds.margins(samples.com[:, :2]))
    q = np.vstack(rows["q"])
    t = times[:len(q)]
    velocities = np.gradient(q, t, axis=0) if len(t) > 1 else np.zeros_like(q)
    return MotionPlan(motion, t, np.vstack(rows["com"]), np.vstack(rows["zmp"]), np.vstack(rows["rpy"]),
                      rows["support"], np.vstack(rows["ankle"]), q, velocities, np.concatenate(rows["zmp_margin"]),
                      np.concatenate(rows["margin"]), polygons, velocity_limits(solver.model))
