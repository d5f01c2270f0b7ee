"""The closed-form NAO leg in double support (paper eq. 9–14) and the leg's mass moment.

With ``HipYawPitch`` fixed, a NAO leg has five joints — hip roll and pitch, knee, ankle
pitch and roll — for five conditions: the ankle centre at its place (3) and the sole
flat, i.e. the foot normal along W's vertical (2). The foot's yaw is what is left over.

In the pelvis frame P (the torso frame turned by ``HipYawPitch``, origin at the hip):
- hip roll turns the ankle into the leg's sagittal plane;
- the hip–ankle distance S fixes the knee by the law of cosines (eq. 13);
- hip pitch is the hip–ankle line's angle less the thigh's offset from it (eq. 11–12);
- the vertical seen from below the hip roll fixes ankle roll and pitch (eq. 9, 14):
  Ry(φ)·Rx(r)·e_z = n, φ = hip pitch + knee + ankle pitch.

Everything is written component by component through ``ops`` (``array_ops``) so one
code path serves a single solve (floats) and the batch solver (arrays of N targets).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, NamedTuple, Optional

import numpy as np

from ...model import NaoModel

#: Joint suffixes the closed form solves, in chain order (``HipYawPitch`` is given).
SOLVED_SUFFIXES: tuple[str, ...] = ("HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")


@dataclass(frozen=True)
class LegBodies:
    """One leg's fixed data: lengths (m), limits (rad), masses (kg), body COMs (m)."""

    side: str  #: "L" or "R"
    names: tuple[str, ...]  #: the five solved joints
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    hip_origin: np.ndarray  #: hip joint centre in the torso frame
    hip_yaw_pitch_axis: tuple[float, float, float]
    thigh: float
    tibia: float
    pelvis_mass: float
    pelvis_com: np.ndarray
    masses: tuple[float, ...]  #: hip-roll body, thigh, tibia, ankle-pitch body, foot
    coms: tuple[tuple[float, float, float], ...]  #: same order, each in its own frame
    # derived in __post_init__: first moments m·c (kg·m) and the sums the closed form reuses
    first_moments: tuple[tuple[float, float, float], ...] = field(init=False)
    tibia_mass: float = field(init=False)
    ankle_mass: float = field(init=False)  #: ankle-pitch body + foot, both hung at the ankle centre
    fixed_y_moment: float = field(init=False)  #: Σ m·c_y of the bodies the foot roll does not turn

    @property
    def moving_mass(self) -> float:
        """Mass below the hip-roll joint (kg)."""
        return sum(self.masses)

    def __post_init__(self) -> None:
        mc = tuple(tuple(m * c for c in com) for m, com in zip(self.masses, self.coms))
        object.__setattr__(self, "first_moments", mc)  # frozen: set once, here
        object.__setattr__(self, "tibia_mass", self.masses[2])
        object.__setattr__(self, "ankle_mass", self.masses[3] + self.masses[4])
        object.__setattr__(self, "fixed_y_moment", mc[0][1] + mc[1][1] + mc[2][1] + mc[3][1])

    @classmethod
    def from_model(cls, model: NaoModel, side: str) -> "LegBodies":
        names = tuple(side + s for s in SOLVED_SUFFIXES)
        joints = [model.joints[n] for n in names]
        hyp = model.joints[side + "HipYawPitch"]
        return cls(
            side=side, names=names,
            lower=tuple(j.lower for j in joints), upper=tuple(j.upper for j in joints),
            hip_origin=np.asarray(hyp.origin), hip_yaw_pitch_axis=hyp.axis,
            thigh=model.legs.thigh_length, tibia=model.legs.tibia_length,
            pelvis_mass=hyp.mass, pelvis_com=np.asarray(hyp.com),
            masses=tuple(j.mass for j in joints), coms=tuple(tuple(j.com) for j in joints),
        )


class LegFrame(NamedTuple):
    """One leg's constants for one solve (torso orientation, ankle place, HipYawPitch).

    ``m`` is W→P (row-major, 9 entries), ``q`` the ankle in P when the torso origin is at
    W's origin, ``n`` W's vertical in P. Entries are floats or arrays of N targets.
    """

    m: tuple[Any, ...]
    q: tuple[Any, Any, Any]
    n: tuple[Any, Any, Any]


def leg_frame(torso_rotation: tuple[float, ...], ankle_w: tuple[float, float, float],
              hyp_t: Optional[tuple[float, ...]], hip_p: tuple[float, float, float]) -> LegFrame:
    """Constants of one leg for one target, in plain floats (numpy is slower on one number).

    ``torso_rotation`` is T→W (9 entries, row-major), ``ankle_w`` the ankle in W,
    ``hyp_t`` the HipYawPitch rotation T→P (9 entries; None at 0 rad), ``hip_p`` the hip in P."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = torso_rotation
    if hyp_t is None:  # HipYawPitch at 0: P is the torso frame turned by nothing
        m = (r0, r3, r6, r1, r4, r7, r2, r5, r8)  # Rᵀ: W→P
    else:
        h0, h1, h2, h3, h4, h5, h6, h7, h8 = hyp_t
        m = (h0 * r0 + h1 * r1 + h2 * r2, h0 * r3 + h1 * r4 + h2 * r5, h0 * r6 + h1 * r7 + h2 * r8,
             h3 * r0 + h4 * r1 + h5 * r2, h3 * r3 + h4 * r4 + h5 * r5, h3 * r6 + h4 * r7 + h5 * r8,
             h6 * r0 + h7 * r1 + h8 * r2, h6 * r3 + h7 * r4 + h8 * r5, h6 * r6 + h7 * r7 + h8 * r8)  # Rhypᵀ·Rᵀ
    ax, ay, az = ankle_w
    q = (m[0] * ax + m[1] * ay + m[2] * az - hip_p[0], m[3] * ax + m[4] * ay + m[5] * az - hip_p[1],
         m[6] * ax + m[7] * ay + m[8] * az - hip_p[2])
    return LegFrame(m, q, (m[2], m[5], m[8]))


def leg_frames(torso_rotations: np.ndarray, ankles_w: np.ndarray, hyp_t: np.ndarray,
               hip_p: np.ndarray) -> LegFrame:
    """:func:`leg_frame` for N targets: N×3×3 rotations and N×3 ankles; entries are arrays."""
    m = np.einsum("ij,nkj->nik", hyp_t, torso_rotations)
    q = np.einsum("nij,nj->ni", m, ankles_w) - hip_p
    return LegFrame(tuple(m[:, i, j] for i in range(3) for j in range(3)),
                    tuple(q[:, i] for i in range(3)), tuple(m[:, i, 2] for i in range(3)))


class LegSolution(NamedTuple):
    """Five joint angles (rad), how far the ankle is out of reach (m, ≤ 0 when reachable),
    and the leg's mass moment below the hip roll, Σ mᵢ·rᵢ in W axes about the hip (kg·m)."""

    roll: Any
    pitch: Any
    knee: Any
    ankle_pitch: Any
    ankle_roll: Any
    reach_excess: Any
    moment: tuple[Any, Any, Any]


def solve_leg(b: LegBodies, f: LegFrame, px: Any, py: Any, pz: Any, ops: Any) -> LegSolution:
    """Closed-form leg for the torso origin at (px, py, pz) in W."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = f.m
    # ankle relative to the hip, in the pelvis frame (eq. 11–12)
    x = f.q[0] - (m00 * px + m01 * py + m02 * pz)
    y = f.q[1] - (m10 * px + m11 * py + m12 * pz)
    z = f.q[2] - (m20 * px + m21 * py + m22 * pz)
    l1, l2 = b.thigh, b.tibia
    s2 = x * x + y * y + z * z
    reach_excess = ops.sqrt(s2) - (l1 + l2)
    # knee by the law of cosines (eq. 13); the extended branch, knee ≥ 0
    ck = ops.clip((s2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0)
    knee = ops.acos(ck)
    sk = ops.sqrt(1.0 - ck * ck)
    # hip roll puts the ankle in the sagittal plane of the leg
    roll = ops.atan2(y, -z)
    ca, sa = ops.cos(roll), ops.sin(roll)
    rho = ca * -z + sa * y  # hip-to-ankle depth below the hip, in that plane
    # hip pitch: the hip–ankle line's angle less the thigh's offset from it
    pitch = ops.atan2(-x, rho) - ops.atan2(l2 * sk, l1 + l2 * ck)
    # ankle (eq. 9, 14): W's vertical seen after hip roll must be Ry(φ)·Rx(r)·e_z
    nx = f.n[0]
    ny = ca * f.n[1] + sa * f.n[2]
    nz = -sa * f.n[1] + ca * f.n[2]
    ankle_roll = -ops.asin(ops.clip(ny, -1.0, 1.0))
    phi = ops.atan2(nx, nz)
    ankle_pitch = phi - pitch - knee

    # mass moment about the hip in the hip-roll frame H: Σ m·(origin + R·c) = Σ (m·origin + R·(m·c))
    roll_mc, thigh_mc, tibia_mc, ankle_mc, foot_mc = b.first_moments
    sb, cb = ops.sin(pitch), ops.cos(pitch)
    sbk, cbk = ops.sin(pitch + knee), ops.cos(pitch + knee)
    sp, cp = ops.sin(phi), ops.cos(phi)
    sr, cr = -ny, ops.cos(ankle_roll)
    foot_y = cr * foot_mc[1] - sr * foot_mc[2]  # Rx(r)·(m·c) of the foot
    foot_z = sr * foot_mc[1] + cr * foot_mc[2]
    l1_tibia = l1 * b.tibia_mass  # the knee's origin carries the tibia's mass
    hx = (roll_mc[0] + cb * thigh_mc[0] + sb * thigh_mc[2]
          - l1_tibia * sb + cbk * tibia_mc[0] + sbk * tibia_mc[2]
          + b.ankle_mass * x + cp * (ankle_mc[0] + foot_mc[0]) + sp * (ankle_mc[2] + foot_z))
    hy = b.fixed_y_moment + foot_y
    hz = (roll_mc[2] - sb * thigh_mc[0] + cb * thigh_mc[2]
          - l1_tibia * cb - sbk * tibia_mc[0] + cbk * tibia_mc[2]
          - b.ankle_mass * rho - sp * (ankle_mc[0] + foot_mc[0]) + cp * (ankle_mc[2] + foot_z))
    # to P (Rx(roll)·h), then to W axes (Mᵀ)
    py_ = ca * hy - sa * hz
    pz_ = sa * hy + ca * hz
    moment = (m00 * hx + m10 * py_ + m20 * pz_,
              m01 * hx + m11 * py_ + m21 * pz_,
              m02 * hx + m12 * py_ + m22 * pz_)
    return LegSolution(roll, pitch, knee, ankle_pitch, ankle_roll, reach_excess, moment)


def foot_yaw(f: LegFrame, sol: LegSolution, ops: Any) -> Any:
    """Yaw of the flat sole about W's z (rad): the foot's x axis Mᵀ·Rx(roll)·Ry(φ)·e_x in W,
    φ = hip pitch + knee + ankle pitch (what the closed form leaves over)."""
    phi = sol.pitch + sol.knee + sol.ankle_pitch
    ca, sa, cp, sp = ops.cos(sol.roll), ops.sin(sol.roll), ops.cos(phi), ops.sin(phi)
    m = f.m
    v0, v1, v2 = cp, sa * sp, -ca * sp
    return ops.atan2(m[1] * v0 + m[4] * v1 + m[7] * v2, m[0] * v0 + m[3] * v1 + m[6] * v2)


def leg_angles(b: LegBodies, f: LegFrame, px: Any, py: Any, pz: Any, ops: Any) -> tuple[Any, ...]:
    """The five angles and the reach excess of :func:`solve_leg` without the mass moment:
    the same closed form, for feasibility checks on many torso positions at once."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = f.m
    x = f.q[0] - (m00 * px + m01 * py + m02 * pz)
    y = f.q[1] - (m10 * px + m11 * py + m12 * pz)
    z = f.q[2] - (m20 * px + m21 * py + m22 * pz)
    l1, l2 = b.thigh, b.tibia
    s2 = x * x + y * y + z * z
    ck = ops.clip((s2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2), -1.0, 1.0)
    knee = ops.acos(ck)
    roll = ops.atan2(y, -z)
    ca, sa = ops.cos(roll), ops.sin(roll)
    pitch = ops.atan2(-x, ca * -z + sa * y) - ops.atan2(l2 * ops.sqrt(1.0 - ck * ck), l1 + l2 * ck)
    ny = ca * f.n[1] + sa * f.n[2]
    ankle_pitch = ops.atan2(f.n[0], -sa * f.n[1] + ca * f.n[2]) - pitch - knee
    return roll, pitch, knee, ankle_pitch, -ops.asin(ops.clip(ny, -1.0, 1.0)), ops.sqrt(s2) - (l1 + l2)



def scalar_leg_solver(b: LegBodies) -> Callable[[LegFrame, float, float, float], LegSolution]:
    """:func:`solve_leg` on Python floats for one leg, its constants bound once: the same
    operations in the same order (the same result to the bit), without the per-call
    lookups — the single solve spends most of its time here."""
    l1, l2 = b.thigh, b.tibia
    l1_sq, l2_sq, two_l1_l2, reach = l1 * l1, l2 * l2, 2.0 * l1 * l2, l1 + l2
    (r0, _, r2), (t0, _, t2), (b0, _, b2), (a0, _, a2), (f0, f1, f2) = b.first_moments
    l1_tibia = l1 * b.tibia_mass
    ankle_mass, fixed_y = b.ankle_mass, b.fixed_y_moment
    af0 = a0 + f0
    sqrt, atan2, asin, acos, sin, cos = math.sqrt, math.atan2, math.asin, math.acos, math.sin, math.cos

    def solve(f: LegFrame, px: float, py: float, pz: float) -> LegSolution:
        m00, m01, m02, m10, m11, m12, m20, m21, m22 = f.m
        q0, q1, q2 = f.q
        x = q0 - (m00 * px + m01 * py + m02 * pz)
        y = q1 - (m10 * px + m11 * py + m12 * pz)
        z = q2 - (m20 * px + m21 * py + m22 * pz)
        s2 = x * x + y * y + z * z
        reach_excess = sqrt(s2) - reach
        ck = (s2 - l1_sq - l2_sq) / two_l1_l2
        ck = -1.0 if ck < -1.0 else 1.0 if ck > 1.0 else ck
        knee = acos(ck)
        sk = sqrt(1.0 - ck * ck)
        roll = atan2(y, -z)
        ca, sa = cos(roll), sin(roll)
        rho = ca * -z + sa * y
        pitch = atan2(-x, rho) - atan2(l2 * sk, l1 + l2 * ck)
        n0, n1, n2 = f.n
        ny = ca * n1 + sa * n2
        nz = -sa * n1 + ca * n2
        ankle_roll = -asin(-1.0 if ny < -1.0 else 1.0 if ny > 1.0 else ny)
        phi = atan2(n0, nz)
        ankle_pitch = phi - pitch - knee
        sb, cb = sin(pitch), cos(pitch)
        sbk, cbk = sin(pitch + knee), cos(pitch + knee)
        sp, cp = sin(phi), cos(phi)
        sr, cr = -ny, cos(ankle_roll)
        foot_y = cr * f1 - sr * f2
        foot_z = sr * f1 + cr * f2
        hx = (r0 + cb * t0 + sb * t2
              - l1_tibia * sb + cbk * b0 + sbk * b2
              + ankle_mass * x + cp * af0 + sp * (a2 + foot_z))
        hy = fixed_y + foot_y
        hz = (r2 - sb * t0 + cb * t2
              - l1_tibia * cb - sbk * b0 + cbk * b2
              - ankle_mass * rho - sp * af0 + cp * (a2 + foot_z))
        py_ = ca * hy - sa * hz
        pz_ = sa * hy + ca * hz
        return LegSolution(roll, pitch, knee, ankle_pitch, ankle_roll, reach_excess,
                           (m00 * hx + m10 * py_ + m20 * pz_, m01 * hx + m11 * py_ + m21 * pz_,
                            m02 * hx + m12 * py_ + m22 * pz_))

    return solve
