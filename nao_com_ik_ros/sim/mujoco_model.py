"""A MuJoCo model (MJCF text) of NAO, built from the package's own model data.

No URDF or mesh is read: bodies, hinge joints (origins, axes, limits), masses, COMs and
inertia tensors all come from :func:`nao_com_ik_ros.model.load_model`. Every MuJoCo body
frame is the package's body frame (at its joint origin, the torso's axes at the zero
pose), so MuJoCo's kinematics and COM equal :mod:`nao_com_ik_ros.kinematics` exactly.

What the model adds to the data:

* a free joint on the torso (the robot stands, and falls, on its own);
* a box sole under each ankle: ``SOLE_LENGTH`` × ``SOLE_WIDTH`` (0.16 m × 0.088 m, NAO's
  foot as in the SimSpark NAO model and the issue), its bottom face on the URDF's
  ``l_sole``/``r_sole`` plane (0.04511 m below the ankle joint centre; Aldebaran's H25
  documentation gives FootHeight 45.19 mm), centred under the four FSRs (x = +0.02 m in
  front of the ankle, 3.4 mm outwards) — from about 0.06 m behind the ankle to 0.10 m in
  front of it;
* simple capsules/boxes/spheres on the torso, head, thighs, shins, arms and hands that
  collide with the floor only and exist to detect a fall (no mass: every body's inertia
  is the ``<inertial>`` element; nothing on the robot collides with itself);
* a floor plane (sliding friction ``friction``, 1.0 by default), gravity 9.81 m/s²;
* one position actuator per motor: 25 (``LHipYawPitch`` drives both hip yaw-pitch joints,
  ``RHipYawPitch`` follows it through an equality constraint — NAO's one motor), with
  stiffness ``kp`` and damping ``kv``, torque limits ``forcerange`` = ±``torque_scale`` × the
  URDF effort (3.0–3.3 N·m on the legs; Aldebaran's motor table gives 1.6–2.5 N·m nominal,
  7.8–12 N·m stall at the leg joints), and joint armature (the gearboxes' reflected rotor
  inertia, ``ARMATURE``).

The V3.3 URDF's hip-roll inertia tensors break the triangle inequality of principal
moments (MuJoCo refuses such a body); :func:`balanced_inertia` raises the smaller principal
moments just enough (a change of ~1e-5 kg·m² that no COM or contact figure can see).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..model import NaoModel, inertia_matrix

#: NAO's sole (m): length (x) and width (y) of the collision box
SOLE_LENGTH = 0.16
SOLE_WIDTH = 0.088
SOLE_THICKNESS = 0.01
GRAVITY = 9.81

#: Reflected rotor inertia (kg·m²) per joint family: rotor inertia of NAO's Maxon motors
#: (RE-max 24 ≈ 1.1e-7 kg·m², RE-max 17 ≈ 3e-8 kg·m²) times the gear ratio squared
#: (201.3 / 130.85 on the legs, ~150–173 on head and arms; Aldebaran's motor table).
ARMATURE: Mapping[str, float] = {
    "HipYawPitch": 4.4e-3, "HipRoll": 4.4e-3, "AnkleRoll": 4.4e-3,
    "HipPitch": 1.9e-3, "KneePitch": 1.9e-3, "AnklePitch": 1.9e-3,
    "HeadYaw": 7e-4, "HeadPitch": 9e-4,
    "ShoulderPitch": 7e-4, "ShoulderRoll": 9e-4, "ElbowYaw": 7e-4, "ElbowRoll": 9e-4,
    "WristYaw": 1e-4, "Hand": 1e-4,
}

LEFT_SOLE_GEOM, RIGHT_SOLE_GEOM = "l_sole", "r_sole"
FLOOR_GEOM = "floor"
ROOT_BODY = "torso"
#: the one motor of both hip yaw-pitch joints, and its follower
HIP_YAW_PITCH_MOTOR, HIP_YAW_PITCH_FOLLOWER = "LHipYawPitch", "RHipYawPitch"


@dataclass(frozen=True)
class MujocoSettings:
    """Physical parameters of the MuJoCo model (SI units)."""

    timestep: float = 0.001  #: s (≤ 0.002)
    kp: float = 400.0  #: N·m/rad, position servo stiffness
    kv: float = 4.0  #: N·m·s/rad, servo damping (kv/kp is the servo's own lag)
    torque_scale: float = 1.0  #: × the URDF effort limits
    friction: float = 1.0  #: sliding friction coefficient sole–floor
    armature_scale: float = 1.0  #: × ``ARMATURE``

    def validate(self) -> None:
        from ..exceptions import InvalidInputError

        for name in ("timestep", "kp", "kv", "torque_scale", "friction", "armature_scale"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise InvalidInputError(name, f"must be a finite number >= 0, got {value!r}")
        if not 0.0 < self.timestep <= 0.002:
            raise InvalidInputError("timestep", f"must be in (0, 0.002] s, got {self.timestep!r}")
        if self.kp <= 0 or self.torque_scale <= 0:
            raise InvalidInputError("kp" if self.kp <= 0 else "torque_scale", "must be > 0")


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_num(c) for c in v)


def balanced_inertia(inertia: tuple[float, ...]) -> np.ndarray:
    """``inertia`` (ixx … izz) as a 3×3 matrix MuJoCo accepts: positive definite and with
    principal moments obeying the triangle inequality (raised minimally where they do not)."""
    matrix = inertia_matrix(inertia)
    values, vectors = np.linalg.eigh(matrix)
    values = np.maximum(values, 1e-12)
    excess = values[2] - values[0] - values[1]
    if excess > 0:  # raise the two smaller moments by half the excess each (plus a hair)
        values[:2] += excess * (0.5 + 1e-9)
        return (vectors * values) @ vectors.T
    return matrix


def _inertial(mass: float, com, inertia: tuple[float, ...]) -> str:
    m = balanced_inertia(inertia)
    full = (m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])  # MuJoCo's order
    return f'<inertial pos="{_vec(com)}" mass="{_num(mass)}" fullinertia="{_vec(full)}"/>'


def _suffix(name: str) -> str:
    """``LHipRoll`` → ``HipRoll``, ``RHand`` → ``Hand``, ``HeadYaw`` → ``HeadYaw``."""
    return name[1:] if name[0] in "LR" and name[1].isupper() else name


def sole_box(model: NaoModel, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Centre (ankle frame, m) and half sizes of the ``side`` ("L"/"R") sole box."""
    outline = model.sole_outline(side)
    centre_xy = 0.5 * (outline.min(axis=0) + outline.max(axis=0))
    sole_z = model.frames[f"{side.lower()}_sole"][1][2]
    centre = np.array([centre_xy[0], centre_xy[1], sole_z + SOLE_THICKNESS / 2])
    return centre, np.array([SOLE_LENGTH / 2, SOLE_WIDTH / 2, SOLE_THICKNESS / 2])


def sole_corners(model: NaoModel, side: str) -> np.ndarray:
    """The sole's bottom rectangle (4×3, m) in the ankle frame, counter-clockwise from the
    front left corner."""
    centre, half = sole_box(model, side)
    z = centre[2] - half[2]
    return np.array([[centre[0] + sx * half[0], centre[1] + sy * half[1], z]
                     for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))])


#: fall-detection geoms per body (not soles): (type, attributes) in the body's frame
_BUMPERS: Mapping[str, tuple[str, str]] = {
    "": ("box", 'pos="-0.01 0 0.04" size="0.045 0.075 0.07"'),
    "HeadPitch": ("sphere", 'pos="0 0 0.055" size="0.06"'),
    "LHipPitch": ("capsule", 'fromto="0 0 -0.02 0 0 -0.085" size="0.03"'),
    "RHipPitch": ("capsule", 'fromto="0 0 -0.02 0 0 -0.085" size="0.03"'),
    "LKneePitch": ("capsule", 'fromto="0 0 -0.01 0 0 -0.075" size="0.025"'),
    "RKneePitch": ("capsule", 'fromto="0 0 -0.01 0 0 -0.075" size="0.025"'),
    "LShoulderRoll": ("capsule", 'fromto="0.015 0 0 0.09 0 0" size="0.025"'),
    "RShoulderRoll": ("capsule", 'fromto="0.015 0 0 0.09 0 0" size="0.025"'),
    "LElbowRoll": ("capsule", 'fromto="0.01 0 0 0.05 0 0" size="0.022"'),
    "RElbowRoll": ("capsule", 'fromto="0.01 0 0 0.05 0 0" size="0.022"'),
    "LWristYaw": ("sphere", 'pos="0.04 0 0" size="0.025"'),
    "RWristYaw": ("sphere", 'pos="0.04 0 0" size="0.025"'),
}


def mjcf_xml(model: NaoModel, settings: MujocoSettings | None = None) -> str:
    """The MJCF text of ``model`` (bodies named after their joints, the root ``torso``)."""
    s = settings or MujocoSettings()
    s.validate()
    children: dict[str, list[str]] = {}
    for joint in model.joints.values():
        children.setdefault(joint.parent, []).append(joint.name)
    contact = 'contype="1" conaffinity="0" condim="3"'
    out = [f'<mujoco model="nao_{model.version}">',
           '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
           f'  <option timestep="{_num(s.timestep)}" gravity="0 0 {_num(-GRAVITY)}" '
           f'integrator="implicitfast" cone="elliptic"/>',
           '  <default><geom rgba="0.8 0.8 0.8 1" density="0"/></default>',
           '  <worldbody>',
           f'    <geom name="{FLOOR_GEOM}" type="plane" size="0 0 1" contype="0" conaffinity="1" '
           f'condim="3" friction="{_num(s.friction)} 0.005 0.0001"/>',
           f'    <body name="{ROOT_BODY}" pos="0 0 0.4">',
           '      <freejoint name="root"/>',
           '      ' + _inertial(model.torso_mass, model.torso_com, model.torso_inertia)]

    def bumper(body: str, indent: str) -> None:
        if body in _BUMPERS:
            kind, attrs = _BUMPERS[body]
            out.append(f'{indent}<geom name="bump_{body or ROOT_BODY}" type="{kind}" {attrs} {contact}/>')

    bumper("", "      ")

    def add(name: str, depth: int) -> None:
        joint = model.joints[name]
        ind = "  " * depth
        armature = ARMATURE[_suffix(name)] * s.armature_scale
        out.append(f'{ind}<body name="{name}" pos="{_vec(joint.origin)}">')
        out.append(f'{ind}  <joint name="{name}" type="hinge" axis="{_vec(joint.axis)}" '
                   f'range="{_num(joint.lower)} {_num(joint.upper)}" armature="{_num(armature)}"/>')
        out.append(f'{ind}  ' + _inertial(joint.mass, joint.com, joint.inertia))
        bumper(name, ind + "  ")
        if name in ("LAnkleRoll", "RAnkleRoll"):
            side = name[0]
            centre, half = sole_box(model, side)
            geom = LEFT_SOLE_GEOM if side == "L" else RIGHT_SOLE_GEOM
            out.append(f'{ind}  <geom name="{geom}" type="box" pos="{_vec(centre)}" '
                       f'size="{_vec(half)}" {contact} rgba="0.3 0.3 0.8 1"/>')
        for child in children.get(name, ()):
            add(child, depth + 1)
        out.append(f'{ind}</body>')

    for child in children.get("", ()):
        add(child, 3)
    out += ['    </body>', '  </worldbody>',
            '  <equality>',
            f'    <joint name="hip_yaw_pitch_coupling" joint1="{HIP_YAW_PITCH_FOLLOWER}" '
            f'joint2="{HIP_YAW_PITCH_MOTOR}" polycoef="0 1 0 0 0" '
            f'solref="{_num(2 * s.timestep)} 1"/>',
            '  </equality>',
            '  <actuator>']
    for name in actuator_joint_names(model):
        joint = model.joints[name]
        effort = joint.effort * s.torque_scale
        out.append(f'    <position name="{name}" joint="{name}" kp="{_num(s.kp)}" kv="{_num(s.kv)}" '
                   f'forcerange="{_num(-effort)} {_num(effort)}"/>')
    out += ['  </actuator>', '</mujoco>', '']
    return "\n".join(out)


def actuator_joint_names(model: NaoModel) -> tuple[str, ...]:
    """The 25 motors (joint names): all joints but ``RHipYawPitch``, in the model's order."""
    return tuple(n for n in model.joints if n != HIP_YAW_PITCH_FOLLOWER)


def compile_model(model: NaoModel, settings: MujocoSettings | None = None):
    """``mujoco.MjModel`` of :func:`mjcf_xml` (imports ``mujoco``)."""
    import mujoco

    return mujoco.MjModel.from_xml_string(mjcf_xml(model, settings))
