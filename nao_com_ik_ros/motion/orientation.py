"""Torso orientation on the motion's clock: rotation vectors relative to a base rotation.

A motion's torso orientation is R(t) = R₀·exp([θ(t)]×), θ a quintic channel triple from the
current (θ = 0, θ̇, θ̈) to θ_f = log(R₀ᵀ·R₁); from rest this is the slerp from R₀ to R₁ on
the motion's clock σ(t/T). Roll–pitch–yaw as everywhere: R = Rz(yaw)·Ry(pitch)·Rx(roll).
"""
from __future__ import annotations

import math

import numpy as np

from ..kinematics.rotations import matrix_to_rpy, rpy_to_matrix

__all__ = ["exp_map", "log_map", "matrix_to_rpy", "rpy_to_matrix", "relative_rates"]


def exp_map(theta) -> np.ndarray:
    """Rotation matrix of the rotation vector ``theta`` (rad), Rodrigues' formula."""
    theta = np.asarray(theta, dtype=float)
    angle = float(np.linalg.norm(theta))
    k = np.array([[0.0, -theta[2], theta[1]], [theta[2], 0.0, -theta[0]], [-theta[1], theta[0], 0.0]])
    if angle < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + math.sin(angle) / angle * k + (1.0 - math.cos(angle)) / angle ** 2 * (k @ k)


def log_map(rotation) -> np.ndarray:
    """Rotation vector (rad) of a rotation matrix (angle < π)."""
    r = np.asarray(rotation, dtype=float)
    cos = max(-1.0, min(1.0, 0.5 * (np.trace(r) - 1.0)))
    angle = math.acos(cos)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * axis
    return angle / (2.0 * math.sin(angle)) * axis


def relative_rates(rotation_at, t: float, base: np.ndarray, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives (rad/s, rad/s²) at ``t`` of θ(t) = log(baseᵀ·R(t)),
    for a rotation ``rotation_at(time)`` whose value at ``t`` is ``base``: the state a
    re-planned orientation starts from (central differences)."""
    plus = log_map(base.T @ rotation_at(t + h))
    minus = log_map(base.T @ rotation_at(max(0.0, t - h)))
    hm = t - max(0.0, t - h)
    if hm < h:  # at the start: one-sided, the motion was at its initial state
        return (plus - minus) / (h + hm), np.zeros(3)
    return (plus - minus) / (2.0 * h), (plus + minus) / (h * h)
