"""Postures of a planted stance as functions of the torso pose and ``HipYawPitch``.

With free feet (``feasible_set``) the torso orientation and ``HipYawPitch`` are given and
the torso position p is the only unknown. Planted feet (``stance_spec``: each foot's yaw
fixed) make the torso yaw ψ and ``HipYawPitch`` h unknowns beside p, so that each foot's
yaw can be held; the ankles are anywhere in W (step stances; a swing foot above the
ground), each sole parallel to the ground.

The unknown is u = (p_x, p_y, p_z, ψ, h). For every u the two legs come from the same
closed form as the paper's (``leg_kinematics.solve_leg``, eq. 9–14): soles parallel to
W's ground and ankles in place by construction, whatever u. :meth:`StancePostures.evaluate`
returns that posture, its whole-body COM, each foot's yaw and its largest violation of
the joint limits, the legs' reach and h's limits (the constraints themselves, in the form
the search linearises: ``planted_space.limits``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from ...kinematics.forward_kinematics import body_poses, com_in_torso, mass_moment
from ...kinematics.rotations import rpy_entries, yaw_turned
from ...model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES, NaoModel
from ..legs.leg_kinematics import LegBodies, LegFrame, LegSolution, foot_yaw, leg_frame
from ..numerics.array_ops import SCALAR
from .feasible_set import Stance, TorsoSpace
from .validation import upper_body_angles

#: The nominal bent-knee stance (rad), as the paper's solver's.
NOMINAL_HIP_PITCH, NOMINAL_KNEE, NOMINAL_ANKLE_PITCH = -0.45, 0.9, -0.45


def whole_body_com(px: Any, py: Any, pz: Any, r: Sequence, fixed: Sequence, pelvis: Sequence,
                   legs: Sequence[LegSolution], mass: float) -> tuple:
    """X_c = p + (R·(fixed + pelvis moment) + Σ leg moments)/M (m, W): the torso at p with
    rotation ``r`` (9 entries), the moments of the bodies moving with the torso and of the
    pelvis bodies (torso frame), the legs' (W); floats, or arrays of rows alike."""
    fx, fy, fz = fixed[0] + pelvis[0], fixed[1] + pelvis[1], fixed[2] + pelvis[2]
    k = 1.0 / mass
    (lx, ly, lz), (rx, ry, rz) = legs[0].moment, legs[1].moment
    return (px + (r[0] * fx + r[1] * fy + r[2] * fz + lx + rx) * k,
            py + (r[3] * fx + r[4] * fy + r[5] * fz + ly + ry) * k,
            pz + (r[6] * fx + r[7] * fy + r[8] * fz + lz + rz) * k)


def wrap(a: float) -> float:
    """``a`` wrapped into (−π, π]."""
    if -math.pi < a <= math.pi:
        return a
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(slots=True)
class StanceEvaluation:
    """The posture at one u."""

    u: tuple[float, ...]
    psi: float  #: torso yaw (rad)
    hyp: float  #: HipYawPitch (rad)
    legs: tuple[LegSolution, LegSolution]
    frames: tuple[LegFrame, LegFrame]
    com: tuple[float, float, float]
    yaw: tuple[float, float]  #: (left, right) foot yaw about W's z (rad)
    violation: float  #: largest constraint violation (≤ 0: feasible)
    binding: str  #: the constraint of largest value
    g: Optional[list[float]] = None  #: the constraints' values (``planted_space.limits``), once worked out

    @property
    def feasible(self) -> bool:
        return self.violation <= 0.0

    @property
    def p(self) -> tuple[float, float, float]:
        return self.u[0], self.u[1], self.u[2]


class StanceModel:
    """What a stance solve needs of one NAO model, built once per solver."""

    def __init__(self, model: NaoModel) -> None:
        self.model = model
        self.legs = (LegBodies.from_model(model, "L"), LegBodies.from_model(model, "R"))
        #: the closed-form legs for any two frames (``TorsoSpace.evaluate_at``), their derivatives
        self.space = TorsoSpace(self.legs, (None, None), tuple(tuple(leg.hip_origin) for leg in self.legs),
                                model.total_mass)
        self.leg_gradients = self.space.leg_gradients
        #: ∂X_c/∂p at the nominal stance (by rows; set by the solver that works it out): the
        #: COM's response along a stretched leg (``leg_linearisation``)
        self.nominal_jacobian: Optional[list[list[float]]] = None
        self.mass = model.total_mass
        hyp = model.joints["LHipYawPitch"]
        self.hyp_lower, self.hyp_upper = hyp.lower, hyp.upper
        self.names, self.lower, self.upper = self.space.names, self.space.lower, self.space.upper
        self.lower_array, self.upper_array = np.array(self.lower), np.array(self.upper)
        self._moments: dict[tuple[float, ...], tuple[float, float, float]] = {}
        self._zero_moment: Optional[tuple[float, float, float]] = None
        self.hip_origins = tuple(tuple(float(v) for v in leg.hip_origin) for leg in self.legs)
        self.pelvis_coms = tuple(tuple(float(v) for v in leg.pelvis_com) for leg in self.legs)
        # rotation by h about a leg's HipYawPitch axis n: R·x = e + a·cos h + b·sin h with
        # e = n(n·x), a = x − e, b = n × x (Rodrigues, eq. 3); its transpose turns by −h
        self.axis_terms, self.hip_terms = [], []
        self.axes = tuple(tuple(float(v) for v in leg.hip_yaw_pitch_axis) for leg in self.legs)
        pelvis = np.zeros((3, 3))
        for leg, o, c in zip(self.legs, self.hip_origins, self.pelvis_coms):
            n = np.array(leg.hip_yaw_pitch_axis)
            nn = tuple(np.outer(n, n).ravel().tolist())
            # entries of −[n]× above and below the diagonal, row-major: (0,1) (0,2) (1,0) (1,2) (2,0) (2,1)
            cross = (n[2], -n[1], -n[2], n[0], n[1], -n[0])
            self.axis_terms.append((nn, tuple(float(x) for x in cross)))
            o_, c_ = np.array(o), np.array(c)
            e_o = n * (n @ o_)
            self.hip_terms.append((tuple(e_o.tolist()), tuple((o_ - e_o).tolist()), tuple(np.cross(n, o_).tolist())))
            e_c = n * (n @ c_)
            pelvis += leg.pelvis_mass * np.array([o_ + e_c, c_ - e_c, np.cross(n, c_)])
        self.pelvis_terms = tuple(tuple(row.tolist()) for row in pelvis)
        zero_moment = tuple((pelvis[0] + pelvis[1]).tolist())
        self.pelvis_moment_at_zero = zero_moment
        self._zero_moment = self.fixed_moment(None)
        q = {}
        for side in "LR":
            q[side + "HipPitch"] = NOMINAL_HIP_PITCH
            q[side + "KneePitch"] = NOMINAL_KNEE
            q[side + "AnklePitch"] = NOMINAL_ANKLE_PITCH
        self.nominal_com_in_torso = tuple(com_in_torso(model, q).tolist())
        poses = body_poses(model, q)
        #: the ankles (torso frame) in that posture
        self.nominal_ankles = tuple(tuple(float(v) for v in poses[side + "AnkleRoll"][1]) for side in "LR")
        legs = model.legs
        self.nominal_hip_height = (legs.thigh_length * math.cos(NOMINAL_HIP_PITCH)
                                   + legs.tibia_length * math.cos(NOMINAL_HIP_PITCH + NOMINAL_KNEE))

    def leg_frames(self, r: Sequence, ankles: Sequence[Sequence], c: Any, s: Any) -> tuple[tuple[LegFrame, LegFrame], tuple]:
        """Both legs' frames (``leg_frame``) at torso rotation ``r`` (T→W, 9 entries) and
        HipYawPitch h, c = cos h, s = sin h, the ankles (x, y, z) in W, and the pelvis
        bodies' moment (torso frame): floats, or arrays of rows alike."""
        v = 1.0 - c
        frames = []
        for (nn, cross), (e_o, a_o, b_o), ankle in zip(self.axis_terms, self.hip_terms, ankles):
            # R(−h) = c·I − s·[n]× + (1 − c)·n·nᵀ (T→P, row-major; Rodrigues, eq. 3) and the hip in P
            rt = (c + v * nn[0], s * cross[0] + v * nn[1], s * cross[1] + v * nn[2],
                  s * cross[2] + v * nn[3], c + v * nn[4], s * cross[3] + v * nn[5],
                  s * cross[4] + v * nn[6], s * cross[5] + v * nn[7], c + v * nn[8])
            hip = (e_o[0] + c * a_o[0] - s * b_o[0], e_o[1] + c * a_o[1] - s * b_o[1], e_o[2] + c * a_o[2] - s * b_o[2])
            frames.append(leg_frame(r, ankle, rt, hip))
        e, a, b = self.pelvis_terms
        return (frames[0], frames[1]), (e[0] + c * a[0] + s * b[0], e[1] + c * a[1] + s * b[1],
                                        e[2] + c * a[2] + s * b[2])

    def fixed_moment(self, upper_body: Optional[Mapping[str, float]]) -> tuple[float, float, float]:
        """Σ m·r (torso frame) of the torso, head and arms at ``upper_body`` angles, and of the
        legs' moving mass at the hips — everything but the pelvis bodies, which turn with h."""
        if not upper_body and self._zero_moment is not None:
            return self._zero_moment
        angles = upper_body_angles(upper_body)
        cached = self._moments.get(angles)
        if cached is not None:
            return cached
        model = self.model
        moment = mass_moment(model, dict(zip(UPPER_BODY_JOINT_NAMES, angles)), UPPER_BODY_JOINT_NAMES)
        for leg in self.legs:
            moment = moment + leg.moving_mass * leg.hip_origin
        if len(self._moments) > 64:
            self._moments.clear()
        result = tuple(float(v) for v in moment)
        self._moments[angles] = result
        return result


class StancePostures:
    """Postures, COM, foot yaws and constraints of one planted stance, as functions of u.
    ``yaw_guess``: the torso yaw a completion starts from when given no other (default:
    the mean of the feet's yaws)."""

    def __init__(self, sm: StanceModel, roll: float, pitch: float, ankles: tuple[Sequence[float], Sequence[float]],
                 yaw_targets: tuple[float, float], fixed_moment: tuple[float, float, float],
                 target: Sequence[float], yaw_guess: Optional[float] = None) -> None:
        self.sm = sm
        self.roll, self.pitch = roll, pitch
        (a0, a1, a2), (b0, b1, b2) = ankles
        self.ankles = ankles if (type(a0) is float and type(a1) is float and type(a2) is float and type(b0) is float
                                 and type(b1) is float and type(b2) is float) else tuple(
            tuple(float(v) for v in a) for a in ankles)
        self.yaw_targets = yaw_targets
        self.yaw_guess = 0.5 * (yaw_targets[0] + yaw_targets[1]) if yaw_guess is None else yaw_guess
        self.fixed_moment = fixed_moment
        t0, t1, t2 = target
        self.target = target if (type(target) is tuple and type(t0) is float and type(t1) is float
                                 and type(t2) is float) else (float(t0), float(t1), float(t2))
        #: R = Rz(ψ)·R₀: R₀'s entries, the torso's roll and pitch
        self.r0 = rpy_entries(roll, pitch, 0.0)

    def _frames(self, r: tuple[float, ...], h: float) -> tuple[tuple[LegFrame, LegFrame], tuple[float, float, float]]:
        """Both legs' frames at torso rotation ``r`` (T→W) and HipYawPitch h, and the pelvis
        bodies' moment (torso frame): ``StanceModel.leg_frames``."""
        sm = self.sm
        if h == 0.0:
            return (leg_frame(r, self.ankles[0], None, sm.hip_origins[0]),
                    leg_frame(r, self.ankles[1], None, sm.hip_origins[1])), sm.pelvis_moment_at_zero
        return sm.leg_frames(r, self.ankles, math.cos(h), math.sin(h))

    def free_stance(self, psi: float, h: float) -> Stance:
        """The free-feet stance of the torso yaw ψ and ``HipYawPitch`` h: the legs' frames
        there and the COM offset of everything but the legs (the pelvis bodies at h)."""
        r = yaw_turned(self.r0, math.cos(psi), math.sin(psi))
        frames, pelvis = self._frames(r, h)
        moment = tuple(f + q for f, q in zip(self.fixed_moment, pelvis))
        return Stance(r, frames, self.sm.space.com_offset(r, moment), self.target)

    def evaluate(self, u: Sequence[float]) -> StanceEvaluation:
        px, py, pz, psi, h = u
        r = yaw_turned(self.r0, math.cos(psi), math.sin(psi))
        frames, pelvis = self._frames(r, h)
        sm = self.sm
        legs = sm.space.evaluate_at(frames, (px, py, pz))
        left, right = legs.legs
        com = whole_body_com(px, py, pz, r, self.fixed_moment, pelvis, legs.legs, sm.mass)
        yaw = (foot_yaw(frames[0], left, SCALAR), foot_yaw(frames[1], right, SCALAR))
        violation, binding = legs.violation, ""
        # HipYawPitch's own limits, unless a leg is out of reach (its angles mean nothing then)
        if legs.binding[1] >= 0 and not sm.hyp_lower <= h <= sm.hyp_upper:
            over = max(h - sm.hyp_upper, sm.hyp_lower - h)
            if over > violation:
                violation, binding = over, "LHipYawPitch"
        if violation > 0.0 and not binding:
            binding = sm.space.binding_name(legs.binding)
        return StanceEvaluation(tuple(u), psi, h, legs.legs, frames, com, yaw, violation, binding)

    def yaw_error(self, ev: StanceEvaluation) -> tuple[float, float]:
        """Each foot's yaw less the one the planted stance holds (rad)."""
        return (wrap(ev.yaw[0] - self.yaw_targets[0]), wrap(ev.yaw[1] - self.yaw_targets[1]))

    def residual(self, ev: StanceEvaluation) -> list[float]:
        """F(u): COM − target (m) and the foot-yaw errors (rad)."""
        t = self.target
        return [ev.com[0] - t[0], ev.com[1] - t[1], ev.com[2] - t[2], *self.yaw_error(ev)]

    def com_error(self, ev: StanceEvaluation) -> float:
        t = self.target
        return math.sqrt((ev.com[0] - t[0]) ** 2 + (ev.com[1] - t[1]) ** 2 + (ev.com[2] - t[2]) ** 2)

    def joint_positions(self, ev: StanceEvaluation) -> dict[str, float]:
        left, right = ev.legs
        h = ev.hyp
        return dict(zip(LEG_JOINT_NAMES, (h, *left[:5], h, *right[:5])))

    def rotation(self, psi: float) -> np.ndarray:
        return np.array(rpy_entries(self.roll, self.pitch, psi)).reshape(3, 3)
