"""Support changes and steps, planned as sequences of motion segments.

* double → ``left``/``right``: the COM moves (both feet bearing weight, the double-support
  polygon bounding the ZMP) to the target if that lies over the new support foot with
  ``zmp_margin`` + ``min_support_margin`` to spare, else to the nearest such point; then W
  moves to the support ankle (right support: the right ankle) and the other foot lifts to
  ``other_ankle``; the COM stays over the foot (at the target if that is over it, else at
  the nearest point that is);
* single → ``double``: the swing foot comes down (straight down, or up-over-down when it
  is not above its landing place), W moves back to the left ankle, then the COM moves;
* a new other ankle (or ankle distance) while both feet bear weight is a step: weight
  onto the left foot (it stays, W's origin), lift, move over, land, then the COM to the
  target in the new stance.
"""
from __future__ import annotations

from typing import Mapping, Optional

import numpy as np

from ..solver.stance_spec import StanceSpec
from .cart_table import PolygonBounds
from .com_planner import MotionRefused, plan_com_segment, stance_polygon
from .limits import MotionLimits
from .sequence import MotionSequence
from .state import ReferenceState
from .swing_segment import plan_swing

__all__ = ["foot_polygon", "plan_stance_change", "weight_shift_point"]


def foot_polygon(stance: StanceSpec, side: str, version: str) -> np.ndarray:
    """The polygon (K×2, m, W of ``stance``) of one sole of a double-support ``stance``:
    "left" at W's origin, "right" at the other ankle."""
    if side == "left":
        return stance_polygon(StanceSpec(stance.feet, "left", stance.other_ankle, 0.0), version)
    other = np.asarray(stance.other_ankle, dtype=float)
    polygon = stance_polygon(StanceSpec(stance.feet, "right", tuple(-other), 0.0), version)
    return polygon + other[:2]


def weight_shift_point(target, polygon: np.ndarray, margin: float) -> np.ndarray:
    """``target`` (m) if its ground projection is at least ``margin`` inside ``polygon``,
    else the nearest point that is (z kept): alternating projections on the half-planes."""
    bounds = PolygonBounds(polygon)
    point = np.asarray(target, dtype=float).copy()
    if bounds.margins(point[:2]) >= margin:
        return point
    xy = point[:2].copy()
    for _ in range(50):
        slack = bounds.normals @ xy - bounds.offsets - margin
        worst = int(np.argmin(slack))
        if slack[worst] >= -1e-9:
            break
        xy = xy - slack[worst] * bounds.normals[worst]
    point[:2] = xy
    return point


def shift_margin(polygon: np.ndarray, limits: MotionLimits) -> float:
    """How far (m) inside the support foot's sole the COM goes before the other foot lifts:
    zmp_margin + min_support_margin, and at least half the sole's inradius (a lifting leg
    jolts the body; on the edge of the shrunk sole the robot tips over its inner edge)."""
    bounds = PolygonBounds(polygon)
    inradius = float(bounds.margins(polygon.mean(axis=0)))
    return max(limits.zmp_margin + max(0.0, limits.min_support_margin), 0.5 * inradius)


#: m: lower the COM by this much at a time when the weight shift cannot be reached at its height
SHIFT_LOWERING, SHIFT_LOWEST = 0.01, 0.15


def _single(stance: StanceSpec, support: str, other_ankle) -> StanceSpec:
    return StanceSpec(stance.feet, support, tuple(float(v) for v in other_ankle), 0.0)


def plan_stance_change(solver, start: ReferenceState, stance: StanceSpec, new_stance: StanceSpec, target,
                       torso_rpy, limits: MotionLimits = MotionLimits(), initial=None,
                       upper_body: Optional[Mapping[str, float]] = None,
                       allow_steps: bool = True, checkpoint=None) -> MotionSequence:
    """The sequence from ``start`` in ``stance`` to ``target`` (m, in ``new_stance``'s W) in
    ``new_stance``. Raises :class:`MotionRefused` where it cannot be done (or, with
    ``allow_steps`` False, where it would need a step)."""
    version = solver.model.version
    segments: list = []
    result = initial

    def com_to(state, goal, stance_now, check=True):
        nonlocal result
        segment = plan_com_segment(solver, state, goal, torso_rpy, stance_now, limits, result, upper_body,
                                   check_target_margin=check, checkpoint=checkpoint)
        segments.append(segment)
        result = segment.report["end_result"]
        return segment.end_state()

    def shift_onto(state, goal, side):
        """The weight onto ``side``'s foot, both feet on the floor: the COM over that sole,
        lowered where the stance cannot hold it there at the goal's height."""
        nonlocal result
        polygon = foot_polygon(stance, side, version)
        point = weight_shift_point(goal, polygon, shift_margin(polygon, limits))
        margin = limits.zmp_margin + max(0.0, limits.min_support_margin)
        bounds = PolygonBounds(polygon)
        while True:
            segment = plan_com_segment(solver, state, point, torso_rpy, stance, limits, result, upper_body,
                                       checkpoint=checkpoint)
            if bounds.margins(segment.target[:2]) >= margin - 1e-9:
                break
            if point[2] - SHIFT_LOWERING < SHIFT_LOWEST:
                raise MotionRefused("support", f"the COM cannot be put over the {side} foot in this stance "
                                               f"(the closest posture leaves it at {np.round(segment.target, 3).tolist()} m)")
            point = point.copy()
            point[2] -= SHIFT_LOWERING
        segments.append(segment)
        result = segment.report["end_result"]
        return segment.end_state()

    def swing(state, a, b, stance_now):
        nonlocal result
        parts = plan_swing(solver, state, a, b, stance_now, limits, result, upper_body, checkpoint)
        segments.extend(parts)
        if parts:
            result = parts[-1].report["end_result"]

    target = np.asarray(target, dtype=float)
    moves_a_foot = (stance.support != new_stance.support
                    or np.linalg.norm(np.subtract(stance.other_ankle, new_stance.other_ankle)) > 1e-9)
    if moves_a_foot and "free" in (stance.feet, new_stance.feet):
        raise MotionRefused("support" if stance.support != new_stance.support else "other_ankle",
                            "a support change or step needs planted feet (free feet turn as the solution "
                            "needs, and a foot on the floor can only turn by slipping): set feet to planted")
    state = start
    if stance.support == "double" and new_stance.support in ("left", "right"):
        side = new_stance.support
        other = np.asarray(stance.other_ankle, dtype=float)
        to_new = -other if side == "right" else np.zeros(3)  # W_double point + to_new = W_new point
        state = shift_onto(state, target - to_new, side)
        shift = state.com
        state = state.shifted(to_new)
        ground = -other if side == "right" else other  # the swing ankle's place in the new W
        single = _single(stance, side, ground)
        swing(state, ground, new_stance.other_ankle, single)
        if np.linalg.norm(target - state.com) > 1e-6 and np.allclose(shift, target - to_new, atol=1e-6):
            com_to(state, target, new_stance)
    elif stance.support in ("left", "right") and new_stance.support == "double":
        other = np.asarray(stance.other_ankle, dtype=float)
        # where the new double stance puts the swing foot, in this single stance's W
        new_other = np.asarray(new_stance.other_ankle, dtype=float)
        landing = -new_other if stance.support == "right" else new_other
        swing(state, other, landing, _single(stance, stance.support, landing))
        to_new = -landing if stance.support == "right" else np.zeros(3)
        state = state.shifted(to_new)
        com_to(state, target, new_stance)
    elif stance.support == new_stance.support == "double":
        old, new = np.asarray(stance.other_ankle, float), np.asarray(new_stance.other_ankle, float)
        if np.linalg.norm(old - new) > 1e-9:
            if not allow_steps:
                raise MotionRefused("other_ankle", "moving a foot that bears weight needs a step (weight "
                                                   "shift, lift, move, land); steps are switched off")
            state = shift_onto(state, start.com, "left")
            swing(state, old, new, _single(stance, "left", old))
        com_to(state, target, new_stance)
    elif stance.support == new_stance.support:
        old, new = np.asarray(stance.other_ankle, float), np.asarray(new_stance.other_ankle, float)
        if np.linalg.norm(old - new) > 1e-9:
            swing(state, old, new, stance)
        if np.linalg.norm(target - state.com) > 1e-6 or not state.at_rest_now:
            com_to(state, target, new_stance)
    else:
        raise MotionRefused("support", f"from {stance.support} to {new_stance.support} support directly: "
                                       "go through double support")
    if not segments:
        com_to(state, target, new_stance)
    return MotionSequence(segments)
