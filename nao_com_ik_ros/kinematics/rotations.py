"""Rotations: Rodrigues' formula (paper eq. 3), roll–pitch–yaw and quaternions.

Roll–pitch–yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll). Quaternions are
(x, y, z, w) as in geometry_msgs.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np


def axis_angle_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about unit ``axis`` (eq. 3):
    T_ij = n_i n_j (1 − cos α) + δ_ij cos α − ε_ijk n_k sin α."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return np.array([
        [x * x * v + c, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, y * y * v + c, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, z * z * v + c],
    ])


def rpy_entries(roll: Any, pitch: Any, yaw: Any, trig: Any = math) -> tuple:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) as 9 entries, row-major: floats with ``trig`` the math
    module (the solver's hot path: no numpy), or arrays of rows with ``trig`` numpy."""
    cr, sr = trig.cos(roll), trig.sin(roll)
    cp, sp = trig.cos(pitch), trig.sin(pitch)
    cy, sy = trig.cos(yaw), trig.sin(yaw)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def yaw_turned(r0: Sequence, c, s) -> tuple:
    """Rz(yaw)·R₀ as 9 entries (row-major), from R₀'s 9 entries and c = cos(yaw), s = sin(yaw):
    a yaw turns R₀'s first two rows only. Floats or numpy arrays of rows alike."""
    a0, a1, a2, b0, b1, b2, z0, z1, z2 = r0
    return (c * a0 - s * b0, c * a1 - s * b1, c * a2 - s * b2, s * a0 + c * b0, s * a1 + c * b1, s * a2 + c * b2,
            z0, z1, z2)


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    return np.array(rpy_entries(roll, pitch, yaw)).reshape(3, 3)


def matrix_to_rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_to_matrix` (pitch in [−π/2, π/2])."""
    r = np.asarray(rotation)
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return roll, pitch, yaw


def quaternion_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_to_rpy(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad) of a unit quaternion (x, y, z, w)."""
    return matrix_to_rpy(quaternion_to_matrix(x, y, z, w))


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def matrix_to_quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix; exact at every angle
    (no roll/pitch/yaw in between, so also at pitch ±90°: Shepperd's method, which takes
    the square root of the largest of 1 + trace and 1 + 2 R_ii − trace)."""
    r = np.asarray(rotation, dtype=float)
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    i = int(np.argmax((r[0, 0], r[1, 1], r[2, 2])))
    if trace >= r[i, i]:
        w = 0.5 * math.sqrt(max(0.0, 1.0 + trace))
        q = ((r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w), w)
    else:
        j, k = (i + 1) % 3, (i + 2) % 3
        v = [0.0, 0.0, 0.0]
        v[i] = 0.5 * math.sqrt(max(0.0, 1.0 + 2.0 * r[i, i] - trace))
        v[j] = (r[j, i] + r[i, j]) / (4 * v[i])
        v[k] = (r[k, i] + r[i, k]) / (4 * v[i])
        q = (*v, (r[k, j] - r[j, k]) / (4 * v[i]))
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0.0:
        q = -q
    return tuple(float(c) for c in q)
