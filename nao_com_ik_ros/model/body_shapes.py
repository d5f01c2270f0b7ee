"""Simple visual shapes of NAO's bodies (boxes, cylinders, a sphere), sized from the model data.

NAO's meshes are not part of the package, so the robot is drawn from primitives that the
model's own lengths fix:

* a cylinder along every bone: from a body's joint origin to each child joint origin that
  lies more than :data:`MIN_BONE` away (thigh, tibia, upper arm, forearm, hand);
* the torso as a box from the hips to the neck, as wide as the shoulders;
* the head as a sphere above the neck;
* each foot as a box on its sole rectangle (NAO's 0.16 m × 0.088 m sole, centred under the
  four force-sensitive resistors) from the sole plane up.

Every shape is given in its body's frame (the URDF link frame: origin at the joint, axes
those of the torso at the zero pose), with an orientation as URDF roll, pitch, yaw
(R = Rz(yaw)·Ry(pitch)·Rx(roll)); a cylinder's axis is its frame's z, as in URDF.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .nao_model import NaoModel

#: NAO's sole (m): length along the foot's x, width along its y (Aldebaran's H25
#: documentation; the SimSpark NAO model and this package's MuJoCo model use the same box)
SOLE_LENGTH = 0.16
SOLE_WIDTH = 0.088
FOOT_THICKNESS = 0.03  #: m: the foot box above the sole plane (the ankle centre is 0.045 m up)
HEAD_RADIUS = 0.055  #: m: the head sphere, centred this far above the HeadPitch origin
TORSO_DEPTH = 0.09  #: m: the torso box along x
MIN_BONE = 0.01  #: m: child joints closer than this to their parent get no cylinder
LEG_RADIUS = 0.025  #: m
ARM_RADIUS = 0.018  #: m
NECK_RADIUS = 0.02  #: m

WHITE = (0.92, 0.92, 0.9, 1.0)
GREY = (0.45, 0.47, 0.5, 1.0)
#: material name -> RGBA, as the URDF's <material> elements
MATERIALS = {"nao_white": WHITE, "nao_grey": GREY}


@dataclass(frozen=True)
class Shape:
    """One visual primitive in a body's frame. ``kind`` is "box" (``size``: x, y, z lengths),
    "cylinder" (``size``: radius, length; axis along the shape frame's z) or "sphere"
    (``size``: radius,); all in m. ``rpy`` (rad) turns the shape frame in the body frame."""

    body: str  #: model body ("" the torso, else the joint that moves it)
    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: str = "nao_white"


def z_onto(direction) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of a rotation that takes z onto the unit ``direction``.

    With yaw 0, Ry(p)·Rx(r)·z = (sin p cos r, −sin r, cos p cos r), so r = −asin(d_y) and
    p = atan2(d_x, d_z).
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    return (math.atan2(-d[1], math.hypot(d[0], d[2])), math.atan2(d[0], d[2]), 0.0)


def sole_rectangle(model: NaoModel, side: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """Centre (x, y) and half sizes (m) of the ``side`` ("L"/"R") sole in its ankle frame:
    :data:`SOLE_LENGTH` × :data:`SOLE_WIDTH`, centred under the four FSRs."""
    fsr = model.sole_outline(side)
    cx, cy = 0.5 * (fsr.min(axis=0) + fsr.max(axis=0))
    return (float(cx), float(cy)), (SOLE_LENGTH / 2.0, SOLE_WIDTH / 2.0)


def _radius(name: str) -> float:
    if "Head" in name:
        return NECK_RADIUS
    if any(part in name for part in ("Shoulder", "Elbow", "Wrist", "Hand")):
        return ARM_RADIUS
    return LEG_RADIUS


def _bones(model: NaoModel) -> list[Shape]:
    shapes = []
    for joint in model.joints.values():
        if joint.parent == "":
            continue  # the torso box covers hips, shoulders and neck
        parent = model.joints[joint.parent]
        offset = np.asarray(joint.origin, dtype=float)
        length = float(np.linalg.norm(offset))
        if length <= MIN_BONE:
            continue
        material = "nao_grey" if "Knee" in parent.name or "Elbow" in parent.name else "nao_white"
        shapes.append(Shape(parent.name, "cylinder", (_radius(parent.name), length),
                            tuple(float(v) for v in offset / 2.0), z_onto(offset), material))
    return shapes


def body_shapes(model: NaoModel) -> list[Shape]:
    """The visual shapes of every body of ``model``, in a fixed order."""
    hip_z = model.legs.hip_offset_z
    neck_z = model.joints["HeadYaw"].origin[2]
    shoulder_y = abs(model.joints["LShoulderPitch"].origin[1])
    torso = Shape("", "box", (TORSO_DEPTH, 2.0 * (shoulder_y - ARM_RADIUS), neck_z - hip_z),
                  (0.0, 0.0, 0.5 * (neck_z + hip_z)))
    neck = Shape("HeadYaw", "cylinder", (NECK_RADIUS, 0.02), (0.0, 0.0, 0.0), material="nao_grey")
    head = Shape("HeadPitch", "sphere", (HEAD_RADIUS,), (0.0, 0.0, HEAD_RADIUS))
    shapes = [torso, neck, head, *_bones(model)]
    for side, sole_frame in (("L", "l_sole"), ("R", "r_sole")):
        (cx, cy), (hx, hy) = sole_rectangle(model, side)
        sole_z = model.frames[sole_frame][1][2]
        shapes.append(Shape(f"{side}AnkleRoll", "box", (2.0 * hx, 2.0 * hy, FOOT_THICKNESS),
                            (cx, cy, sole_z + FOOT_THICKNESS / 2.0), material="nao_grey"))
    return shapes
