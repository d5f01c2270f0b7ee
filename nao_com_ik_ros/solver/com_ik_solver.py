"""Centre-of-mass inverse kinematics for NAO in double support (paper section 4).

Unknown: the torso position p in W (its orientation and the two ankles are given).
Each pass (eq. 8–14):
1. solve both legs in closed form for the torso at p (``leg_kinematics``, eq. 9–14);
2. compute the whole-body COM X_c of that posture;
3. shift the torso by the COM error (eq. 8), corrected by a Broyden estimate of how
   much the legs' own motion makes the COM lag the torso (``torso_update``).

Every posture the solver returns comes out of step 1 at a torso position where every
joint is inside its limits: soles flat and ankles in place by construction. When a
step would leave that feasible set, the torso is clamped back onto it (a projection
along the binding constraint's gradient), and the solver continues with the damped
LM of section 2 on the torso position, clamped the same way, until the COM error stops
falling: then the target is unreachable, and the result is the feasible posture whose
COM came closest, with the binding joint named.
"""
from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, NamedTuple, Optional, Sequence, Union

import numpy as np
from scipy.linalg import null_space

from ..exceptions import InfeasibleStanceError, InvalidInputError
from ..kinematics.forward_kinematics import body_poses
from ..kinematics.rotations import axis_angle_matrix, rpy_entries
from ..model import LEG_JOINT_NAMES, MODEL_VERSIONS, UPPER_BODY_JOINT_NAMES, NaoModel, load_model
from .array_ops import SCALAR
from .leg_kinematics import LegBodies, LegFrame, LegSolution, leg_frame, solve_leg
from .levenberg_marquardt import levenberg_marquardt
from .torso_update import IDENTITY, broyden_update, torso_shift

#: The nominal bent-knee stance solves start from (rad), and its torso height check.
NOMINAL_HIP_PITCH, NOMINAL_KNEE, NOMINAL_ANKLE_PITCH = -0.45, 0.9, -0.45
_LIMIT_MARGIN = 1e-9  # rad kept inside a bound after a clamp, so outputs never touch it
_IMPROVEMENT_TOLERANCE = 1e-6  # m: a damped step gaining less than this ends the search
_BINDING_TOLERANCE = 1e-4  # rad within which a limit counts as binding in a result
_NEAR_LIMIT = 1e-5  # rad within which the damped LM treats a limit as active
_MAX_INVERSE_JACOBIAN = 5.0  # largest entry of H believed (the model's is ≈ 1.3·I)
_FAR = 1e3  # m: targets beyond are iterated on at this distance, in their direction
#: Offsets (m) from the nominal stance of the restarts for unreachable targets.
_RESTART_OFFSETS = tuple(np.array(v) for v in (
    (0.0, 0.0, 0.0), (0.0, 0.0, -0.04), (0.04, 0.0, -0.02), (-0.04, 0.0, -0.02),
    (0.0, 0.03, -0.02), (0.0, -0.03, -0.02)))  # rad (or m of reach) within which a constraint counts as binding


class SolveStatus(str, enum.Enum):
    """How a solve ended."""

    CONVERGED = "converged"  #: COM error ≤ tolerance
    MAX_ITERATIONS = "max_iterations"  #: pass or time budget used up, error still falling
    UNREACHABLE = "unreachable"  #: error stopped falling above tolerance: a limit binds

    def __str__(self) -> str:
        return self.value


@dataclass(slots=True)
class ComIkResult:
    """One solve. Positions in W (m), angles in rad.

    ``reason``, ``foot_yaw``, ``binding_joint`` and ``error_history`` are worked out on
    first access: a controller at 100 Hz that reads only the joints does not pay for them.
    """

    status: SolveStatus
    joint_positions: dict[str, float]  #: the 12 leg joints
    com_error: float  #: ‖target − COM‖ of the returned posture (m)
    com: np.ndarray  #: COM of the returned posture in W
    iterations: int  #: passes (each one leg solution + COM)
    torso_position: np.ndarray  #: torso origin in W
    target: np.ndarray
    torso_rpy: tuple[float, float, float]
    ankle_distance: float
    model: str
    solve_time: float = 0.0  #: wall time of the solve (s)
    inverse_jacobian: tuple[float, ...] = field(default=IDENTITY, repr=False)  #: warm-start state
    _explain: Optional[Callable[[], "_Explanation"]] = field(default=None, repr=False, compare=False)
    _explanation: Optional["_Explanation"] = field(default=None, repr=False, compare=False)

    def _explained(self) -> "_Explanation":
        if self._explanation is None:
            self._explanation, self._explain = self._explain(), None
        return self._explanation

    @property
    def reason(self) -> str:
        """Human-readable outcome; names the binding joint or leg when unreachable."""
        return self._explained().reason

    @property
    def foot_yaw(self) -> tuple[float, float]:
        """(left, right) yaw of each sole about W's z (rad)."""
        return self._explained().foot_yaw

    @property
    def binding_joint(self) -> Optional[str]:
        """The joint (or "LLeg"/"RLeg" at full stretch) that binds, if any."""
        return self._explained().binding_joint

    @property
    def error_history(self) -> list[float]:
        """COM error of the posture held after each pass (m), non-increasing."""
        return self._explained().error_history

    @property
    def converged(self) -> bool:
        return self.status is SolveStatus.CONVERGED


class _Explanation(NamedTuple):
    reason: str
    foot_yaw: tuple[float, float]
    binding_joint: Optional[str]
    error_history: list[float]


@dataclass
class BatchResult:
    """Many solves (N targets); joint_positions columns follow ``joint_names``."""

    status: np.ndarray  #: (N,) of SolveStatus values as str
    com_error: np.ndarray  #: (N,) m
    iterations: np.ndarray  #: (N,)
    joint_positions: np.ndarray  #: (N, 12) rad
    joint_names: tuple[str, ...]
    com: np.ndarray  #: (N, 3)
    torso_position: np.ndarray  #: (N, 3)


InitialGuess = Union[None, ComIkResult, Mapping[str, float]]
Vector = tuple[float, float, float]


# --------------------------------------------------------------------------- validation

def _finite_vector(field_name: str, value: Any, size: int) -> tuple[float, ...]:
    kind = type(value)
    if kind is np.ndarray and value.shape == (size,) and value.dtype == np.float64:
        value, kind = value.tolist(), list  # a float array is as good as a list of floats
    if (kind is tuple or kind is list) and len(value) == 3 == size:
        x, y, z = value  # the common case, checked without numpy or generators
        if (type(x) is float or type(x) is int) and (type(y) is float or type(y) is int) \
                and (type(z) is float or type(z) is int) and math.isfinite(x + y + z):
            return (float(x), float(y), float(z))
    if isinstance(value, (str, bytes)) or any(isinstance(v, (str, bytes, bool)) for v in np.ravel(
            np.asarray(value, dtype=object))):
        raise InvalidInputError(field_name, f"expected {size} numbers, got {value!r}")
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(field_name, f"expected {size} numbers, got {value!r}") from None
    if v.shape != (size,):
        raise InvalidInputError(field_name, f"expected {size} numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise InvalidInputError(field_name, f"must be finite, got {v.tolist()}")
    return tuple(v.tolist())


def _positive(field_name: str, value: Any) -> float:
    if isinstance(value, (str, bytes, bool)):
        raise InvalidInputError(field_name, f"expected a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(field_name, f"expected a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidInputError(field_name, f"must be a finite number > 0, got {v}")
    return v


# --------------------------------------------------------------------------- the solver

@dataclass(slots=True)
class _Stance:
    """Everything fixed during one solve: the two legs' frames and the COM's constant part."""

    r: tuple[float, ...]  #: torso orientation T→W, row-major
    frames: tuple[LegFrame, LegFrame]
    com_offset: Vector  #: R·(moment of bodies fixed to the torso)/M
    target: Vector

    @property
    def rotation(self) -> np.ndarray:
        return np.array(self.r).reshape(3, 3)


@dataclass(slots=True)
class _Evaluation:
    """The legs solved at one torso position, and their constraint violations."""

    p: Vector
    legs: tuple[LegSolution, LegSolution]
    violation: float  #: largest violation (rad, or m of reach); ≤ 0 when feasible
    binding: tuple[int, int, int]  #: (leg, joint index or -1 for reach, +1 upper / −1 lower)

    @property
    def feasible(self) -> bool:
        return self.violation <= 0.0


class ComIkSolver:
    """Wang & Ou's iterative COM inverse kinematics for NAO standing on both feet.

    Parameters: ``model`` "v33" | "v40" | "v50"; ``tolerance`` COM error (m) to stop at;
    ``max_iterations`` pass budget; ``hip_yaw_pitch`` the fixed shared HipYawPitch (rad).
    """

    def __init__(self, model: str = "v50", tolerance: float = 5e-4, max_iterations: int = 50,
                 hip_yaw_pitch: float = 0.0) -> None:
        if not isinstance(model, str) or model not in MODEL_VERSIONS:
            raise InvalidInputError(
                "model", f"unknown NAO model {model!r}; expected one of {', '.join(MODEL_VERSIONS)}")
        self.model: NaoModel = load_model(model)
        self.tolerance = _positive("tolerance", tolerance)
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) \
                or max_iterations < 1:
            raise InvalidInputError("max_iterations", f"must be an integer ≥ 1, got {max_iterations!r}")
        self.max_iterations = int(max_iterations)
        hyp = float(hip_yaw_pitch) if isinstance(hip_yaw_pitch, (int, float, np.floating)) else math.nan
        joint = self.model.joints["LHipYawPitch"]
        if not (joint.lower <= hyp <= joint.upper):
            raise InvalidInputError(
                "hip_yaw_pitch", f"must be within [{joint.lower:.4f}, {joint.upper:.4f}] rad, "
                f"got {hip_yaw_pitch!r}")
        self.hip_yaw_pitch = hyp
        self._legs = (LegBodies.from_model(self.model, "L"), LegBodies.from_model(self.model, "R"))
        self._hyp_rotations = tuple(axis_angle_matrix(leg.hip_yaw_pitch_axis, hyp) for leg in self._legs)
        self._hyp_transposed = tuple(None if hyp == 0.0 else tuple(h.T.ravel().tolist())
                                     for h in self._hyp_rotations)
        self._hips_in_pelvis = tuple(tuple((h.T @ leg.hip_origin).tolist())
                                     for h, leg in zip(self._hyp_rotations, self._legs))
        self._mass = self.model.total_mass
        self._inverse_mass = 1.0 / self._mass
        legs = self.model.legs
        self._max_ankle_distance = 2.0 * (legs.hip_offset_y + legs.thigh_length + legs.tibia_length)
        self._lower = self._legs[0].lower + self._legs[1].lower
        self._upper = self._legs[0].upper + self._legs[1].upper
        self._lower_slack = tuple(v + _BINDING_TOLERANCE for v in self._lower)
        self._upper_slack = tuple(v - _BINDING_TOLERANCE for v in self._upper)
        self._upper_cache: dict[tuple[float, ...], np.ndarray] = {}
        self._fixed_moment_cache: dict[tuple[float, ...], np.ndarray] = {}
        self._zero_pose_moment: Optional[np.ndarray] = None
        self._zero_pose_moment = self._fixed_moment(None)
        self._nominal_com_t = tuple(self._nominal_com_in_torso().tolist())
        self._initial_inverse_jacobian = self._nominal_inverse_jacobian()

    # ------------------------------------------------------------------ public API

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float] = (0.0, 0.0, 0.0),
              ankle_distance: float = 0.1, initial: InitialGuess = None, *,
              upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None,
              time_budget: Optional[float] = None) -> ComIkResult:
        """Leg angles putting the whole-body COM at ``com`` (m, in W).

        ``torso_rpy`` is the torso orientation in W (R = Rz·Ry·Rx, rad), ``ankle_distance``
        the distance d (m) of the right ankle at (0, −d, 0). ``initial`` warm-starts from a
        previous result or from leg joint angles; ``upper_body`` gives head and arm
        angles counted in the COM (0 where missing). ``max_iterations`` and
        ``time_budget`` (s) bound this call. Raises :class:`InvalidInputError` on bad input
        and :class:`InfeasibleStanceError` when no double-support posture exists at all.
        """
        started = time.perf_counter()
        target = _finite_vector("com", com, 3)
        rpy = _finite_vector("torso_rpy", torso_rpy, 3)
        d = _positive("ankle_distance", ankle_distance)
        if d > self._max_ankle_distance:
            raise InfeasibleStanceError(
                "ankle_distance", f"{d} m is more than the legs can ever span "
                f"({self._max_ankle_distance:.4f} m: both legs straight out sideways)")
        budget = self.max_iterations if max_iterations is None else max_iterations
        if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
            raise InvalidInputError("max_iterations", f"must be an integer ≥ 1, got {max_iterations!r}")
        deadline = math.inf
        if time_budget is not None:
            deadline = started + _positive("time_budget", time_budget)
        stance = self._stance(_within_reach_of_numbers(target), rpy, d, self._fixed_moment(upper_body))
        p0, h0 = self._initial_position(stance, initial, d)
        run = _Run(self, stance, int(budget), deadline, h0)
        run.solve(p0, rpy, d)
        result = self._result(run, stance, rpy, d, target)
        result.solve_time = time.perf_counter() - started
        return result

    def solve_batch(self, coms: Any, torso_rpys: Any, ankle_distances: Any) -> BatchResult:
        """Many targets at once: arrays (N, 3), (N, 3), (N,). See :mod:`.batch`."""
        from .batch import solve_batch  # the vectorised path lives in its own module

        return solve_batch(self, coms, torso_rpys, ankle_distances)

    # ------------------------------------------------------------------ stance set-up

    def _fixed_moment(self, upper_body: Optional[Mapping[str, float]]) -> np.ndarray:
        """Σ m·r in the torso frame of everything that moves with the torso: torso, head,
        arms (at ``upper_body`` angles), both pelvis bodies; plus the legs' mass at the hips."""
        if not upper_body and self._zero_pose_moment is not None:
            return self._zero_pose_moment
        angles = tuple(float((upper_body or {}).get(n, 0.0)) for n in UPPER_BODY_JOINT_NAMES)
        if upper_body:
            unknown = set(upper_body) - set(UPPER_BODY_JOINT_NAMES) - set(LEG_JOINT_NAMES)
            if unknown:
                raise InvalidInputError("upper_body", f"unknown joint names {sorted(unknown)}")
            if not all(math.isfinite(a) for a in angles):
                raise InvalidInputError("upper_body", "joint angles must be finite")
        cached = self._fixed_moment_cache.get(angles)
        if cached is not None:
            return cached
        model = self.model
        # taken as given, not clamped: they are measured (or the zero pose, where the elbow
        # rolls sit 2° outside their limits), and only their mass distribution matters here
        q = dict(zip(UPPER_BODY_JOINT_NAMES, angles))
        q["LHipYawPitch"] = q["RHipYawPitch"] = self.hip_yaw_pitch
        poses = body_poses(model, q)
        moment = model.torso_mass * np.asarray(model.torso_com)
        for name in UPPER_BODY_JOINT_NAMES + ("LHipYawPitch", "RHipYawPitch"):
            rot, pos = poses[name]
            moment = moment + model.joints[name].mass * (pos + rot @ np.asarray(model.joints[name].com))
        for leg in self._legs:
            moment = moment + leg.moving_mass * leg.hip_origin
        if len(self._fixed_moment_cache) > 64:
            self._fixed_moment_cache.clear()
        self._fixed_moment_cache[angles] = moment
        return moment

    def _stance(self, target: Sequence[float], rpy: Sequence[float], d: float,
                fixed_moment: np.ndarray) -> _Stance:
        r = rpy_entries(*rpy)
        frames = (leg_frame(r, (0.0, 0.0, 0.0), self._hyp_transposed[0], self._hips_in_pelvis[0]),
                  leg_frame(r, (0.0, -d, 0.0), self._hyp_transposed[1], self._hips_in_pelvis[1]))
        fx, fy, fz = fixed_moment.tolist()
        k = self._inverse_mass
        fx, fy, fz = fx * k, fy * k, fz * k
        offset = (r[0] * fx + r[1] * fy + r[2] * fz, r[3] * fx + r[4] * fy + r[5] * fz,
                  r[6] * fx + r[7] * fy + r[8] * fz)
        return _Stance(r, frames, offset, tuple(target))

    def _nominal_com_in_torso(self) -> np.ndarray:
        from ..kinematics.forward_kinematics import com_in_torso

        q = {}
        for side in "LR":
            q[side + "HipYawPitch"] = self.hip_yaw_pitch
            q[side + "HipPitch"] = NOMINAL_HIP_PITCH
            q[side + "KneePitch"] = NOMINAL_KNEE
            q[side + "AnklePitch"] = NOMINAL_ANKLE_PITCH
        return com_in_torso(self.model, q)

    def _nominal_torso_position(self, rotation: np.ndarray, d: float) -> np.ndarray:
        """Torso position that puts the hips' midpoint above the ankles' at the nominal height."""
        legs = self.model.legs
        height = legs.thigh_length * math.cos(NOMINAL_HIP_PITCH) + legs.tibia_length * math.cos(
            NOMINAL_HIP_PITCH + NOMINAL_KNEE)
        hip_mid = np.array([0.0, 0.0, legs.hip_offset_z])
        return np.array([0.0, -d / 2.0, height]) - rotation @ hip_mid

    def _nominal_inverse_jacobian(self) -> tuple[float, ...]:
        """(∂X_c/∂p)⁻¹ by central differences at the nominal upright stance."""
        stance = self._stance(np.zeros(3), np.zeros(3), 0.1, self._fixed_moment(None))
        p = self._nominal_torso_position(np.eye(3), 0.1)
        jac = np.empty((3, 3))
        for i in range(3):
            dp = np.zeros(3)
            dp[i] = 1e-5
            jac[:, i] = (np.array(self._com(stance, self._evaluate(stance, tuple(p + dp))))
                         - np.array(self._com(stance, self._evaluate(stance, tuple(p - dp))))) / 2e-5
        return tuple(np.linalg.inv(jac).ravel().tolist())

    def _initial_position(self, stance: _Stance, initial: InitialGuess,
                          d: float) -> tuple[np.ndarray, tuple[float, ...]]:
        if isinstance(initial, ComIkResult):
            return tuple(float(v) for v in initial.torso_position), initial.inverse_jacobian
        h0 = self._initial_inverse_jacobian
        if initial is None:
            # eq. 8 from the nominal bent-knee posture: the torso placed so that, were the COM
            # fixed in the body, it would be on target
            r, (cx, cy, cz), (tx, ty, tz) = stance.r, self._nominal_com_t, stance.target
            return (tx - (r[0] * cx + r[1] * cy + r[2] * cz), ty - (r[3] * cx + r[4] * cy + r[5] * cz),
                    tz - (r[6] * cx + r[7] * cy + r[8] * cz)), h0
        if not isinstance(initial, Mapping):
            raise InvalidInputError("initial", "expected None, a ComIkResult or a mapping of joint angles")
        q = {}
        for name, value in initial.items():
            if name not in LEG_JOINT_NAMES:
                raise InvalidInputError("initial", f"unknown leg joint {name!r}")
            if not math.isfinite(float(value)):
                raise InvalidInputError("initial", f"{name} must be finite")
            q[name] = float(value)
        q["LHipYawPitch"] = q["RHipYawPitch"] = self.hip_yaw_pitch
        # the left sole flat at W's origin under the given angles fixes the torso position
        left_ankle = body_poses(self.model, q)["LAnkleRoll"][1]
        return tuple((-stance.rotation @ left_ankle).tolist()), h0

    # ------------------------------------------------------------------ one pass

    def _legs_at(self, stance: _Stance, p: Vector) -> tuple[LegSolution, LegSolution]:
        px, py, pz = p
        return (solve_leg(self._legs[0], stance.frames[0], px, py, pz, SCALAR),
                solve_leg(self._legs[1], stance.frames[1], px, py, pz, SCALAR))

    def _com(self, stance: _Stance, ev: "_Evaluation") -> Vector:
        """Whole-body COM in W: X_c = p + R·(fixed moment)/M + Σ leg moments/M."""
        (lx, ly, lz), (rx, ry, rz) = ev.legs[0].moment, ev.legs[1].moment
        (px, py, pz), (ox, oy, oz), inv_mass = ev.p, stance.com_offset, self._inverse_mass
        return (px + ox + (lx + rx) * inv_mass, py + oy + (ly + ry) * inv_mass,
                pz + oz + (lz + rz) * inv_mass)

    def _evaluate(self, stance: _Stance, p: Vector) -> _Evaluation:
        legs = self._legs_at(stance, p)
        left, right = legs
        lo, hi = self._lower, self._upper
        if (left.reach_excess <= 0.0 and right.reach_excess <= 0.0
                and lo[0] <= left[0] <= hi[0] and lo[1] <= left[1] <= hi[1]
                and lo[2] <= left[2] <= hi[2] and lo[3] <= left[3] <= hi[3]
                and lo[4] <= left[4] <= hi[4] and lo[5] <= right[0] <= hi[5]
                and lo[6] <= right[1] <= hi[6] and lo[7] <= right[2] <= hi[7]
                and lo[8] <= right[3] <= hi[8] and lo[9] <= right[4] <= hi[9]):
            return _Evaluation(p, legs, -1.0, (0, 0, 0))  # the common case, checked flat
        worst, binding = -math.inf, (0, 0, 0)
        for i, (leg, sol) in enumerate(zip(self._legs, legs)):
            if sol.reach_excess > 0.0:  # out of reach: the angles mean nothing, reach first
                return _Evaluation(p, legs, sol.reach_excess, (i, -1, 1))
            for j in range(5):
                over = sol[j] - leg.upper[j]
                if over > worst:
                    worst, binding = over, (i, j, 1)
                under = leg.lower[j] - sol[j]
                if under > worst:
                    worst, binding = under, (i, j, -1)
        return _Evaluation(p, legs, worst, binding)

    def _constraint_values(self, stance: _Stance, p: np.ndarray) -> np.ndarray:
        """All 22 constraints at p, > 0 where violated: angle − upper (10), lower − angle
        (10), and each leg's reach excess (m)."""
        left, right = self._legs_at(stance, tuple(p.tolist()))
        angles = np.array(left[:5] + right[:5])
        return np.concatenate((angles - self._upper, np.asarray(self._lower) - angles,
                               (left.reach_excess, right.reach_excess)))

    def _constraint_gradients(self, stance: _Stance, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values and their gradients w.r.t. the torso position (22×3, forward
        differences: three extra leg solutions)."""
        values = self._constraint_values(stance, p)
        step = 1e-7
        grads = np.column_stack([(self._constraint_values(stance, p + step * e) - values) / step
                                 for e in np.eye(3)])
        return values, grads

    def _project(self, stance: _Stance, p: Vector, steps: int = 30) -> Optional[_Evaluation]:
        """Clamp a torso position onto the feasible set: least-norm Newton corrections along
        the gradients of every violated constraint (joint limits, legs' reach) until none
        is. A leg out of reach is brought back first: its angles mean nothing until then."""
        ev = self._evaluate(stance, p)
        for _ in range(steps):
            if ev.feasible:
                return ev
            at = np.array(ev.p)
            values, grads = self._constraint_gradients(stance, at)
            violated = values > 0.0
            if violated[20:].any():
                violated[:20] = False
            a, c = grads[violated], values[violated] + np.where(np.arange(22)[violated] < 20,
                                                                 _LIMIT_MARGIN, 1e-12)
            gram = a @ a.T
            if not np.all(np.isfinite(gram)) or np.linalg.matrix_rank(gram) < len(c):
                a, c = a[[int(np.argmax(c))]], c[[int(np.argmax(c))]]
                gram = a @ a.T
                if gram[0, 0] < 1e-12:
                    return None
            ev = self._evaluate(stance, tuple((at - a.T @ np.linalg.solve(gram, c)).tolist()))
        return ev if ev.feasible else None

    def _free_directions(self, stance: _Stance, p: np.ndarray, jac: np.ndarray,
                         f: np.ndarray) -> np.ndarray:
        """Directions the damped step may take at p: those along which no binding
        constraint that the Gauss–Newton step pushes against would be violated."""
        values, grads = self._constraint_gradients(stance, p)
        near = np.flatnonzero(values > -_NEAR_LIMIT)
        basis = np.eye(3)
        held: list[int] = []
        for _ in range(3):
            jn = jac @ basis
            if basis.shape[1] == 0:
                break
            step = basis @ np.linalg.lstsq(jn, -f, rcond=None)[0]
            pushing = [i for i in near if i not in held and grads[i] @ step > 0.0]
            if not pushing:
                break
            held.append(max(pushing, key=lambda i: values[i]))
            basis = null_space(grads[held])
        return basis

    def _retract(self, stance: _Stance, anchor: _Evaluation, p: Vector) -> _Evaluation:
        """The clamp of a torso position onto the feasible set, seen from a feasible anchor:
        p itself if feasible, else the last feasible point on the segment anchor → p
        (bisection to a nanometre)."""
        ev = self._evaluate(stance, p)
        if ev.feasible:
            return ev
        a, step = anchor.p, (p[0] - anchor.p[0], p[1] - anchor.p[1], p[2] - anchor.p[2])
        length = math.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2)
        inside, outside, best = 0.0, 1.0, anchor
        while (outside - inside) * length > 1e-9:
            mid = 0.5 * (inside + outside)
            ev = self._evaluate(stance, (a[0] + mid * step[0], a[1] + mid * step[1], a[2] + mid * step[2]))
            if ev.feasible:
                inside, best = mid, ev
            else:
                outside = mid
        return best

    def _find_feasible(self, stance: _Stance, p0: Vector, d: float) -> Optional[_Evaluation]:
        """A feasible torso position toward p0: the boundary point on the way from the
        nominal stance, or, when that is infeasible too, a clamp of a few nominal stances."""
        base = self._nominal_torso_position(stance.rotation, d)
        nominal = self._evaluate(stance, tuple(base.tolist()))
        if nominal.feasible:
            return self._retract(stance, nominal, p0)
        for dz, dx in ((0.0, 0.0), (-0.03, 0.0), (0.03, 0.0), (-0.06, 0.0), (-0.03, 0.04), (-0.03, -0.04)):
            ev = self._project(stance, tuple((base + np.array([dx, 0.0, dz])).tolist()), steps=12)
            if ev is not None:
                return self._retract(stance, ev, p0)
        return None

    # ------------------------------------------------------------------ results

    def binding_name(self, binding: tuple[int, int, int]) -> str:
        leg, joint, _ = binding
        return self._legs[leg].side + "Leg" if joint < 0 else self._legs[leg].names[joint]

    def _result(self, run: "_Run", stance: _Stance, rpy: tuple[float, float, float],
                d: float, target: Vector) -> ComIkResult:
        best = run.best
        left, right = best.legs
        hyp = self.hip_yaw_pitch
        joint_positions = dict(zip(LEG_JOINT_NAMES, (hyp, *left[:5], hyp, *right[:5])))
        com = self._com(stance, best)
        tx, ty, tz = target
        error = math.hypot(tx - com[0], ty - com[1], tz - com[2])
        status = (SolveStatus.CONVERGED if error <= self.tolerance else
                  SolveStatus.UNREACHABLE if run.stalled else SolveStatus.MAX_ITERATIONS)

        def explain() -> _Explanation:
            bindings = self._bindings(best, at_least_one=status is SolveStatus.UNREACHABLE)
            return _Explanation(
                reason=run.reason(status, error, bindings),
                foot_yaw=(self._foot_yaw(stance.frames[0], left), self._foot_yaw(stance.frames[1], right)),
                binding_joint=bindings[0] if bindings else None,
                error_history=[math.hypot(tx - c[0], ty - c[1], tz - c[2]) for c in run.history])

        return ComIkResult(
            status=status, joint_positions=joint_positions, com_error=error, com=np.array(com),
            iterations=run.passes, torso_position=np.array(best.p), target=np.array(target),
            torso_rpy=rpy, ankle_distance=d, model=self.model.version, _explain=explain,
            # a warm start inherits H only from a free descent: secants taken along a clamped
            # boundary describe the boundary, not the COM's response to the torso
            inverse_jacobian=run._h if run.free else self._initial_inverse_jacobian)

    def _bindings(self, ev: _Evaluation, at_least_one: bool = False) -> list[str]:
        """Names of the constraints binding at a feasible point (slack below tolerance),
        tightest first: joints, or "LLeg"/"RLeg" for a leg at full stretch (reach slack in m
        counts as rad over a 0.1 m lever). ``at_least_one``: the tightest even if slack."""
        left, right = ev.legs
        angles = left[:5] + right[:5]
        reach = (-left.reach_excess / 0.1, -right.reach_excess / 0.1)
        lo, hi = self._lower_slack, self._upper_slack
        if (not at_least_one and reach[0] >= _BINDING_TOLERANCE and reach[1] >= _BINDING_TOLERANCE
                and lo[0] <= angles[0] <= hi[0] and lo[1] <= angles[1] <= hi[1]
                and lo[2] <= angles[2] <= hi[2] and lo[3] <= angles[3] <= hi[3]
                and lo[4] <= angles[4] <= hi[4] and lo[5] <= angles[5] <= hi[5]
                and lo[6] <= angles[6] <= hi[6] and lo[7] <= angles[7] <= hi[7]
                and lo[8] <= angles[8] <= hi[8] and lo[9] <= angles[9] <= hi[9]):
            return []  # the common case: nothing near a limit, checked flat
        lo, hi = self._lower, self._upper
        rooms = [min(hi[j] - a, a - lo[j]) for j, a in enumerate(angles)]
        slack = sorted(list(zip(rooms, self._legs[0].names + self._legs[1].names))
                       + [(reach[0], "LLeg"), (reach[1], "RLeg")])
        binding = [name for room, name in slack if room < _BINDING_TOLERANCE]
        return binding or ([slack[0][1]] if at_least_one else [])

    @staticmethod
    def _foot_yaw(frame: LegFrame, sol: LegSolution) -> float:
        """Yaw of the sole about W's z: the foot's x axis Mᵀ·Rx(roll)·Ry(φ)·e_x in W."""
        phi = sol.pitch + sol.knee + sol.ankle_pitch
        ca, sa, cp, sp = math.cos(sol.roll), math.sin(sol.roll), math.cos(phi), math.sin(phi)
        m = frame.m
        v = (cp, sa * sp, -ca * sp)
        return math.atan2(m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
                          m[0] * v[0] + m[3] * v[1] + m[6] * v[2])

    def describe_binding(self, name: str, angles: Mapping[str, float]) -> str:
        if name.endswith("Leg"):
            return f"{'left' if name[0] == 'L' else 'right'} leg fully stretched (ankle out of reach)"
        joint = self.model.joints[name]
        value = angles[name]
        which = "upper" if abs(joint.upper - value) < abs(value - joint.lower) else "lower"
        bound = joint.upper if which == "upper" else joint.lower
        return f"{name} at its {which} limit ({math.degrees(bound):.2f}°)"


class _Run:
    """The iteration state of one solve."""

    def __init__(self, solver: ComIkSolver, stance: _Stance, budget: int, deadline: float,
                 h0: tuple[float, ...]) -> None:
        self.solver, self.stance, self.budget, self.deadline = solver, stance, budget, deadline
        self._h = h0
        self._secant: Optional[tuple[tuple[Vector, Vector], tuple[Vector, Vector]]] = None
        self.passes = 0
        self.best: Optional[_Evaluation] = None
        self.best_error = math.inf
        self.stalled = False
        self.free = True  # no step so far was clamped (see ComIkResult.inverse_jacobian)
        self._held_error = math.inf  # best error of the earlier restarts' basins, and its COM
        self._held_com: Vector = (0.0, 0.0, 0.0)
        self._best_com: Vector = (0.0, 0.0, 0.0)
        self.history: list[Vector] = []  # COM of the posture held after each pass
        self._last: Optional[tuple[Vector, Vector]] = None  # (p, COM) of the last pass

    def _pass(self, ev: _Evaluation) -> tuple[Vector, float]:
        """Count a pass at a feasible evaluation: COM, error, Broyden update.
        Returns the COM error vector X_tc − X_c and its norm."""
        com = self.solver._com(self.stance, ev)
        tx, ty, tz = self.stance.target
        error = (tx - com[0], ty - com[1], tz - com[2])
        norm = math.sqrt(error[0] * error[0] + error[1] * error[1] + error[2] * error[2])
        self.passes += 1
        if norm < self.best_error:
            self.best, self.best_error, self._best_com = ev, norm, com
        # the COM of the posture held after this pass: a trial the LM undoes, or a restart
        # that has not yet beaten the earlier optimum, leaves it as it was
        self.history.append(self._best_com if self.best_error <= self._held_error else self._held_com)
        if self._last is not None:
            if self._secant is not None:
                self._apply_secant()
            self._secant = (self._last, (ev.p, com))  # applied when the next step needs H
        self._last = (ev.p, com)
        return error, norm

    @property
    def h(self) -> tuple[float, ...]:
        """H ≈ (∂X_c/∂p)⁻¹, with the Broyden update of the latest secant applied."""
        if self._secant is not None:
            self._apply_secant()
        return self._h

    def _apply_secant(self) -> None:
        ((p0, c0), (p1, c1)), self._secant = self._secant, None
        dp = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        if dp == (0.0, 0.0, 0.0):
            return
        h = broyden_update(self._h, dp, (c1[0] - c0[0], c1[1] - c0[1], c1[2] - c0[2]), SCALAR)
        # NAO's ∂X_c/∂p is near 0.8·I: an estimate far off came from a nearly degenerate
        # secant, so start over from the model's
        self._h = h if max(abs(v) for v in h) < _MAX_INVERSE_JACOBIAN else self.solver._initial_inverse_jacobian

    def _out_of_budget(self) -> bool:
        return self.passes >= self.budget or (
            self.deadline != math.inf and time.perf_counter() > self.deadline)

    def solve(self, p0: Vector, rpy: np.ndarray, d: float) -> None:
        solver, stance = self.solver, self.stance
        ev = solver._evaluate(stance, p0)
        if not ev.feasible:
            ev = solver._find_feasible(stance, p0, d)
            if ev is None:
                raise _infeasible_stance(solver, stance, rpy, d, p0)
        self._descend(ev)
        if self.stalled and self.best_error > solver.tolerance:
            self._restart(d)

    def _descend(self, ev: _Evaluation) -> None:
        """Eq. 8 with the Broyden correction while every step stays feasible, then the
        damped LM clamped onto the feasible set."""
        solver, stance, tol = self.solver, self.stance, self.solver.tolerance
        self._last = None  # a restart's first pass is no secant step from the previous one
        self._secant = None
        error, norm = self._pass(ev)
        while norm > tol and not self._out_of_budget():
            dx, dy, dz = torso_shift(self.h, error)
            p = ev.p
            trial = solver._evaluate(stance, (p[0] + dx, p[1] + dy, p[2] + dz))
            if not trial.feasible:
                self.free = False
                clamped = solver._retract(stance, ev, trial.p)
                if clamped is not ev:
                    self._pass(clamped)
                break
            new_error, new_norm = self._pass(trial)
            if new_norm >= norm:
                break  # no longer contracting: let the damped iteration take over
            ev, error, norm = trial, new_error, new_norm
        if self.best_error <= tol or self._out_of_budget():
            return
        self._damped(self.best)

    def _restart(self, d: float) -> None:
        """LM finds local optima only; where limits trap it, restart from other feasible
        stances (as the paper suggests), each clamped on its way toward the torso position
        eq. 8 asks for, and keep the closest COM found."""
        solver, stance = self.solver, self.stance
        best = self.best
        com = solver._com(stance, best)
        shift = torso_shift(self.h, tuple(t - c for t, c in zip(stance.target, com)))
        wanted = tuple(p + s for p, s in zip(best.p, shift))
        base = solver._nominal_torso_position(stance.rotation, d)
        fruitless = 0
        for offset in _RESTART_OFFSETS:
            if self._out_of_budget() or fruitless >= 2:
                break
            anchor = solver._evaluate(stance, tuple((base + offset).tolist()))
            if not anchor.feasible:
                continue
            start = solver._retract(stance, anchor, wanted)
            held = (self.best, self.best_error, self._best_com)
            self._held_error, self._held_com = self.best_error, self._best_com
            self.best, self.best_error = start, math.inf
            self._descend(start)
            if self.best_error > held[1] - _IMPROVEMENT_TOLERANCE:  # no better basin
                fruitless += 1
                if self.best_error >= held[1]:
                    self.best, self.best_error, self._best_com = held
            else:
                fruitless = 0
            self._held_error = math.inf
            if self.best_error <= solver.tolerance:
                return
        self.stalled = True

    def _damped(self, start: _Evaluation) -> None:
        """Section 2's LM on the torso position, clamped onto the feasible set."""
        solver, stance = self.solver, self.stance
        self.free = False
        evaluations: dict[Vector, _Evaluation] = {start.p: start}
        target = np.array(stance.target)

        def project(p: np.ndarray) -> Optional[np.ndarray]:
            # a step along the boundary leaves it by its curvature only: a few Newton steps
            # along the constraints' normals bring it back; failing that, the last feasible
            # point on the way from the LM's current point (the best so far: LM keeps only
            # steps that lower ‖F‖)
            step = float(np.linalg.norm(p - np.array(self.best.p)))
            ev = solver._project(stance, tuple(p.tolist()), steps=6)
            if ev is None or float(np.linalg.norm(np.array(ev.p) - p)) > step:  # it went elsewhere
                ev = solver._retract(stance, self.best, tuple(p.tolist()))
            evaluations[ev.p] = ev
            return np.array(ev.p)

        def residual(p: np.ndarray) -> np.ndarray:
            key = tuple(p.tolist())
            if self._last is not None and self._last[0] == key:  # already counted
                return np.array(self._last[1]) - target
            ev = evaluations.get(key) or solver._evaluate(stance, key)
            error, _ = self._pass(ev)
            return -np.array(error)

        def jacobian(p: np.ndarray) -> np.ndarray:
            return np.linalg.inv(np.asarray(self.h).reshape(3, 3))

        result = levenberg_marquardt(
            residual, jacobian, np.array(start.p), project=project,
            free_directions=lambda p, jac, f: solver._free_directions(stance, p, jac, f),
            max_steps=max(self.budget - self.passes, 0), step_tolerance=1e-9,
            residual_tolerance=solver.tolerance, improvement_tolerance=_IMPROVEMENT_TOLERANCE, should_stop=self._out_of_budget)
        self.stalled = result.stalled

    def reason(self, status: SolveStatus, error: float, bindings: list[str]) -> str:
        """The human-readable outcome of a solve ending in ``status``."""
        if status is SolveStatus.CONVERGED:
            return f"COM within {error * 1e3:.3f} mm after {self.passes} passes"
        solver = self.solver
        angles = {}
        for leg, sol in zip(solver._legs, self.best.legs):
            angles.update(zip(leg.names, sol[:5]))
        binding = "; ".join(solver.describe_binding(b, angles) for b in bindings)
        if status is SolveStatus.UNREACHABLE:
            return (f"target COM unreachable: {binding or 'the feasible set ends here'}; the closest "
                    f"feasible COM is {error * 1e3:.2f} mm from the target")
        why = f" ({binding})" if binding else ""
        return (f"pass or time budget used up after {self.passes} passes with the COM "
                f"{error * 1e3:.2f} mm from the target{why}")


def _within_reach_of_numbers(target: Vector) -> Vector:
    """The target, or for one farther than _FAR the point at _FAR in its direction: the
    closest feasible posture is the same to rounding, and squares of 1e155 m overflow."""
    norm = math.hypot(*target)
    if norm <= _FAR:
        return target
    return tuple(v / norm * _FAR for v in target)


def _infeasible_stance(solver: ComIkSolver, stance: _Stance, rpy: np.ndarray, d: float,
                       p0: np.ndarray) -> InfeasibleStanceError:
    """Which input makes double support impossible: the ankle distance if it is impossible
    even with the torso upright, else the orientation."""
    ev = solver._evaluate(stance, p0)
    binding = solver.binding_name(ev.binding)
    upright = solver._stance(np.asarray(stance.target), np.zeros(3), d, solver._fixed_moment(None))
    upright_ok = solver._find_feasible(upright, solver._nominal_torso_position(np.eye(3), d), d)
    if upright_ok is None:
        return InfeasibleStanceError(
            "ankle_distance", f"no double-support posture exists with the ankles {d:.4f} m apart "
            f"(binding: {binding})")
    return InfeasibleStanceError(
        "torso_rpy", f"no double-support posture exists with the torso at roll/pitch/yaw "
        f"{np.round(rpy, 4).tolist()} rad and the ankles {d:.4f} m apart (binding: {binding})")
