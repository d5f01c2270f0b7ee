"""The NAO body model: joints, limits, masses and the leg dimensions the solver uses.

Frames follow the URDF: every body's frame sits at its joint origin and equals the
torso frame at the zero pose (x forward, y left, z up). Lengths in metres, angles in
radians, masses in kilograms.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..exceptions import InvalidInputError
from .nao_data import MODEL_DATA

MODEL_VERSIONS: tuple[str, ...] = ("v33", "v40", "v50")

#: All 26 joints in NAOqi's order (the order of published JointStates).
ALL_JOINT_NAMES: tuple[str, ...] = (
    "HeadYaw", "HeadPitch",
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand",
    "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll",
    "RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll",
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand",
)
LEG_JOINT_SUFFIXES: tuple[str, ...] = (
    "HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")
#: The 12 leg joints (both HipYawPitch names), left leg first, in chain order.
LEG_JOINT_NAMES: tuple[str, ...] = tuple(
    side + suffix for side in ("L", "R") for suffix in LEG_JOINT_SUFFIXES)
#: Head and arm joints: not solved for, but counted in the COM at their given angles.
UPPER_BODY_JOINT_NAMES: tuple[str, ...] = tuple(
    n for n in ALL_JOINT_NAMES if n not in LEG_JOINT_NAMES)


@dataclass(frozen=True)
class Joint:
    """One revolute joint and the body it moves.

    ``origin`` is the joint position in the parent body's frame (m), ``axis`` a unit
    vector in that frame, ``com`` the moved body's centre of mass in its own frame (m),
    ``inertia`` its inertia tensor about that COM in its own axes, as the URDF's
    (ixx, ixy, ixz, iyy, iyz, izz) in kg·m² (see :func:`inertia_matrix`).
    """

    name: str
    parent: str  #: parent joint name, "" for the torso
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    effort: float
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6


def inertia_matrix(inertia: tuple[float, ...]) -> np.ndarray:
    """The symmetric 3×3 matrix of (ixx, ixy, ixz, iyy, iyz, izz)."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)


@dataclass(frozen=True)
class LegDimensions:
    """Named leg dimensions (m) shared by both legs (the right leg mirrors y)."""

    hip_offset_y: float  #: torso origin to hip joint, lateral
    hip_offset_z: float  #: torso origin to hip joint, vertical (negative: below)
    thigh_length: float  #: hip to knee
    tibia_length: float  #: knee to ankle
    foot_height: float  #: ankle joint centre above the sole


@dataclass(frozen=True)
class NaoModel:
    """A NAO version's kinematic and mass data."""

    version: str
    torso_mass: float
    torso_com: tuple[float, float, float]
    joints: Mapping[str, Joint]
    frames: Mapping[str, tuple[str, tuple[float, float, float]]]
    legs: LegDimensions
    #: torso inertia (ixx, ixy, ixz, iyy, iyz, izz) about ``torso_com``, torso axes (kg·m²)
    torso_inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6

    @property
    def total_mass(self) -> float:
        """Whole-body mass (kg)."""
        return self.torso_mass + sum(j.mass for j in self.joints.values())

    def limits(self, names: tuple[str, ...] = LEG_JOINT_NAMES) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper limits (rad) of ``names`` as two arrays."""
        return (np.array([self.joints[n].lower for n in names]),
                np.array([self.joints[n].upper for n in names]))

    def sole_outline(self, side: str) -> np.ndarray:
        """The sole's support rectangle (4×2, m) in the ankle frame's x–y: the four FSRs."""
        corners = ("FL", "FR", "RR", "RL")
        return np.array([self.frames[f"{side}Fsr{c}_frame"][1][:2] for c in corners])


def _normalised(v: tuple[float, ...]) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    return tuple(float(x) for x in a / np.linalg.norm(a))  # the URDF writes 0.707106 for 1/√2


@lru_cache(maxsize=None)
def load_model(version: str = "v50") -> NaoModel:
    """The model of NAO ``version`` ("v33", "v40" or "v50"; V6 shares V5's data)."""
    if version not in MODEL_DATA:
        raise InvalidInputError(
            "model", f"unknown NAO model {version!r}; expected one of {', '.join(MODEL_VERSIONS)}")
    data = MODEL_DATA[version]
    joints = {}
    for (name, parent, origin, axis, lower, upper, velocity, effort, mass, com,
         inertia) in data["joints"]:
        joints[name] = Joint(name, parent, origin, _normalised(axis), lower, upper, velocity,
                             effort, mass, com, inertia)
    joints = {n: joints[n] for n in ALL_JOINT_NAMES}
    hip = joints["LHipYawPitch"].origin
    legs = LegDimensions(
        hip_offset_y=hip[1], hip_offset_z=hip[2],
        thigh_length=-joints["LKneePitch"].origin[2],
        tibia_length=-joints["LAnklePitch"].origin[2],
        foot_height=-data["frames"]["l_sole"][1][2],
    )
    return NaoModel(version, data["torso_mass"], data["torso_com"], MappingProxyType(joints),
                    MappingProxyType(dict(data["frames"])), legs, data["torso_inertia"])
