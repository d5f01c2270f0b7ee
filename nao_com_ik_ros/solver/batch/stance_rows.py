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

from ...kinematics.rotations import rpy_entries, yaw_turned
from ..legs.leg_kinematics import LegFrame, LegSolution, foot_yaw, solve_leg
from ..numerics.array_ops import ARRAY
from ..stances.stance_postures import StanceModel, whole_body_com


class RowPostures(NamedTuple):
    """The postures of N rows (arrays of N, or tuples of them)."""

    legs: tuple[LegSolution, LegSolution]
    frames: tuple[LegFrame, LegFrame]
    com: np.ndarray  #: (N, 3) m in W
    yaw: np.ndarray  #: (N, 2) (left, right) foot yaw (rad)
    feasible: np.ndarray  #: (N,) every joint inside its limits, both ankles in reach


def evaluate_rows(sm: StanceModel, roll: np.ndarray, pitch: np.ndarray, ankles: tuple[np.ndarray, np.ndarray],
                  fixed_moment: tuple[float, float, float], p: np.ndarray, psi: np.ndarray, h: np.ndarray,
                  r0: Optional[tuple] = None) -> RowPostures:
    """The postures at torso positions ``p`` (N, 3), torso yaws ``psi`` and HipYawPitch ``h``
    (``r0``: Ry(θ)·Rx(φ) per row, if worked out already)."""
    r = rpy_entries(roll, pitch, psi, np) if r0 is None else yaw_turned(r0, np.cos(psi), np.sin(psi))
    frames, pelvis = sm.leg_frames(r, [tuple(ankle.T) for ankle in ankles], np.cos(h), np.sin(h))
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    legs = tuple(solve_leg(leg, fr, px, py, pz, ARRAY) for leg, fr in zip(sm.legs, frames))
    com = np.stack(whole_body_com(px, py, pz, r, fixed_moment, pelvis, legs, sm.mass), -1)
    yaw = np.stack([foot_yaw(frames[0], legs[0], ARRAY), foot_yaw(frames[1], legs[1], ARRAY)], -1)
    angles = np.stack([a for sol in legs for a in sol[:5]], -1)
    feasible = ((legs[0].reach_excess <= 0.0) & (legs[1].reach_excess <= 0.0)
                & np.all((angles >= sm.lower_array) & (angles <= sm.upper_array), axis=1)
                & (h >= sm.hyp_lower) & (h <= sm.hyp_upper))
    return RowPostures(legs, frames, com, yaw, feasible)


def wrap_rows(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (−π, π] (``stance_postures.wrap`` on arrays)."""
    inside = (a > -np.pi) & (a <= np.pi)
    if inside.all():
        return a
    return np.where(inside, a, np.arctan2(np.sin(a), np.cos(a)))
