"""The shortest COM motion to a target under the ZMP, joint-speed and COM-speed bounds.

:func:`plan_com_segment` chooses a :class:`~.com_segment.ComSegment`'s duration T:

1. the target is solved first; an unreachable one is replaced by the COM of the closest
   feasible posture (the solver's answer), which the motion then goes to the same way;
   a target closer than ``min_support_margin`` to the support polygon's edge is refused;
2. kinematic bounds on a dense time grid: the cart-table ZMP inside the polygon shrunk by
   the margin, |c̈_z| ≤ vertical_load·g, |ċ| ≤ max_com_speed: the smallest T on a geometric
   scan from a lower bound, refined by bisection (from rest the ZMP's excursion falls as
   1/T², so the feasible set is T ≥ T_zmp);
3. joint speeds on IK solutions of the path (:mod:`.path_ik`): from rest, once, along the
   straight path (its geometry does not depend on T); from a moving state, on the
   trajectory's own samples, iterated as T changes the path's shape.

End points near the edge: the margin the ZMP keeps is zmp_margin, or half the smaller of
the two end points' own margins where that is less (a move starting 4 mm inside the edge
may use the band it starts in, no deeper than 2 mm); an end point already outside the
polygon (a robot leaning out) gets the polygon grown to 5 mm beyond it, and the report
says ``zmp_bound_relaxed``.

The report records T against the time-optimal bound T* = 2·√(D/a_max) for the horizontal
distance D under the ZMP's own acceleration limit a_max = g/h · r, r the smallest room the
ZMP has behind the COM on the first half of the path and ahead of it on the second.
"""
from __future__ import annotations

import math
from typing import Mapping, Optional

import numpy as np

from ..exceptions import InvalidInputError
from ..model import LEG_JOINT_NAMES
from ..solver.stance_spec import StanceSpec
from ..solver.support_polygon import planted_stance_polygon
from .cart_table import PolygonBounds, upper_body_inertia
from .com_segment import ComSegment
from .limits import GRAVITY, MotionLimits
from .orientation import exp_map, matrix_to_rpy, rpy_to_matrix
from .path_ik import (duration_for_speeds, leg_vector, sample_times_and_rates, solve_samples, solver_request,
                      velocity_limits)
from .quintic import PEAK_ACCELERATION_FACTOR, PEAK_SPEED_FACTOR
from .state import ReferenceState

TIME_SAMPLES = 120  #: grid of the kinematic checks over a segment
SCAN_RATIO = 1.25  #: geometric step of the duration scan
BISECTIONS = 7  #: refinements of the scan's bracket (to 1.25^(1/128): 0.2 %)
MAX_DURATION = 30.0  #: s
RELAXED_BEYOND = 0.005  #: m the bound reaches beyond an end point outside the polygon
POSITION_STEP, ROTATION_STEP = 0.008, 0.04  #: m, rad of path per IK sample
MIN_IK_INTERVALS, MAX_IK_INTERVALS = 2, 8


class MotionRefused(InvalidInputError):
    """The motion cannot be planned as asked (the message says why); ``field`` names the input."""


def stance_polygon(stance: StanceSpec, version: str) -> np.ndarray:
    return planted_stance_polygon(stance.support, stance.other_ankle, stance.other_foot_yaw, version)


def zmp_bound_margin(bounds: PolygonBounds, start: ReferenceState, target: np.ndarray,
                     limits: MotionLimits, floor_depth: float) -> tuple[float, bool]:
    """The margin (m) the ZMP keeps on this move and whether it had to be relaxed."""
    height = start.com[2] + floor_depth
    start_zmp = start.com[:2] - height * start.acceleration[:2] / (GRAVITY + start.acceleration[2])
    ends = float(min(bounds.margins(start.com[:2]), bounds.margins(start_zmp), bounds.margins(target[:2])))
    if ends <= 0.0:
        return ends - RELAXED_BEYOND, True
    return min(limits.zmp_margin, 0.5 * ends), False


def _kinematic_ok(segment: ComSegment, bounds: PolygonBounds, margin: float, limits: MotionLimits) -> bool:
    times = np.linspace(0.0, segment.duration, TIME_SAMPLES + 1)
    p, v, a = segment.com_profile.evaluate(times)
    if np.max(np.abs(a[:, 2])) > limits.vertical_load * GRAVITY:
        return False
    if limits.max_com_speed > 0.0 and np.max(np.linalg.norm(v, axis=1)) > limits.max_com_speed * (1 + 1e-9):
        return False
    return bool(bounds.margins(_checked_zmp(segment, times, p, a, limits)).min() >= margin - 1e-9)


def _checked_zmp(segment: ComSegment, times: np.ndarray, com: np.ndarray, acceleration: np.ndarray,
                 limits: MotionLimits) -> np.ndarray:
    """The ZMP the bound is checked on: the cart-table ZMP's excursion from the COM's
    projection scaled by ``zmp_excursion_factor`` (the legs' and torso's own inertia, which
    the point mass leaves out, and the servos' lag)."""
    planned = segment.zmp_at(times, com, acceleration)
    return com[:, :2] + limits.zmp_excursion_factor * (planned - com[:, :2])


def _lower_bound(start: ReferenceState, target: np.ndarray, bounds: PolygonBounds, margin: float,
                 limits: MotionLimits, floor_depth: float) -> float:
    """A duration no feasible rest-to-rest quintic beats (a start for the scan)."""
    h = target - start.com
    dxy, dz = math.hypot(h[0], h[1]), abs(h[2])
    height = max(start.com[2], target[2]) + floor_depth
    room = max(float(np.max(bounds.margins(bounds.polygon.mean(axis=0)))) - margin, 1e-4)
    lows = [limits.min_duration,
            math.sqrt(PEAK_ACCELERATION_FACTOR * dxy * height * limits.zmp_excursion_factor / (GRAVITY * room))
            if dxy else 0.0,
            math.sqrt(PEAK_ACCELERATION_FACTOR * dz / (limits.vertical_load * GRAVITY)) if dz else 0.0]
    if limits.max_com_speed > 0.0:
        lows.append(PEAK_SPEED_FACTOR * float(np.linalg.norm(h)) / limits.max_com_speed)
    if not start.at_rest_now:
        return limits.min_duration
    return max(lows)


def _shortest_kinematic(build, low: float, ok) -> float:
    """Smallest T ≥ low with ok(build(T)) on a geometric scan and bisection."""
    t = low
    if ok(build(t)):
        return t
    while t < MAX_DURATION:
        upper = t * SCAN_RATIO
        if ok(build(upper)):
            lower = t
            for _ in range(BISECTIONS):
                mid = math.sqrt(lower * upper)
                lower, upper = (lower, mid) if ok(build(mid)) else (mid, upper)
            return upper
        t = upper
    return MAX_DURATION


def time_optimal_bound(start: np.ndarray, target: np.ndarray, bounds: PolygonBounds, margin: float,
                       floor_depth: float, excursion_factor: float = 1.0) -> float:
    """T* = 2·√(D/a_max) (s) for the horizontal rest-to-rest move under the ZMP's own
    acceleration limit (see the module doc); inf where the ZMP has no room; 0 for D = 0."""
    h = (target - start)[:2]
    distance = float(np.linalg.norm(h))
    if distance < 1e-9:
        return 0.0
    u = h / distance
    height = max(start[2], target[2]) + floor_depth
    rooms = []
    for s in np.linspace(0.0, 1.0, 21):
        point = start[:2] + s * h
        rooms.append(bounds.ray_distance(point, -u if s <= 0.5 else u, margin))
    a_max = GRAVITY / (height * excursion_factor) * min(rooms)
    return math.inf if a_max <= 0.0 else 2.0 * math.sqrt(distance / a_max)


def plan_com_segment(solver, start: ReferenceState, target, torso_rpy, stance: StanceSpec,
                     limits: MotionLimits = MotionLimits(), initial=None,
                     upper_body: Optional[Mapping[str, float]] = None,
                     check_target_margin: bool = True, checkpoint=None) -> ComSegment:
    """The shortest :class:`ComSegment` from ``start`` to ``target`` (m, W) with the torso at
    roll/pitch/yaw ``torso_rpy`` (rad), in ``stance``; ``initial`` the solver result (or leg
    angles) of the start posture. Its ``report`` says what bound set the duration and keeps
    the end posture's solver result (``end_result``) for warm starts."""
    model = solver.model
    floor_depth = model.legs.foot_height
    polygon = stance_polygon(stance, model.version)
    bounds = PolygonBounds(polygon)
    rpy = tuple(float(v) for v in torso_rpy) + (0.0,) * (3 - len(torso_rpy))
    end = solver.solve(com=tuple(float(v) for v in target), initial=initial, upper_body=upper_body,
                       checkpoint=checkpoint, **solver_request(stance, rpy))
    goal = np.asarray(target, dtype=float)
    retargeted = str(getattr(end.status, "value", end.status)) == "unreachable"
    if retargeted:
        goal = np.asarray(end.com, dtype=float).copy()
    static = float(bounds.margins(goal[:2]))
    if check_target_margin and limits.min_support_margin >= 0.0 and static < limits.min_support_margin:
        where = f"{-1e3 * static:.1f} mm outside" if static < 0 else f"only {1e3 * static:.1f} mm inside"
        raise MotionRefused("target_com", f"the target puts the COM projection {where} the support polygon "
                                          f"of {stance.support} support, below min_support_margin "
                                          f"({1e3 * limits.min_support_margin:.1f} mm)")
    goal_rotation = rpy_to_matrix(*rpy)
    margin, relaxed = zmp_bound_margin(bounds, start, goal, limits, floor_depth)

    inertia = _upper_body_inertia(model)

    def build(duration: float) -> ComSegment:
        return ComSegment(start, goal, goal_rotation, duration, stance, floor_depth, inertia, model.total_mass)

    def ok(segment: ComSegment) -> bool:
        if checkpoint is not None:  # each check is a dense grid: the planning may pause between them
            checkpoint()
        return _kinematic_ok(segment, bounds, margin, limits)

    low = _lower_bound(start, goal, bounds, margin, limits, floor_depth)
    t_kinematic = _shortest_kinematic(build, low, ok)
    segment = build(t_kinematic)
    # joint speeds on the path's IK solutions
    intervals = int(np.clip(math.ceil(np.linalg.norm(goal - start.com) / POSITION_STEP
                                      + np.linalg.norm(segment.theta_target) / ROTATION_STEP),
                            MIN_IK_INTERVALS, MAX_IK_INTERVALS))
    vlimits = velocity_limits(model)
    q0 = None if initial is None else (leg_vector(initial) if hasattr(initial, "joint_positions")
                                       else np.array([initial[n] for n in LEG_JOINT_NAMES]))
    t_speed, binding = 0.0, "kinematic"
    along_path = start.at_rest_now
    for _ in range(1 if along_path else 3):
        coms, rpys = _path_samples(segment, intervals, along_path)
        ankles = np.tile(np.asarray(stance.other_ankle, dtype=float), (len(coms), 1))
        results = solve_samples(solver, coms[1:], rpys[1:], ankles[1:], stance, initial, upper_body, checkpoint)
        q = np.array([leg_vector(r) for r in results])
        if q0 is not None:
            q = np.vstack([q0, q])
        else:
            first = solve_samples(solver, coms[:1], rpys[:1], ankles[:1], stance, None, upper_body, checkpoint)
            q = np.vstack([leg_vector(first[0]), q])
        t_speed = duration_for_speeds(q, vlimits, limits.velocity_fraction, along_path)
        if t_speed <= segment.duration * (1 + 1e-6):
            break
        segment = build(t_speed)
        if not along_path and not ok(segment):
            segment = build(_shortest_kinematic(build, t_speed, ok))
    if checkpoint is not None:
        checkpoint()
    if t_speed >= segment.duration * (1 - 1e-6):
        binding = "joint_speed"
    else:
        binding = _kinematic_binding(segment, bounds, margin, limits, t_kinematic, low)
    t_star = time_optimal_bound(start.com, goal, bounds, margin, floor_depth,
                                limits.zmp_excursion_factor) if start.at_rest_now else math.nan
    ik_times, ik_rates = sample_times_and_rates(q, segment.duration, along_path)
    segment.report = {
        "ik_times": ik_times, "ik_q": q, "ik_qdot": ik_rates,
        "duration": segment.duration, "binding": binding, "t_kinematic": t_kinematic, "t_speed": t_speed,
        "t_star": t_star, "ratio_to_t_star": segment.duration / t_star if t_star and math.isfinite(t_star)
        else math.nan, "zmp_margin_used": margin, "zmp_bound_relaxed": relaxed,
        "retargeted": retargeted, "target": goal, "requested_target": np.asarray(target, dtype=float),
        "end_result": results[-1] if results else end, "ik_samples": len(q), "end_status": str(end.status),
        "end_result_of_target": end,
    }
    return segment


_INERTIA: dict = {}
#: × the upper body's own inertia: turning the torso with the COM held still also swings the
#: hips and legs the other way, which the upper body's inertia leaves out (set against
#: MuJoCo: torso pitch steps of 0.15 rad in 0.17 s tipped the feet onto their heels at 1×)
TURNING_INERTIA_FACTOR = 3.0


def _upper_body_inertia(model) -> np.ndarray:
    if model.version not in _INERTIA:
        _INERTIA[model.version] = TURNING_INERTIA_FACTOR * upper_body_inertia(model)
    return _INERTIA[model.version]


def _kinematic_binding(segment, bounds, margin, limits, t_kinematic, low) -> str:
    if segment.duration > low * (1 + 1e-6):
        times = np.linspace(0.0, segment.duration, TIME_SAMPLES + 1)
        p, v, a = segment.com_profile.evaluate(times)
        zmp_room = float(bounds.margins(_checked_zmp(segment, times, p, a, limits)).min()) - margin
        vertical_room = limits.vertical_load * GRAVITY - float(np.max(np.abs(a[:, 2])))
        speed_room = (limits.max_com_speed - float(np.max(np.linalg.norm(v, axis=1)))
                      if limits.max_com_speed > 0 else math.inf)
        rooms = {"zmp": zmp_room / max(margin, 1e-3), "vertical_load": vertical_room / (limits.vertical_load * GRAVITY),
                 "com_speed": speed_room / max(limits.max_com_speed, 1e-9)}
        return min(rooms, key=rooms.get)
    return "min_duration" if segment.duration <= limits.min_duration * (1 + 1e-6) else "kinematic"


def _path_samples(segment: ComSegment, intervals: int, along_path: bool) -> tuple[np.ndarray, np.ndarray]:
    """COM (k+1, 3) and torso rpy (k+1, 3) at uniform steps of the path (rest start) or of
    time (moving start)."""
    s = np.linspace(0.0, 1.0, intervals + 1)
    if along_path:
        coms = segment.start.com + s[:, None] * (segment.target - segment.start.com)
        rpys = np.array([matrix_to_rpy(segment.start.rotation @ exp_map(si * segment.theta_target)) for si in s])
        return coms, rpys
    samples = segment.sample(s * segment.duration)
    return samples.com, samples.torso_rpy
