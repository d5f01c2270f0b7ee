"""Shared helpers of the solver tests: reference files, feasible postures, random targets.

Everything here checks the solver from the outside: postures are verified with the plain
forward kinematics (``body_poses``), and target COMs come from ``com_in_support``, which
recovers W from the posture alone.
"""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np
import pytest

from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, com_in_support, com_in_torso
from nao_com_ik_ros.kinematics.rotations import axis_angle_matrix, rpy_to_matrix
from nao_com_ik_ros.model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES, NaoModel, load_model
from nao_com_ik_ros.solver.numerics.array_ops import SCALAR
from nao_com_ik_ros.solver.stances.sole_overlap import paper_stance_overlap, stance_overlap
from nao_com_ik_ros.solver.stances.stance_spec import stance_spec
from nao_com_ik_ros.solver.legs.leg_kinematics import LegBodies, LegFrame, solve_leg

#: ``shared/`` beside the clone (CI has it; a user's checkout may not).
SHARED_DIR = pathlib.Path(__file__).resolve().parents[2] / "shared"
REFERENCE_URDFS = {"v33": "naoV33.urdf", "v40": "naoV40.urdf", "v50": "naoV50.urdf"}

#: The nominal bent-knee stance random postures scatter around (rad).
NOMINAL_HIP_PITCH, NOMINAL_KNEE = -0.45, 0.9

FEASIBILITY_TOLERANCE = 1e-9  # m and rad: ankles and flat soles


def reference_urdf(version: str) -> pathlib.Path:
    """Path of the reference URDF of ``version``; skips the test when ``shared/`` is absent."""
    path = SHARED_DIR / "reference" / "nao" / REFERENCE_URDFS[version]
    if not path.is_file():
        pytest.skip(f"reference URDF not available ({path})")
    return path


def wrap_angle(a: float) -> float:
    """``a`` wrapped into (−π, π]."""
    return math.atan2(math.sin(a), math.cos(a))


# --------------------------------------------------------------------------- posture checks

@dataclass
class PostureInW:
    """A posture's bodies seen in W, the torso placed at ``torso_position`` with R(rpy)."""

    left_ankle: np.ndarray
    right_ankle: np.ndarray
    left_rotation: np.ndarray  #: the left foot's (LAnkleRoll body's) axes in W
    right_rotation: np.ndarray
    com: np.ndarray  #: whole-body COM in W


def posture_in_w(model: NaoModel, joints: Mapping[str, float], torso_position, torso_rpy) -> PostureInW:
    """Place the posture ``joints`` (all joints; missing ones at 0) in W by FK."""
    rot = rpy_to_matrix(*[float(v) for v in torso_rpy])
    p = np.asarray(torso_position, dtype=float)
    poses = body_poses(model, joints)
    (lr, lp), (rr, rp) = poses["LAnkleRoll"], poses["RAnkleRoll"]
    return PostureInW(p + rot @ lp, p + rot @ rp, rot @ lr, rot @ rr,
                      p + rot @ com_in_torso(model, joints))


def foot_yaw_of(rotation: np.ndarray) -> float:
    """Yaw about W's z of a foot whose axes in W are ``rotation`` (flat sole)."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def assert_feasible_joints(model: NaoModel, joints: Mapping[str, float], hip_yaw_pitch: Optional[float] = None):
    """The 12 leg joints present, finite, inside their limits, both HipYawPitch equal."""
    assert set(joints) == set(LEG_JOINT_NAMES), sorted(joints)
    for name in LEG_JOINT_NAMES:
        q = joints[name]
        assert isinstance(q, (float, np.floating)), (name, type(q))
        assert math.isfinite(q), (name, q)
        j = model.joints[name]
        assert j.lower <= q <= j.upper, f"{name} = {q!r} outside [{j.lower}, {j.upper}]"
    assert joints["LHipYawPitch"] == joints["RHipYawPitch"]
    if hip_yaw_pitch is not None:
        assert joints["LHipYawPitch"] == pytest.approx(hip_yaw_pitch, abs=1e-15)


def assert_feasible_stance(model: NaoModel, joints: Mapping[str, float], torso_position, torso_rpy,
                           ankle_distance: float, tol: float = FEASIBILITY_TOLERANCE) -> PostureInW:
    """Left ankle at W's origin, right at (0, −d, 0), both soles flat (normal = W's z)."""
    w = posture_in_w(model, joints, torso_position, torso_rpy)
    d = float(ankle_distance)
    assert np.all(np.isfinite(w.left_ankle)) and np.all(np.isfinite(w.right_ankle))
    assert np.max(np.abs(w.left_ankle)) <= tol, f"left ankle at {w.left_ankle}"
    assert np.max(np.abs(w.right_ankle - np.array([0.0, -d, 0.0]))) <= tol, \
        f"right ankle at {w.right_ankle}, expected (0, {-d}, 0)"
    for side, rot in (("left", w.left_rotation), ("right", w.right_rotation)):
        assert np.max(np.abs(rot[:, 2] - np.array([0.0, 0.0, 1.0]))) <= tol, \
            f"{side} sole normal {rot[:, 2]} is not W's z"
    return w


def robust_norm(v) -> float:
    """‖v‖ without overflow for huge components (|v| up to ~1.8e308)."""
    v = np.asarray(v, dtype=float)
    scale = float(np.max(np.abs(v))) if v.size else 0.0
    return 0.0 if scale == 0.0 else scale * float(np.linalg.norm(v / scale))


def effective_upper_body(model: NaoModel, upper_body: Optional[Mapping[str, float]] = None) -> dict:
    """Head and arm angles as the solver counts them in the COM: the given ones, 0 where
    missing, taken as given (measured angles; the zero pose has the elbow rolls 2° outside
    their limits)."""
    given = dict(upper_body or {})
    return {n: float(given.get(n, 0.0)) for n in UPPER_BODY_JOINT_NAMES}


def assert_feasible_result(solver, result, torso_rpy, ankle_distance, upper_body=None,
                           tol: float = FEASIBILITY_TOLERANCE) -> None:
    """every output, converged or not, is a feasible double-support posture whose
    reported COM, torso position and foot yaws agree with forward kinematics."""
    model = solver.model
    assert str(result.status) in ("converged", "max_iterations", "unreachable"), result.status
    assert isinstance(result.reason, str) and result.reason
    assert_feasible_joints(model, result.joint_positions, solver.hip_yaw_pitch)
    p = np.asarray(result.torso_position, dtype=float)
    assert p.shape == (3,) and np.all(np.isfinite(p))
    joints = effective_upper_body(model, upper_body)
    joints.update(result.joint_positions)
    w = assert_feasible_stance(model, joints, p, torso_rpy, ankle_distance, tol)
    com = np.asarray(result.com, dtype=float)
    assert com.shape == (3,) and np.all(np.isfinite(com))
    # the COM as FK says, with the torso where the result puts it ...
    np.testing.assert_allclose(com, w.com, rtol=0, atol=1e-10)
    # ... and with W recovered from the posture alone (independent of torso_position; W's y
    # axis comes from the ankle-to-ankle line, undefined when the ankles (nearly) coincide)
    if ankle_distance >= 1e-6:
        np.testing.assert_allclose(com, com_in_support(model, joints), rtol=0, atol=1e-9)
    target = np.asarray(result.target, dtype=float)
    assert result.com_error == pytest.approx(robust_norm(target - com), rel=1e-9, abs=1e-12)
    assert math.isfinite(result.com_error)
    yaw = result.foot_yaw
    assert len(yaw) == 2 and all(math.isfinite(v) for v in yaw)
    assert abs(wrap_angle(yaw[0] - foot_yaw_of(w.left_rotation))) <= 1e-9
    assert abs(wrap_angle(yaw[1] - foot_yaw_of(w.right_rotation))) <= 1e-9
    if str(result.status) == "unreachable":  # names the binding joint or leg
        assert result.binding_joint is not None, result.reason
        assert result.binding_joint in result.reason or "leg" in result.reason, result.reason
    assert result.iterations >= 1 and len(result.error_history) == result.iterations
    assert all(math.isfinite(e) for e in result.error_history)
    assert min(result.error_history) == pytest.approx(result.com_error, rel=1e-9, abs=1e-12)


# --------------------------------------------------------------------------- random postures

def nominal_torso_position(model: NaoModel, rotation: np.ndarray, d: float) -> np.ndarray:
    """Torso origin in W with the hips' midpoint above the ankles' at bent-knee height."""
    legs = model.legs
    height = (legs.thigh_length * math.cos(NOMINAL_HIP_PITCH)
              + legs.tibia_length * math.cos(NOMINAL_HIP_PITCH + NOMINAL_KNEE))
    return np.array([0.0, -d / 2.0, height]) - rotation @ np.array([0.0, 0.0, legs.hip_offset_z])


def leg_frame_for(bodies: LegBodies, torso_rotation, ankle_w, hip_yaw_pitch: float = 0.0) -> LegFrame:
    """A leg's ``LegFrame`` built here from its documented meaning (independent of the
    package's constructor): ``m`` = W→P row-major (P: the torso frame turned by HipYawPitch),
    ``q`` = the ankle in P, relative to the hip, when the torso origin is at W's origin,
    ``n`` = W's vertical in P. ``torso_rotation`` is T→W (3×3, or N×3×3 with N×3 ankles)."""
    rotation = np.asarray(torso_rotation, dtype=float)
    hyp = axis_angle_matrix(bodies.hip_yaw_pitch_axis, hip_yaw_pitch)  # P→T
    m = np.einsum("ji,...kj->...ik", hyp, rotation)  # Rhypᵀ·Rᵀ
    q = np.einsum("...ij,...j->...i", m, np.asarray(ankle_w, dtype=float)) - hyp.T @ bodies.hip_origin
    if rotation.ndim == 2:
        return LegFrame(tuple(m.ravel().tolist()), tuple(q.tolist()), tuple(m[:, 2].tolist()))
    return LegFrame(tuple(m[:, i, j] for i in range(3) for j in range(3)),
                    tuple(q[:, i] for i in range(3)), tuple(m[:, i, 2] for i in range(3)))


def legs_at(model: NaoModel, torso_position, torso_rpy, d: float,
            hip_yaw_pitch: float = 0.0) -> Optional[dict[str, float]]:
    """The closed-form legs for the torso at ``torso_position``: the 12 leg angles, or None
    when a leg cannot reach or a joint would leave its limits. Checked by FK."""
    rot = rpy_to_matrix(*torso_rpy)
    joints = {"LHipYawPitch": hip_yaw_pitch, "RHipYawPitch": hip_yaw_pitch}
    px, py, pz = (float(v) for v in torso_position)
    for side, ankle in (("L", np.zeros(3)), ("R", np.array([0.0, -d, 0.0]))):
        bodies = LegBodies.from_model(model, side)
        sol = solve_leg(bodies, leg_frame_for(bodies, rot, ankle, hip_yaw_pitch), px, py, pz, SCALAR)
        if sol.reach_excess > 0.0:
            return None
        for name, q, lo, hi in zip(bodies.names, sol[:5], bodies.lower, bodies.upper):
            if not lo <= q <= hi:
                return None
            joints[name] = float(q)
    joints = {n: joints[n] for n in LEG_JOINT_NAMES}
    assert_feasible_stance(model, joints, torso_position, torso_rpy, d)
    return joints


@dataclass
class ReachableTarget:
    com: np.ndarray  #: the whole-body COM of ``joints`` in W (a reachable target)
    torso_rpy: tuple[float, float, float]
    ankle_distance: float
    joints: dict[str, float]  #: a feasible posture that reaches it
    torso_position: np.ndarray


def random_reachable_targets(count: int, seed: int, model: str | NaoModel = "v50",
                             hip_yaw_pitch: float = 0.0, roll_pitch: float = 0.3, yaw: float = 0.4,
                             d_range: tuple[float, float] = (0.08, 0.2)) -> list[ReachableTarget]:
    """``count`` reachable targets made by FK: a random torso orientation and ankle distance,
    a torso position scattered around the nominal stance, both legs solved in closed form and
    kept only when every joint is inside its limits; the target is that posture's COM. Stances
    whose soles overlap (checked at the torso's yaw, as the solver does) are not drawn."""
    model = load_model(model) if isinstance(model, str) else model
    rng = np.random.default_rng(seed)
    out: list[ReachableTarget] = []
    attempts = 0
    while len(out) < count:
        attempts += 1
        assert attempts < 50 * count + 100, "random posture generation keeps failing"
        rpy = (float(rng.uniform(-roll_pitch, roll_pitch)), float(rng.uniform(-roll_pitch, roll_pitch)),
               float(rng.uniform(-yaw, yaw)))
        d = float(rng.uniform(*d_range))
        p = nominal_torso_position(model, rpy_to_matrix(*rpy), d) + rng.uniform(
            (-0.04, -0.03, -0.06), (0.04, 0.03, 0.025))
        joints = legs_at(model, p, rpy, d, hip_yaw_pitch)
        if joints is None or paper_stance_overlap(d, rpy[2], model.version) is not None:
            continue
        out.append(ReachableTarget(com_in_support(model, joints), rpy, d, joints, p))
    return out


# --------------------------------------------------------------------------- the paper's cases

#: Paper inputs (x, y, z mm; α, β, γ rad; d mm), BRIEF.md.
PAPER_INPUTS = {
    "A": (-50.0, 0.0, 200.0, 0.0, 0.0, 0.0, 100.0),
    "B": (-80.0, 20.0, 180.0, 0.0, 0.0, 0.0, 100.0),
    "C": (-50.0, 0.0, 200.0, 0.0, 0.4, 0.0, 100.0),
    "D": (-50.0, 0.0, 200.0, 0.2, 0.4, 0.0, 200.0),
    "E": (0.0, 0.0, 240.0, 0.0, 0.2, 0.0, 200.0),
}


def paper_to_w_reference(x, y, z, alpha, beta, gamma, d):
    """By hand: W com (y, −(x + d), z) mm → m; roll = γ, pitch = −β, yaw = α."""
    com = np.array([y, -(x + d), z]) * 1e-3
    return com, (gamma, -beta, alpha), d * 1e-3


def soles_overlap_in(torso_rpy, stance: Mapping) -> bool:
    """Whether a request's soles overlap as the solver checks them (at the yaws known
    before solving): such a stance is refused whatever the legs could do."""
    spec = stance_spec(stance.get("feet", "free"), stance.get("support", "double"), stance.get("ankle_distance"),
                       stance.get("other_ankle"), stance.get("other_foot_yaw"))
    return stance_overlap(spec, float(torso_rpy[2]) if len(torso_rpy) > 2 else 0.0) is not None

