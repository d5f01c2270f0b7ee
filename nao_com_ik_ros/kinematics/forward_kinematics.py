"""Whole-body forward kinematics and centre of mass over the model's joint tree.

This is the plain reference implementation (numpy, any joint angles): the solver
uses its own specialised leg kinematics (``solver/leg_kinematics.py``) and is tested
against this module, which is in turn tested against pinocchio.
"""
from __future__ import annotations

from typing import Mapping, Optional, Sequence

import numpy as np

from ..model import NaoModel
from .rotations import axis_angle_matrix

Pose = tuple[np.ndarray, np.ndarray]  # (rotation 3×3, position 3) of a body frame in the torso frame


def body_poses(model: NaoModel, joint_positions: Mapping[str, float]) -> dict[str, Pose]:
    """Pose of every body frame in the torso frame; missing joints are at 0 rad.

    The torso is body ``""``. Joints are listed parents first in the model.
    """
    poses: dict[str, Pose] = {"": (np.eye(3), np.zeros(3))}
    for joint in model.joints.values():
        rot, pos = poses[joint.parent]
        q = float(joint_positions.get(joint.name, 0.0))
        poses[joint.name] = (rot @ axis_angle_matrix(joint.axis, q), pos + rot @ np.asarray(joint.origin))
    return poses


def chain_pose(model: NaoModel, joint_positions: Mapping[str, float], body: str) -> Pose:
    """Pose of one body frame in the torso frame through its own chain only (six joints for
    a foot instead of all 26): the same products in the same order as :func:`body_poses`,
    so the same floats."""
    chain = []
    while body:
        joint = model.joints[body]
        chain.append(joint)
        body = joint.parent
    rot, pos = np.eye(3), np.zeros(3)
    for joint in reversed(chain):
        q = float(joint_positions.get(joint.name, 0.0))
        rot, pos = rot @ axis_angle_matrix(joint.axis, q), pos + rot @ np.asarray(joint.origin)
    return rot, pos


def mass_moment(model: NaoModel, joint_positions: Mapping[str, float],
                bodies: Optional[Sequence[str]] = None) -> np.ndarray:
    """Σ mᵢ (pᵢ + Rᵢ cᵢ) (kg·m) in the torso frame of the torso and the bodies moved by the
    joints ``bodies`` (every joint's where None), at ``joint_positions``."""
    poses = body_poses(model, joint_positions)
    moment = model.torso_mass * np.asarray(model.torso_com)
    for joint in (model.joints.values() if bodies is None else (model.joints[name] for name in bodies)):
        rot, pos = poses[joint.name]
        moment = moment + joint.mass * (pos + rot @ np.asarray(joint.com))
    return moment


def com_in_torso(model: NaoModel, joint_positions: Mapping[str, float]) -> np.ndarray:
    """Whole-body COM (m) in the torso frame: Σ mᵢ (pᵢ + Rᵢ cᵢ) / Σ mᵢ."""
    return mass_moment(model, joint_positions) / model.total_mass


def frame_pose(model: NaoModel, poses: Mapping[str, Pose], frame: str) -> Pose:
    """Pose in the torso frame of a fixed frame of the model (e.g. ``l_sole``)."""
    body, offset = model.frames[frame]
    rot, pos = poses[body]
    return rot, pos + rot @ np.asarray(offset)


def support_frame(model: NaoModel, joint_positions: Mapping[str, float]) -> Pose:
    """The support frame W recovered from a double-support posture.

    Returns (R_TW, p_TW): W's axes and origin in the torso frame. z is the mean sole
    normal, y the horizontal unit vector from the right ankle to the left ankle,
    x = y × z, origin at the left ankle.
    """
    left_rot, left_ankle = chain_pose(model, joint_positions, "LAnkleRoll")
    right_rot, right_ankle = chain_pose(model, joint_positions, "RAnkleRoll")
    z = left_rot[:, 2] + right_rot[:, 2]
    z /= np.linalg.norm(z)
    y = left_ankle - right_ankle
    y -= np.dot(y, z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack((x, y, z)), left_ankle


def com_in_support(model: NaoModel, joint_positions: Mapping[str, float]) -> np.ndarray:
    """Whole-body COM (m) in the support frame W recovered from the posture itself."""
    rot_tw, origin = support_frame(model, joint_positions)
    return rot_tw.T @ (com_in_torso(model, joint_positions) - origin)


def com_in_foot_frame(model: NaoModel, joint_positions: Mapping[str, float], side: str) -> np.ndarray:
    """Whole-body COM (m) in one foot's frame: origin its ankle (``AnkleRoll`` origin), axes
    the foot's (x forward, z up along its sole normal) — W in single support on that foot."""
    rot, origin = body_poses(model, joint_positions)[f"{side}AnkleRoll"]
    return rot.T @ (com_in_torso(model, joint_positions) - origin)
