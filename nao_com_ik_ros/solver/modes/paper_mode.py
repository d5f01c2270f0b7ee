"""The paper's mode: COM inverse kinematics for NAO with free feet (section 4), for any two ankles.

Unknown: the torso position p in W (its orientation, ``HipYawPitch`` and the two ankles
are given; each foot's yaw is an output). The paper's own stance is double support with
the right ankle at (0, −d, 0); the same method serves any free-feet stance: a step stance,
or single support with the swing foot's ankle anywhere; and planted feet with parallel soles
under a torso with no pitch, the torso at the feet's yaw (``stance_modes``). A solve:

1. checks the stance: ankles farther apart than the legs can span and overlapping soles
   are refused from the placement alone (``sole_overlap``); a torso orientation and
   ankles that admit no posture at all raise :class:`InfeasibleStanceError`, decided from
   the legs' joint ranges (``stance_feasibility``);
2. iterates the paper's passes (``outer_iteration``): both legs in closed form for the
   torso at p (eq. 9–14), the whole-body COM X_c, and the torso shift of eq. 8 corrected
   by a Broyden estimate of how much the legs' own motion makes the COM lag the torso;
3. where a step would leave the feasible set (a joint past a limit, a leg out of reach),
   continues with the damped active-set search on the linearised limits
   (``constrained_search``) to the feasible posture whose COM is closest: converged if
   that is within tolerance, else unreachable with the binding joint named.

Every posture returned comes out of step 2's closed form at a torso position where every
joint is inside its limits: soles flat and ankles in place by construction.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from ...exceptions import InfeasibleStanceError, InvalidInputError
from ...kinematics.forward_kinematics import body_poses, com_in_torso, mass_moment
from ...kinematics.rotations import axis_angle_matrix, rpy_entries
from ...model import LEG_JOINT_NAMES, MODEL_VERSIONS, UPPER_BODY_JOINT_NAMES, NaoModel, load_model
from ..iteration.outer_iteration import Run
from ..iteration.search import search
from ..iteration.torso_update import placement_for_stance
from ..legs.leg_kinematics import LegBodies, foot_yaw
from ..numerics.array_ops import SCALAR
from ..results.result_types import ComIkResult, Explanation, InitialGuess, SolveStatus, outcome_reason
from ..results.stance_results import StanceResult
from ..stances.feasible_set import Evaluation, Stance, TorsoSpace, Vector
from ..stances.sole_overlap import check_soles_apart, paper_stance_ankles, paper_stance_apart, placement_refusal
from ..stances.stance_spec import StanceSpec
from ..stances.validation import finite_vector, leg_joint_angles, pass_budget, positive, upper_body_angles
from ..stances.stance_postures import StanceModel
from ..verdicts.stance_feasibility import FAR_REFINED, NEAR_STARTS, feasible_start
from ..verdicts.stance_witness import REFINE_LEVELS, PostureSampler
from ..verdicts.stance_feasibility import max_ankle_distance as widest_span

__all__ = ["NOMINAL_ANKLE_PITCH", "NOMINAL_HIP_PITCH", "NOMINAL_KNEE", "PaperMode"]

#: The nominal bent-knee stance solves start from (rad).
NOMINAL_HIP_PITCH, NOMINAL_KNEE, NOMINAL_ANKLE_PITCH = -0.45, 0.9, -0.45
_UPRIGHT_RANGES: dict[tuple[str, float], tuple[float, float]] = {}  # per model and HipYawPitch
_DEFAULT_DISTANCE = object()  # ankle_distance not given: 0.1 m in the paper's stance
_FAR = 1e3  # m: targets beyond are iterated on at this distance, in their direction


class PaperMode:
    """Wang & Ou's iterative COM inverse kinematics with free feet: the paper's stance
    (double support, the right ankle at (0, −d, 0)) and any other free-feet stance.

    Parameters: ``model`` "v33" | "v40" | "v50"; ``tolerance`` COM error (m) to stop at;
    ``max_iterations`` pass budget; ``hip_yaw_pitch`` the fixed shared HipYawPitch (rad).
    The model's leg bodies, joint bounds, mass and nominal stance are public attributes:
    the batch solver evaluates the same legs on arrays.
    """

    def __init__(self, model: str = "v50", tolerance: float = 5e-4, max_iterations: int = 50,
                 hip_yaw_pitch: float = 0.0) -> None:
        if not isinstance(model, str) or model not in MODEL_VERSIONS:
            raise InvalidInputError(
                "model", f"unknown NAO model {model!r}; expected one of {', '.join(MODEL_VERSIONS)}")
        self.model: NaoModel = load_model(model)
        self.tolerance = positive("tolerance", tolerance)
        self.max_iterations = pass_budget("max_iterations", max_iterations)
        hyp = float(hip_yaw_pitch) if isinstance(hip_yaw_pitch, (int, float, np.floating)) else math.nan
        joint = self.model.joints["LHipYawPitch"]
        if not (joint.lower <= hyp <= joint.upper):
            raise InvalidInputError(
                "hip_yaw_pitch", f"must be within [{joint.lower:.4f}, {joint.upper:.4f}] rad, "
                f"got {hip_yaw_pitch!r}")
        self.hip_yaw_pitch = hyp
        self.legs = (LegBodies.from_model(self.model, "L"), LegBodies.from_model(self.model, "R"))
        self.hyp_rotations = tuple(axis_angle_matrix(leg.hip_yaw_pitch_axis, hyp) for leg in self.legs)
        hyp_transposed = tuple(None if hyp == 0.0 else tuple(h.T.ravel().tolist())
                               for h in self.hyp_rotations)
        self.hips_in_pelvis = tuple(tuple((h.T @ leg.hip_origin).tolist())
                                     for h, leg in zip(self.hyp_rotations, self.legs))
        self.mass = self.model.total_mass
        self.space = TorsoSpace(self.legs, hyp_transposed, self.hips_in_pelvis, self.mass)
        self.max_ankle_distance = widest_span(self.space, self.model.legs.hip_offset_y)
        self.lower, self.upper = self.space.lower, self.space.upper
        self._fixed_moment_cache: dict[tuple[float, ...], np.ndarray] = {}
        self._upright_range: Optional[tuple[float, float]] = None  # see _upright_ankle_distances
        self._stance_model: Optional[StanceModel] = None  # see stance_model
        self._sampler: Optional[PostureSampler] = None  # see _closer_look
        self.zero_pose_moment: Optional[np.ndarray] = None
        self.zero_pose_moment = self._fixed_moment(None)
        self.nominal_com_t, self.nominal_ankles = self._nominal_com_in_torso()
        self.initial_inverse_jacobian = self._nominal_inverse_jacobian()
        self._upright_ankle_distances()  # now, not in the first impossible request's time

    # ------------------------------------------------------------------ the solve

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float], ankle_distance: Any,
              initial: InitialGuess = None, upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None, time_budget: Optional[float] = None,
              checkpoint: Optional[Callable[[], None]] = None) -> ComIkResult:
        """Leg angles putting the whole-body COM at ``com`` (m, in W) in the paper's stance.

        ``torso_rpy`` is the torso orientation in W (R = Rz·Ry·Rx, rad), ``ankle_distance``
        the distance d (m) of the right ankle at (0, −d, 0); the other arguments are
        :meth:`ComIkSolver.solve`'s. A warm-started solve that ends ``unreachable``
        returns the cold solve's answer. Raises :class:`InvalidInputError` on bad input
        and :class:`InfeasibleStanceError` when no double-support posture exists."""
        started = time.perf_counter()
        target = finite_vector("com", com, 3)
        rpy = finite_vector("torso_rpy", torso_rpy, 3)
        d = positive("ankle_distance", ankle_distance)
        if d > self.max_ankle_distance:
            raise InfeasibleStanceError(
                "ankle_distance", f"no double-support posture exists with the ankles {d} m apart: "
                f"more than the legs can ever span ({self.max_ankle_distance:.4f} m, both straight out sideways)")
        # the feet's yaws are outputs: checked at the torso's (``sole_overlap``)
        if not paper_stance_apart(d, rpy[2], self.model.version):
            check_soles_apart("ankle_distance", paper_stance_ankles(d), (rpy[2], rpy[2]), self.model.version)
        return self.solve_checked(started, target, rpy, StanceSpec("free", "double", (0.0, -d, 0.0), 0.0), initial,
                                  upper_body, max_iterations, time_budget, checkpoint)

    def solve_stance(self, com: Sequence[float], torso_rpy: Sequence[float], spec: StanceSpec,
                     initial: InitialGuess = None, upper_body: Optional[Mapping[str, float]] = None,
                     max_iterations: Optional[int] = None, time_budget: Optional[float] = None,
                     checkpoint: Optional[Callable[[], None]] = None,
                     started: Optional[float] = None) -> StanceResult:
        """:meth:`solve` for any free-feet stance ``spec`` (``stance_spec``): a
        :class:`StanceResult`. Raises :class:`InfeasibleStanceError` naming the field: the
        other ankle's place (``other_ankle``, or ``ankle_distance`` for feet side by side)
        when the stance has no posture even with the torso upright, else ``torso_rpy``."""
        started = time.perf_counter() if started is None else started
        target = finite_vector("com", com, 3)
        rpy = finite_vector("torso_rpy", torso_rpy, 3)
        refusal = placement_refusal(spec, rpy[2], self.max_ankle_distance, self.model.version)
        if refusal is not None:
            raise refusal
        return self.solve_checked(started, target, rpy, spec, initial, upper_body, max_iterations, time_budget,
                                  checkpoint)

    def solve_checked(self, started: float, target: Vector, rpy: tuple[float, float, float], spec: StanceSpec,
                      initial: InitialGuess, upper_body: Optional[Mapping[str, float]], max_iterations: Optional[int],
                      time_budget: Optional[float], checkpoint: Optional[Callable[[], None]]) -> ComIkResult:
        """The solve of a checked ``target`` (m), ``rpy`` and ``spec`` whose placement passed
        (``started``: ``time.perf_counter()`` at the call). ``spec`` may be planted feet that
        ``StanceModes.free_feet`` holds for, solved here at h = 0: the result (or the error)
        then says so."""
        budget = self.max_iterations if max_iterations is None else pass_budget("max_iterations", max_iterations)
        deadline = math.inf
        if time_budget is not None:
            deadline = started + positive("time_budget", time_budget)
        stance = self.space.stance(_within_reach_of_numbers(target), rpy_entries(*rpy), spec.ankles,
                                   self._fixed_moment(upper_body))
        p0, h0 = self.initial_position(stance, spec, initial)
        held = getattr(initial, "warm_posture", None)
        held = held[2] if held is not None and held[0] is self.space and held[1] == stance.frames else None
        run = self._run(stance, p0, h0, rpy, spec, budget, deadline, checkpoint, held)
        if initial is not None and run.stalled:
            # the verdict of the request alone: the cold solve's, with the same pass budget
            # (no deadline: a time budget would make it depend on the machine)
            run = self._run(stance, self.initial_position(stance, spec, None)[0], self.initial_inverse_jacobian,
                            rpy, spec, budget, math.inf, checkpoint)
        result = self._result(run, stance, rpy, spec, target)
        result.solve_time = time.perf_counter() - started
        return result

    def describe_binding(self, name: str, angles: Mapping[str, float]) -> str:
        """"LAnkleRoll at its lower limit (-22.79°)", or what a stretched leg means."""
        if name.endswith("Leg"):
            return f"{'left' if name[0] == 'L' else 'right'} leg fully stretched (ankle out of reach)"
        joint = self.model.joints[name]
        value = angles[name]
        which = "upper" if abs(joint.upper - value) < abs(value - joint.lower) else "lower"
        bound = joint.upper if which == "upper" else joint.lower
        return f"{name} at its {which} limit ({math.degrees(bound):.2f}°)"

    # ------------------------------------------------------------------ the search

    def _run(self, stance: Stance, p0: Vector, h0: tuple[float, ...], rpy: tuple[float, float, float],
             spec: StanceSpec, budget: int, deadline: float, checkpoint: Optional[Callable[[], None]] = None,
             held: Optional[Evaluation] = None) -> Run:
        """One search from p0 (``held``: the posture there, a warm start's): eq. 8 while free,
        the constrained search where a limit binds, and restarts where the feasible set has
        several local optima."""
        run = Run(self.space, stance, self.tolerance, budget, deadline, h0, self.initial_inverse_jacobian,
                  checkpoint)
        ev = held or self.space.evaluate(stance, p0)
        if not ev.feasible:
            # the closer look where the paper stance's measured sampled check does not carry over
            closer = None if spec.is_paper else (lambda: self._closer_look(rpy, spec))
            check = feasible_start(self.space, stance, self.nominal_torso_position(stance.r, spec.ankles), closer)
            if check.start is None:
                raise self.infeasible_stance(rpy, spec, check.binding)
            ev = check.start
        search(run, ev)
        return run

    @property
    def stance_model(self) -> StanceModel:
        """The model's data for stances where HipYawPitch turns (planted feet) and for the
        joint-space samplers: built on first use, one per solver."""
        if self._stance_model is None:
            self._stance_model = StanceModel(self.model)
        return self._stance_model

    def _closer_look(self, rpy: tuple[float, float, float], spec: StanceSpec) -> list[Vector]:
        """Torso positions to check and project from when the stance's samples just miss:
        ``stance_witness``'s free-feet samples, zoomed in on the nearest (``refine``), and
        the nearest of those; none when even the zoomed samples miss by ``FAR_REFINED``."""
        if self._sampler is None:
            self._sampler = PostureSampler(self.stance_model)
            self._sampler.keep_nearest = NEAR_STARTS
        sampler = self._sampler
        found = sampler.free(rpy[0], rpy[1], rpy[2], self.hip_yaw_pitch, spec.ankles)
        if found is not None:
            return [found.p]
        candidates = sampler.refine(REFINE_LEVELS)
        if not candidates and sampler.miss >= FAR_REFINED:
            return []
        return [c.p for c in candidates + sampler.nearest]

    def infeasible_stance(self, rpy: tuple[float, float, float], spec: StanceSpec,
                          binding: str) -> InfeasibleStanceError:
        """Which input makes the stance impossible: the ankles' placement if it is
        impossible even with the torso upright, else the orientation (planted feet with no
        torso pitch, ``StanceModes.free_feet``: worded as the planted verdict words it)."""
        if not spec.is_paper:
            upright = self.space.stance((0.0, 0.0, 0.0), rpy_entries(0.0, 0.0, 0.0), spec.ankles, self.zero_pose_moment)
            possible = feasible_start(self.space, upright, self.nominal_torso_position(upright.r, spec.ankles),
                                      lambda: self._closer_look((0.0, 0.0, 0.0), spec)).start is not None
            return InfeasibleStanceError("torso_rpy" if possible else spec.ankle_field,
                                         spec.no_posture(rpy, f"binding: {binding}"))
        d = -spec.other_ankle[1]
        lowest, highest = self._upright_ankle_distances()
        if not lowest <= d <= highest:
            return InfeasibleStanceError(
                "ankle_distance", f"no double-support posture exists with the ankles {d:.4f} m apart "
                f"(binding: {binding}; upright, the ankles can be {lowest:.4f}–{highest:.4f} m apart)")
        return InfeasibleStanceError(
            "torso_rpy", f"no double-support posture exists with the torso at roll/pitch/yaw "
            f"{[round(v, 4) for v in rpy]} rad and the ankles {d:.4f} m apart (binding: {binding})")

    def _upright_ankle_distances(self) -> tuple[float, float]:
        """The ankle distances (m) at which an upright torso admits double support, found
        once per model by bisection on the stance check (an interval: the legs spread by
        hip roll)."""
        key = (self.model.version, self.hip_yaw_pitch)
        if self._upright_range is None:
            self._upright_range = _UPRIGHT_RANGES.get(key)
        if self._upright_range is None:
            def possible(d: float) -> bool:
                ankles = paper_stance_ankles(d)
                upright = self.space.stance((0.0, 0.0, 0.0), rpy_entries(0.0, 0.0, 0.0), ankles, self.zero_pose_moment)
                return feasible_start(self.space, upright,
                                      self.nominal_torso_position(upright.r, ankles)).start is not None

            def edge(inside: float, outside: float) -> float:
                while abs(outside - inside) > 1e-5:
                    mid = 0.5 * (inside + outside)
                    inside, outside = (mid, outside) if possible(mid) else (inside, mid)
                return inside

            lowest = 0.0 if possible(1e-6) else edge(0.1, 1e-6)
            self._upright_range = _UPRIGHT_RANGES[key] = (lowest, edge(0.1, self.max_ankle_distance))
        return self._upright_range

    # ------------------------------------------------------------------ set-up

    def _fixed_moment(self, upper_body: Optional[Mapping[str, float]]) -> np.ndarray:
        """Σ m·r in the torso frame of everything that moves with the torso: torso, head,
        arms (at ``upper_body`` angles), both pelvis bodies; plus the legs' mass at the hips."""
        if not upper_body and self.zero_pose_moment is not None:
            return self.zero_pose_moment
        angles = upper_body_angles(upper_body)
        cached = self._fixed_moment_cache.get(angles)
        if cached is not None:
            return cached
        model = self.model
        # taken as given, not clamped: they are measured (or the zero pose, where the elbow
        # rolls sit 2° outside their limits), and only their mass distribution matters here
        q = dict(zip(UPPER_BODY_JOINT_NAMES, angles))
        q["LHipYawPitch"] = q["RHipYawPitch"] = self.hip_yaw_pitch
        moment = mass_moment(model, q, UPPER_BODY_JOINT_NAMES + ("LHipYawPitch", "RHipYawPitch"))
        for leg in self.legs:
            moment = moment + leg.moving_mass * leg.hip_origin
        if len(self._fixed_moment_cache) > 64:
            self._fixed_moment_cache.clear()
        self._fixed_moment_cache[angles] = moment
        return moment

    def _nominal_com_in_torso(self) -> tuple[tuple[float, float, float], tuple]:
        """The nominal bent-knee posture's COM and ankles, in the torso frame."""
        q = {}
        for side in "LR":
            q[side + "HipYawPitch"] = self.hip_yaw_pitch
            q[side + "HipPitch"] = NOMINAL_HIP_PITCH
            q[side + "KneePitch"] = NOMINAL_KNEE
            q[side + "AnklePitch"] = NOMINAL_ANKLE_PITCH
        poses = body_poses(self.model, q)
        return (tuple(com_in_torso(self.model, q).tolist()),
                tuple(tuple(float(v) for v in poses[side + "AnkleRoll"][1]) for side in "LR"))

    def nominal_torso_position(self, r: tuple[float, ...], ankles: tuple[Vector, Vector]) -> Vector:
        """Torso position that puts the hips' midpoint above the (left, right) ankles'
        midpoint at the nominal height (``r`` the torso rotation T→W, 9 entries)."""
        legs = self.model.legs
        height = legs.thigh_length * math.cos(NOMINAL_HIP_PITCH) + legs.tibia_length * math.cos(
            NOMINAL_HIP_PITCH + NOMINAL_KNEE)
        hz = legs.hip_offset_z
        (lx, ly, lz), (rx, ry, rz) = ankles
        return (0.5 * (lx + rx) - r[2] * hz, 0.5 * (ly + ry) - r[5] * hz, 0.5 * (lz + rz) + height - r[8] * hz)

    def nominal_posture(self, rotation: np.ndarray,
                        ankles: tuple[Vector, Vector]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nominal bent-knee leg angles (12, LEG_JOINT_NAMES order; inside every limit),
        the nominal torso position for this orientation and the COM they give in W — what
        a batch row with no feasible posture holds."""
        side = (self.hip_yaw_pitch, 0.0, NOMINAL_HIP_PITCH, NOMINAL_KNEE, NOMINAL_ANKLE_PITCH, 0.0)
        p = np.array(self.nominal_torso_position(tuple(rotation.ravel().tolist()), ankles))
        return np.array(side + side), p, p + rotation @ np.array(self.nominal_com_t)

    def _nominal_inverse_jacobian(self) -> tuple[float, ...]:
        """(∂X_c/∂p)⁻¹ by central differences at the nominal upright stance."""
        ankles = paper_stance_ankles(0.1)
        stance = self.space.stance((0.0, 0.0, 0.0), rpy_entries(0.0, 0.0, 0.0), ankles, self.zero_pose_moment)
        p = np.array(self.nominal_torso_position(stance.r, ankles))
        jac = np.empty((3, 3))
        for i in range(3):
            dp = np.zeros(3)
            dp[i] = 1e-5
            plus = self.space.com(stance, self.space.evaluate(stance, tuple((p + dp).tolist())))
            minus = self.space.com(stance, self.space.evaluate(stance, tuple((p - dp).tolist())))
            jac[:, i] = (np.array(plus) - np.array(minus)) / 2e-5
        return tuple(np.linalg.inv(jac).ravel().tolist())

    def initial_position(self, stance: Stance, spec: StanceSpec,
                         initial: InitialGuess) -> tuple[Vector, tuple[float, ...]]:
        """The torso position a solve starts from, and its H."""
        if isinstance(initial, ComIkResult):
            return tuple(float(v) for v in initial.torso_position), initial.inverse_jacobian
        h0 = self.initial_inverse_jacobian
        if initial is None:
            # eq. 8 from the nominal bent-knee posture, with the legs' response to where the
            # ankles are
            return placement_for_stance(stance.r, self.nominal_com_t, self.nominal_ankles, h0,
                                        spec.ankles, stance.target), h0
        q = leg_joint_angles(initial)
        q["LHipYawPitch"] = q["RHipYawPitch"] = self.hip_yaw_pitch
        return self.torso_on_support(q, spec, stance.rotation), h0

    def torso_on_support(self, q: dict[str, float], spec: StanceSpec, rotation: np.ndarray) -> Vector:
        """The torso position (torso rotation ``rotation``, 3×3) that puts the support sole
        flat at its place under the leg joint angles ``q``: a warm start from angles."""
        side = 1 if spec.support == "right" else 0
        ankle = body_poses(self.model, q)[("LAnkleRoll", "RAnkleRoll")[side]][1]
        return tuple((np.array(spec.ankles[side]) - rotation @ ankle).tolist())

    # ------------------------------------------------------------------ results

    def _result(self, run: Run, stance: Stance, rpy: tuple[float, float, float],
                spec: StanceSpec, target: Vector) -> ComIkResult:
        best = run.best
        left, right = best.legs
        hyp = self.hip_yaw_pitch
        joint_positions = dict(zip(LEG_JOINT_NAMES, (hyp, *left[:5], hyp, *right[:5])))
        com = self.space.com(stance, best)
        tx, ty, tz = target
        error = math.hypot(tx - com[0], ty - com[1], tz - com[2])
        status = (SolveStatus.CONVERGED if error <= self.tolerance else
                  SolveStatus.UNREACHABLE if run.stalled else SolveStatus.MAX_ITERATIONS)
        space = self.space

        def explain() -> Explanation:
            bindings = space.bindings(best, at_least_one=status is SolveStatus.UNREACHABLE)
            return Explanation(
                reason=self._reason(run, status, error, bindings),
                foot_yaw=(foot_yaw(stance.frames[0], left, SCALAR), foot_yaw(stance.frames[1], right, SCALAR)),
                binding_joint=bindings[0] if bindings else None,
                error_history=[math.hypot(tx - c[0], ty - c[1], tz - c[2]) for c in run.history])

        fields = dict(
            status=status, joint_positions=joint_positions, com_error=error, com=np.array(com),
            iterations=run.passes, torso_position=np.array(best.p), target=np.array(target),
            torso_rpy=rpy, ankle_distance=spec.ankle_distance, model=self.model.version, _explain=explain,
            # a warm start inherits H only from a free descent: secants taken along a clamped
            # boundary describe the boundary, not the COM's response to the torso
            inverse_jacobian=run.h if run.free else self.initial_inverse_jacobian,
            warm_posture=(self.space, stance.frames, best))
        if spec.is_paper:
            return ComIkResult(**fields)
        return StanceResult(**fields, feet=spec.feet, support=spec.support, other_ankle=spec.other_ankle,
                            other_foot_yaw=spec.other_foot_yaw if spec.feet == "planted" else None,
                            ankles=spec.ankles, bearing=spec.bearing)

    def _reason(self, run: Run, status: SolveStatus, error: float, bindings: list[str]) -> str:
        """The human-readable outcome of a solve ending in ``status``."""
        angles = {}
        for leg, sol in zip(self.legs, run.best.legs):
            angles.update(zip(leg.names, sol[:5]))
        described = "; ".join(self.describe_binding(b, angles) for b in bindings)
        return outcome_reason(status, error, run.passes, described)


def _within_reach_of_numbers(target: Vector) -> Vector:
    """The target, or for one farther than _FAR the point at _FAR in its direction: the
    closest feasible posture is the same to rounding, and squares of 1e155 m overflow."""
    norm = math.hypot(*target)
    if norm <= _FAR:
        return target
    return tuple(v / norm * _FAR for v in target)
