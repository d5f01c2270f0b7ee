"""A stance's postures on numpy arrays of N rows: ``StancePostures.evaluate`` for many
(p, ψ, h) at once, each row with its own ankles and torso roll and pitch.

For each row the torso at R = Rz(ψ)·Ry(θ)·Rx(φ), each leg's HipYawPitch rotation by h
about its axis (Rodrigues, eq. 3), both legs in closed form (eq. 9–14, ``solve_leg`` on
arrays), the whole-body COM, each foot's yaw, and whether every joint (and, planted,
h) is inside its limits with both ankles in reach.
"""
from __future__ import annotations

from typing import NamedTuple, Optional

import numpy as np

from ...kinematics.rotations import yaw_turned
from ..legs.leg_kinematics import LegFrame, LegSolution, solve_leg
from ..numerics.array_ops import ARRAY
from ..stances.stance_postures import StanceModel


class RowPostures(NamedTuple):
    """The postures of N rows (arrays of N, or tuples of them)."""

    legs: tuple[LegSolution, LegSolution]
    frames: tuple[LegFrame, LegFrame]
    com: np.ndarray  #: (N, 3) m in W
    yaw: np.ndarray  #: (N, 2) (left, right) foot yaw (rad)
    feasible: np.ndarray  #: (N,) every joint inside its limits, both ankles in reach


def rotations(roll: np.ndarray, pitch: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rz(ψ)·Ry(θ)·Rx(φ) per row, as its 9 entries (row-major)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(psi), np.sin(psi)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def _pelvis_from_world(r: tuple, nn: tuple, cross: tuple, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """M = Rhyp(h)ᵀ·Rᵀ (W → a leg's pelvis frame, 9 entries): Rhyp(h)ᵀ = c·I − s·[n]× +
    (1 − c)·n·nᵀ from the axis terms ``nn`` (n·nᵀ) and ``cross`` of ``StanceModel``."""
    v = 1.0 - c
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
    h0, h1, h2 = c + v * nn[0], s * cross[0] + v * nn[1], s * cross[1] + v * nn[2]
    h3, h4, h5 = s * cross[2] + v * nn[3], c + v * nn[4], s * cross[3] + v * nn[5]
    h6, h7, h8 = s * cross[4] + v * nn[6], s * cross[5] + v * nn[7], c + v * nn[8]
    return (h0 * r0 + h1 * r1 + h2 * r2, h0 * r3 + h1 * r4 + h2 * r5, h0 * r6 + h1 * r7 + h2 * r8,
            h3 * r0 + h4 * r1 + h5 * r2, h3 * r3 + h4 * r4 + h5 * r5, h3 * r6 + h4 * r7 + h5 * r8,
            h6 * r0 + h7 * r1 + h8 * r2, h6 * r3 + h7 * r4 + h8 * r5, h6 * r6 + h7 * r7 + h8 * r8)


def _frames(sm: StanceModel, r: tuple, ankles: tuple[np.ndarray, np.ndarray],
            h: np.ndarray) -> tuple[list[LegFrame], tuple[np.ndarray, ...]]:
    """Each leg's frame (``leg_frame``) at torso rotation ``r`` and HipYawPitch ``h``, and the
    pelvis bodies' moment (torso frame): ``StancePostures._pelvis`` on arrays."""
    c, s = np.cos(h), np.sin(h)
    frames = []
    for (nn, cross), (e_o, a_o, b_o), ankle in zip(sm.axis_terms, sm.hip_terms, ankles):
        m = _pelvis_from_world(r, nn, cross, c, s)
        hip = (e_o[0] + c * a_o[0] - s * b_o[0], e_o[1] + c * a_o[1] - s * b_o[1], e_o[2] + c * a_o[2] - s * b_o[2])
        ax, ay, az = ankle[:, 0], ankle[:, 1], ankle[:, 2]
        q = (m[0] * ax + m[1] * ay + m[2] * az - hip[0], m[3] * ax + m[4] * ay + m[5] * az - hip[1],
             m[6] * ax + m[7] * ay + m[8] * az - hip[2])
        frames.append(LegFrame(m, q, (m[2], m[5], m[8])))
    e, a, b = sm.pelvis_terms
    return frames, (e[0] + c * a[0] + s * b[0], e[1] + c * a[1] + s * b[1], e[2] + c * a[2] + s * b[2])


def foot_yaws(frame: LegFrame, sol: LegSolution) -> np.ndarray:
    """``stance_postures.foot_yaw`` on arrays: the foot's x axis Mᵀ·Rx(roll)·Ry(φ)·e_x in W."""
    phi = sol.pitch + sol.knee + sol.ankle_pitch
    ca, sa, cp, sp = np.cos(sol.roll), np.sin(sol.roll), np.cos(phi), np.sin(phi)
    m = frame.m
    v0, v1, v2 = cp, sa * sp, -ca * sp
    return np.arctan2(m[1] * v0 + m[4] * v1 + m[7] * v2, m[0] * v0 + m[3] * v1 + m[6] * v2)


def evaluate_rows(sm: StanceModel, roll: np.ndarray, pitch: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
                  fixed_moment: tuple[float, float, float], p: np.ndarray, psi: np.ndarray, h: np.ndarray,
                  r0: Optional[tuple] = None) -> RowPostures:
    """The postures at torso positions ``p`` (N, 3), torso yaws ``psi`` and HipYawPitch ``h``
    (``r0``: Ry(θ)·Rx(φ) per row, if worked out already)."""
    r = rotations(roll, pitch, psi) if r0 is None else yaw_turned(r0, np.cos(psi), np.sin(psi))
    frames, (qx, qy, qz) = _frames(sm, r, ankles, h)
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    legs = tuple(solve_leg(leg, fr, px, py, pz, ARRAY) for leg, fr in zip(sm.legs, frames))
    fx, fy, fz = fixed_moment[0] + qx, fixed_moment[1] + qy, fixed_moment[2] + qz
    k = 1.0 / sm.mass
    (lx, ly, lz), (rx, ry, rz) = legs[0].moment, legs[1].moment
    com = np.stack([px + (r[0] * fx + r[1] * fy + r[2] * fz + lx + rx) * k,
                    py + (r[3] * fx + r[4] * fy + r[5] * fz + ly + ry) * k,
                    pz + (r[6] * fx + r[7] * fy + r[8] * fz + lz + rz) * k], -1)
    yaw = np.stack([foot_yaws(frames[0], legs[0]), foot_yaws(frames[1], legs[1])], -1)
    angles = np.stack([a for sol in legs for a in sol[:5]], -1)
    feasible = ((legs[0].reach_excess <= 0.0) & (legs[1].reach_excess <= 0.0)
                & np.all((angles >= sm.lower_array) & (angles <= sm.upper_array), axis=1)
                & (h >= sm.hyp_lower) & (h <= sm.hyp_upper))
    return RowPostures(legs, tuple(frames), com, yaw, feasible)


def wrap_rows(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (−π, π] (``stance_postures.wrap`` on arrays)."""
    inside = (a > -np.pi) & (a <= np.pi)
    if inside.all():
        return a
    return np.where(inside, a, np.arctan2(np.sin(a), np.cos(a)))
