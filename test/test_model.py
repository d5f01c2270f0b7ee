"""The package's NAO model data against the reference URDFs.

The URDFs are parsed here with a small forward kinematics of their own (every link, fixed
and finger joints included), independent of tools/generate_model_data.py. Tests that need
``shared/`` beside the clone skip cleanly without it.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pytest

from helpers_solver import reference_urdf
from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, com_in_torso, frame_pose
from nao_com_ik_ros.kinematics.rotations import axis_angle_matrix
from nao_com_ik_ros.model import (ALL_JOINT_NAMES, LEG_JOINT_NAMES, MODEL_VERSIONS,
                                  UPPER_BODY_JOINT_NAMES, load_model)

VERSIONS = ("v33", "v40", "v50")
#: Issue 2, §2: total mass (kg) and zero-pose whole-body COM in the torso frame (mm).
EXPECTED_MASS = {"v33": 5.00596, "v40": 5.1954, "v50": 5.3054}
EXPECTED_COM_MM = {"v33": (20.20, 0.0, -43.14), "v40": (21.58, 0.0, -34.78), "v50": (21.18, 0.0, -35.55)}


# --------------------------------------------------------------------------- a URDF of its own

def _vec(text, default="0 0 0") -> np.ndarray:
    return np.array([float(v) for v in (text if text is not None else default).split()])


def _rpy(r, p, y) -> np.ndarray:
    rx = axis_angle_matrix((1.0, 0.0, 0.0), r)
    ry = axis_angle_matrix((0.0, 1.0, 0.0), p)
    rz = axis_angle_matrix((0.0, 0.0, 1.0), y)
    return rz @ ry @ rx


@dataclass
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    rot: np.ndarray
    xyz: np.ndarray
    axis: np.ndarray
    limit: dict
    mimic: tuple | None


@dataclass
class Urdf:
    links: dict  # name -> (mass, com xyz) or None
    joints: dict  # name -> UrdfJoint
    children: dict  # link -> [UrdfJoint]
    root: str

    @property
    def total_mass(self) -> float:
        return sum(m for m, _ in filter(None, self.links.values()))

    def poses(self, q: dict) -> dict:
        """Pose (R, p) of every link in the root frame; revolute/continuous joints at ``q``
        (0 when missing), mimic joints following their master."""
        out = {self.root: (np.eye(3), np.zeros(3))}
        stack = [self.root]
        while stack:
            link = stack.pop()
            rot, pos = out[link]
            for j in self.children.get(link, ()):
                r = rot @ j.rot
                if j.type in ("revolute", "continuous"):
                    if j.mimic is not None:
                        master, mult, off = j.mimic
                        angle = mult * q.get(master, 0.0) + off
                    else:
                        angle = q.get(j.name, 0.0)
                    r = r @ axis_angle_matrix(j.axis / np.linalg.norm(j.axis), angle)
                out[j.child] = (r, pos + rot @ j.xyz)
                stack.append(j.child)
        return out

    def poses_in(self, frame: str, q: dict) -> dict:
        poses = self.poses(q)
        rt, pt = poses[frame]
        return {k: (rt.T @ r, rt.T @ (p - pt)) for k, (r, p) in poses.items()}

    def com_in(self, frame: str, q: dict) -> np.ndarray:
        poses = self.poses_in(frame, q)
        moment = np.zeros(3)
        for name, inertial in self.links.items():
            if inertial is not None:
                m, c = inertial
                r, p = poses[name]
                moment += m * (p + r @ c)
        return moment / self.total_mass


@lru_cache(maxsize=None)
def parse_urdf(path) -> Urdf:
    root = ET.parse(path).getroot()
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            links[link.get("name")] = None
            continue
        origin = inertial.find("origin")
        links[link.get("name")] = (float(inertial.find("mass").get("value")),
                                   _vec(origin.get("xyz") if origin is not None else None))
    joints, children = {}, {}
    for j in root.findall("joint"):
        origin = j.find("origin")
        axis = j.find("axis")
        lim = j.find("limit")
        mimic = j.find("mimic")
        uj = UrdfJoint(
            name=j.get("name"), type=j.get("type"),
            parent=j.find("parent").get("link"), child=j.find("child").get("link"),
            rot=_rpy(*_vec(origin.get("rpy") if origin is not None else None)),
            xyz=_vec(origin.get("xyz") if origin is not None else None),
            axis=_vec(axis.get("xyz") if axis is not None else None, "1 0 0"),
            limit={k: float(v) for k, v in (lim.attrib if lim is not None else {}).items()},
            mimic=None if mimic is None else (mimic.get("joint"), float(mimic.get("multiplier", 1.0)),
                                              float(mimic.get("offset", 0.0))))
        joints[uj.name] = uj
        children.setdefault(uj.parent, []).append(uj)
    child_links = {j.child for j in joints.values()}
    (root_link,) = [n for n in links if n not in child_links]
    return Urdf(links, joints, children, root_link)


def urdf_of(version: str) -> Urdf:
    return parse_urdf(str(reference_urdf(version)))


def random_configuration(model, rng, hands_closed: bool = True) -> dict:
    q = {n: float(rng.uniform(j.lower, j.upper)) for n, j in model.joints.items()}
    q["RHipYawPitch"] = q["LHipYawPitch"]  # one motor: the URDF's RHipYawPitch mimics the left one
    if hands_closed:  # the finger links are lumped at angle 0, i.e. LHand = RHand = 0
        q["LHand"] = q["RHand"] = 0.0
    return q


# --------------------------------------------------------------------------- package-only facts

def test_joint_name_lists():
    assert len(ALL_JOINT_NAMES) == 26 and len(set(ALL_JOINT_NAMES)) == 26
    assert LEG_JOINT_NAMES == (
        "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll",
        "RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll")
    assert set(UPPER_BODY_JOINT_NAMES) | set(LEG_JOINT_NAMES) == set(ALL_JOINT_NAMES)
    assert not set(UPPER_BODY_JOINT_NAMES) & set(LEG_JOINT_NAMES)
    assert tuple(MODEL_VERSIONS) == VERSIONS


@pytest.mark.parametrize("version", VERSIONS)
def test_model_structure(version):
    model = load_model(version)
    assert model.version == version
    assert tuple(model.joints) == ALL_JOINT_NAMES
    seen = {""}
    for name, joint in model.joints.items():
        assert joint.name == name
        assert joint.parent in seen, f"{name}'s parent {joint.parent!r} is not listed before it"
        seen.add(name)
        assert np.linalg.norm(joint.axis) == pytest.approx(1.0, abs=1e-15)
        assert joint.lower < joint.upper
        assert joint.mass > 0.0
        assert all(math.isfinite(c) for c in joint.origin + joint.com)
    # legs are chains torso → hip yaw-pitch → ... → ankle roll
    for side in "LR":
        chain = [side + s for s in ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch",
                                    "AnklePitch", "AnkleRoll")]
        assert [model.joints[n].parent for n in chain] == [""] + chain[:-1]
    assert model.total_mass == pytest.approx(
        model.torso_mass + sum(j.mass for j in model.joints.values()), rel=1e-15)
    assert model.legs.thigh_length == pytest.approx(0.1)
    assert model.legs.tibia_length == pytest.approx(0.1029)
    assert model.legs.hip_offset_y == pytest.approx(0.05)
    assert model.legs.hip_offset_z == pytest.approx(-0.085)
    lo, hi = model.limits()
    assert lo.shape == hi.shape == (12,) and np.all(lo < hi)
    assert model.sole_outline("L").shape == (4, 2)


@pytest.mark.parametrize("version", VERSIONS)
def test_legs_mirror_each_other(version):
    model = load_model(version)
    for suffix in ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll"):
        left, right = model.joints["L" + suffix], model.joints["R" + suffix]
        assert left.origin == pytest.approx((right.origin[0], -right.origin[1], right.origin[2]), abs=1e-12)
        assert left.mass == pytest.approx(right.mass, rel=1e-12)
        assert left.com == pytest.approx((right.com[0], -right.com[1], right.com[2]), abs=1e-12)
    assert model.frames["l_sole"][1] == pytest.approx(model.frames["r_sole"][1], abs=1e-15)
    # a leg's whole-body COM contribution mirrors: the zero pose COM has y = 0
    assert com_in_torso(model, {})[1] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_total_mass_and_zero_pose_com(version):
    model = load_model(version)
    assert model.total_mass == pytest.approx(EXPECTED_MASS[version], abs=1e-5)
    np.testing.assert_allclose(com_in_torso(model, {}) * 1e3, EXPECTED_COM_MM[version], atol=0.006)


def test_unknown_model_is_rejected():
    for bad in ("v60", "V50", "", "nao"):
        with pytest.raises(InvalidInputError) as info:
            load_model(bad)
        assert info.value.field == "model"
        assert isinstance(info.value, ValueError)


def test_load_model_is_cached():
    assert load_model("v50") is load_model("v50")


# --------------------------------------------------------------------------- against the URDFs

@pytest.mark.parametrize("version", VERSIONS)
def test_mass_and_zero_pose_com_equal_the_urdf(version):
    urdf, model = urdf_of(version), load_model(version)
    assert model.total_mass == pytest.approx(urdf.total_mass, rel=1e-12)
    # the generated data rounds lumped COMs to 1e-9 m
    np.testing.assert_allclose(com_in_torso(model, {}), urdf.com_in("torso", {}), rtol=0, atol=1e-10)


@pytest.mark.parametrize("version", VERSIONS)
def test_joint_limits_axes_and_origins_equal_the_urdf(version):
    urdf, model = urdf_of(version), load_model(version)
    revolute = {n: j for n, j in urdf.joints.items() if j.type == "revolute"}
    assert set(revolute) == set(ALL_JOINT_NAMES)
    zero = urdf.poses_in("torso", {})
    for name, uj in revolute.items():
        joint = model.joints[name]
        assert joint.lower == uj.limit["lower"], name
        assert joint.upper == uj.limit["upper"], name
        assert joint.velocity == uj.limit["velocity"], name
        assert joint.effort == uj.limit["effort"], name
        np.testing.assert_allclose(joint.axis, uj.axis / np.linalg.norm(uj.axis), atol=1e-15)
        # the joint's place in its parent body (fixed links between them composed)
        parent_link = urdf.joints[joint.parent].child if joint.parent else "torso"
        pr, pp = zero[parent_link]
        np.testing.assert_allclose(pr, np.eye(3), atol=1e-12)
        cr, cp = zero[uj.child]
        np.testing.assert_allclose(joint.origin, pr.T @ (cp - pp), rtol=0, atol=1e-12, err_msg=name)
        if urdf.joints.get(joint.parent) is None or uj.parent == parent_link:
            np.testing.assert_allclose(joint.origin, uj.xyz, rtol=0, atol=0, err_msg=name)


@pytest.mark.parametrize("version", VERSIONS)
def test_leg_dimensions_and_frames_equal_the_urdf(version):
    urdf, model = urdf_of(version), load_model(version)
    zero = urdf.poses_in("torso", {})
    poses = body_poses(model, {})
    for frame in model.frames:
        rot, pos = frame_pose(model, poses, frame)
        np.testing.assert_allclose(pos, zero[frame][1], rtol=0, atol=1e-12, err_msg=frame)
    knee = zero[urdf.joints["LKneePitch"].child][1]
    ankle = zero[urdf.joints["LAnkleRoll"].child][1]
    hip = zero[urdf.joints["LHipPitch"].child][1]
    assert model.legs.thigh_length == pytest.approx(np.linalg.norm(knee - hip), abs=1e-12)
    assert model.legs.tibia_length == pytest.approx(np.linalg.norm(ankle - knee), abs=1e-12)
    assert model.legs.foot_height == pytest.approx(ankle[2] - zero["l_sole"][1][2], abs=1e-12)
    assert (model.legs.hip_offset_y, model.legs.hip_offset_z) == pytest.approx(tuple(hip[1:]), abs=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_body_poses_and_com_equal_the_urdf_at_random_configurations(version):
    """All 26 joints random within limits (hands closed: the finger links are lumped at 0)."""
    urdf, model = urdf_of(version), load_model(version)
    rng = np.random.default_rng(20 + VERSIONS.index(version))
    for _ in range(40):
        q = random_configuration(model, rng)
        ref = urdf.poses_in("torso", q)
        poses = body_poses(model, q)
        for name in ALL_JOINT_NAMES:
            r, p = ref[urdf.joints[name].child]
            np.testing.assert_allclose(poses[name][0], r, rtol=0, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(poses[name][1], p, rtol=0, atol=1e-12, err_msg=name)
        for frame in ("l_sole", "r_sole"):
            np.testing.assert_allclose(frame_pose(model, poses, frame)[1], ref[frame][1],
                                       rtol=0, atol=1e-12)
        np.testing.assert_allclose(com_in_torso(model, q), urdf.com_in("torso", q), rtol=0, atol=1e-10)


@pytest.mark.parametrize("version", VERSIONS)
def test_open_hands_move_the_com_by_less_than_a_micrometre(version):
    """The model takes the finger links at angle 0 (lumped into the wrist); in the URDF they
    follow LHand/RHand (mimic). That simplification must stay negligible."""
    urdf, model = urdf_of(version), load_model(version)
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = random_configuration(model, rng, hands_closed=False)
        assert np.linalg.norm(com_in_torso(model, q) - urdf.com_in("torso", q)) < 1e-6


# --------------------------------------------------------------------------- inertia tensors

@lru_cache(maxsize=None)
def _urdf_inertias(path) -> dict:
    """link -> (mass, com, 3×3 inertia about the com in the link frame), read straight from
    the URDF's ``<inertial>`` (its origin's rpy applied)."""
    out = {}
    for link in ET.parse(path).getroot().findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        rot = _rpy(*_vec(origin.get("rpy") if origin is not None else None))
        g = {k: float(inertial.find("inertia").get(k, 0.0))
             for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                           [g["ixz"], g["iyz"], g["izz"]]])
        out[link.get("name")] = (float(inertial.find("mass").get("value")),
                                 _vec(origin.get("xyz") if origin is not None else None),
                                 rot @ tensor @ rot.T)
    return out


def _composite_inertia(parts) -> np.ndarray:
    """Inertia of (mass, com, inertia-about-com) parts about their common COM (all in one frame)."""
    total_mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / total_mass
    total = np.zeros((3, 3))
    for m, c, inertia in parts:
        d = c - com
        total += inertia + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return total


def _urdf_whole_body_inertia(version, q) -> np.ndarray:
    urdf = urdf_of(version)
    poses = urdf.poses_in("torso", q)
    parts = []
    for name, (m, c, inertia) in _urdf_inertias(str(reference_urdf(version))).items():
        r, p = poses[name]
        parts.append((m, p + r @ c, r @ inertia @ r.T))
    return _composite_inertia(parts)


def _model_whole_body_inertia(model, q) -> np.ndarray:
    from nao_com_ik_ros.model import inertia_matrix

    poses = body_poses(model, q)
    parts = [(model.torso_mass, np.asarray(model.torso_com), inertia_matrix(model.torso_inertia))]
    for name, joint in model.joints.items():
        r, p = poses[name]
        parts.append((joint.mass, p + r @ np.asarray(joint.com), r @ inertia_matrix(joint.inertia) @ r.T))
    return _composite_inertia(parts)


@pytest.mark.parametrize("version", VERSIONS)
def test_inertia_tensors_are_physical(version):
    from nao_com_ik_ros.model import inertia_matrix

    model = load_model(version)
    #: the V3.3 URDF's own hip-roll tensors break the triangle inequality (the MuJoCo model
    #: balances them, sim/mujoco_model.py); every other tensor is a physical one
    unbalanced = {"LHipRoll", "RHipRoll"} if version == "v33" else set()
    tensors = [("", model.torso_inertia)] + [(n, j.inertia) for n, j in model.joints.items()]
    for name, t in tensors:
        assert len(t) == 6 and all(math.isfinite(v) for v in t)
        eig = np.linalg.eigvalsh(inertia_matrix(t))
        assert eig[0] > 0.0, name
        balanced = eig[0] + eig[1] >= eig[2] * (1 - 1e-9)  # triangle inequality of principal moments
        assert balanced == (name not in unbalanced), name


@pytest.mark.parametrize("version", VERSIONS)
def test_inertia_tensors_equal_the_urdf(version):
    """The lumped body tensors (rotated fixed/finger links, parallel axes) reproduce the URDF's
    whole-body inertia about the whole-body COM at the zero pose and at random postures;
    a body without lumped links (the knee) carries its URDF tensor unchanged."""
    urdf, model = urdf_of(version), load_model(version)
    inertias = _urdf_inertias(str(reference_urdf(version)))
    knee = inertias[urdf.joints["LKneePitch"].child]
    np.testing.assert_allclose(model.joints["LKneePitch"].inertia,
                               [knee[2][0, 0], knee[2][0, 1], knee[2][0, 2], knee[2][1, 1],
                                knee[2][1, 2], knee[2][2, 2]], rtol=1e-9, atol=1e-15)
    # body by body at the zero pose (every body frame has the torso's axes there): the URDF
    # links each body owns (its revolute joint's child and everything below it on fixed or
    # finger joints), composed independently of the generator
    zero = urdf.poses_in("torso", {})
    owned = {"": ["torso"]}
    for name in ALL_JOINT_NAMES:
        stack, links = [urdf.joints[name].child], []
        while stack:
            link = stack.pop()
            links.append(link)
            stack += [j.child for j in urdf.children.get(link, ()) if j.type != "revolute"]
        owned[name] = links
    owned[""] += [link for link in inertias if link not in sum(owned.values(), [])]
    for body, links in owned.items():
        parts = [(inertias[k][0], zero[k][1] + zero[k][0] @ inertias[k][1],
                  zero[k][0] @ inertias[k][2] @ zero[k][0].T) for k in links if k in inertias]
        expected = _composite_inertia(parts)
        tensor = model.torso_inertia if body == "" else model.joints[body].inertia
        got = np.array([[tensor[0], tensor[1], tensor[2]], [tensor[1], tensor[3], tensor[4]],
                        [tensor[2], tensor[4], tensor[5]]])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(expected).max() + 1e-15,
                                   err_msg=body or "torso")
    # whole body at random postures (lumped COMs are rounded to 1e-9 m: ~1e-9 kg·m² here)
    rng = np.random.default_rng(31 + VERSIONS.index(version))
    for q in [random_configuration(model, rng) for _ in range(20)]:
        expected = _urdf_whole_body_inertia(version, q)
        np.testing.assert_allclose(_model_whole_body_inertia(model, q), expected, rtol=0, atol=2e-8)


@pytest.mark.parametrize("version", VERSIONS)
def test_wrist_inertia_includes_the_rotated_finger_links(version):
    """The wrist body lumps the hand's finger links (joints with rpy origins): its tensor is not
    the bare wrist link's."""
    urdf, model = urdf_of(version), load_model(version)
    bare = _urdf_inertias(str(reference_urdf(version)))[urdf.joints["LWristYaw"].child][2]
    from nao_com_ik_ros.model import inertia_matrix

    assert not np.allclose(inertia_matrix(model.joints["LWristYaw"].inertia), bare, rtol=1e-6, atol=0)
