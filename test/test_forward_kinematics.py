"""Forward kinematics and whole-body COM against an independent implementation (pinocchio),
on a URDF written from the package's own model data; and the rotation helpers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers_solver import effective_upper_body, random_reachable_targets
from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.kinematics import rotations
from nao_com_ik_ros.kinematics.forward_kinematics import (body_poses, chain_pose, com_in_support, com_in_torso,
                                                          frame_pose, support_frame)
from nao_com_ik_ros.model import ALL_JOINT_NAMES, load_model
from nao_com_ik_ros.model.urdf_export import link_name, urdf_from_model

VERSIONS = ("v33", "v40", "v50")


# --------------------------------------------------------------------------- pinocchio

@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip("pinocchio")


class PinModel:
    """The package's model data as a pinocchio model with a free-flyer root (so the torso's
    own mass counts)."""

    def __init__(self, pin, version: str):
        self.pin = pin
        self.nao = load_model(version)
        self.model = pin.buildModelFromXML(urdf_from_model(self.nao), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        self.idx_q = {n: self.model.joints[self.model.getJointId(n)].idx_q for n in ALL_JOINT_NAMES}

    def q(self, joints, rotation=np.eye(3), position=np.zeros(3)) -> np.ndarray:
        q = self.pin.neutral(self.model)
        q[:3] = position
        q[3:7] = self.pin.Quaternion(np.asarray(rotation)).coeffs()  # x, y, z, w
        for name, value in joints.items():
            q[self.idx_q[name]] = value
        return q

    def forward(self, q) -> None:
        self.pin.forwardKinematics(self.model, self.data, q)
        self.pin.updateFramePlacements(self.model, self.data)

    def body(self, name):
        m = self.data.oMi[self.model.getJointId(name)]
        return np.array(m.rotation), np.array(m.translation)

    def frame(self, name):
        m = self.data.oMf[self.model.getFrameId(name)]
        return np.array(m.rotation), np.array(m.translation)

    def com(self, q) -> np.ndarray:
        return np.array(self.pin.centerOfMass(self.model, self.data, q))


def random_joints(model, rng) -> dict[str, float]:
    return {n: float(rng.uniform(j.lower, j.upper)) for n, j in model.joints.items()}


@pytest.mark.parametrize("version", VERSIONS)
def test_pinocchio_sees_the_whole_mass(pin, version):
    pm = PinModel(pin, version)
    assert pm.model.nq == 7 + 26
    assert pin.computeTotalMass(pm.model) == pytest.approx(pm.nao.total_mass, rel=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_body_poses_and_com_match_pinocchio(pin, version):
    """All 26 joints random within their limits, free-flyer at identity: every body's pose, the
    sole frames and the whole-body COM agree to 1e-12."""
    pm = PinModel(pin, version)
    rng = np.random.default_rng(100 + VERSIONS.index(version))
    for _ in range(150):
        joints = random_joints(pm.nao, rng)
        q = pm.q(joints)
        pm.forward(q)
        poses = body_poses(pm.nao, joints)
        for name in ALL_JOINT_NAMES:
            rot, pos = pm.body(name)
            np.testing.assert_allclose(poses[name][1], pos, rtol=0, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(poses[name][0], rot, rtol=0, atol=1e-12, err_msg=name)
        for frame in pm.nao.frames:
            rot, pos = frame_pose(pm.nao, poses, frame)
            prot, ppos = pm.frame(frame)
            np.testing.assert_allclose(pos, ppos, rtol=0, atol=1e-12, err_msg=frame)
            np.testing.assert_allclose(rot, prot, rtol=0, atol=1e-12, err_msg=frame)
        np.testing.assert_allclose(com_in_torso(pm.nao, joints), pm.com(q), rtol=0, atol=1e-12)


def test_missing_joints_are_at_zero(pin):
    pm = PinModel(pin, "v50")
    q = pm.q({"LKneePitch": 0.7})
    pm.forward(q)
    np.testing.assert_allclose(com_in_torso(pm.nao, {"LKneePitch": 0.7}), pm.com(q), atol=1e-12)
    np.testing.assert_allclose(body_poses(pm.nao, {"LKneePitch": 0.7})["LAnkleRoll"][1],
                               pm.body("LAnkleRoll")[1], atol=1e-12)
    assert body_poses(pm.nao, {})[""][1].tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("version", VERSIONS)
def test_solver_com_and_com_in_support_match_pinocchio_in_w(pin, version):
    """Postures from the solver, placed in W by pinocchio's free-flyer (torso at the result's
    position and orientation): ankles where W puts them and the COM equal to the solver's
    ``com`` and to ``com_in_support``, which recovers W from the posture alone."""
    pm = PinModel(pin, version)
    solver = ComIkSolver(version)
    upper = effective_upper_body(pm.nao)  # head and arms as the solver counts them by default
    for target in random_reachable_targets(20, seed=5 + VERSIONS.index(version), model=version):
        r = solver.solve(target.com, target.torso_rpy, target.ankle_distance)
        rot = rotations.rpy_to_matrix(*target.torso_rpy)
        joints = dict(upper, **r.joint_positions)
        q = pm.q(joints, rot, r.torso_position)
        pm.forward(q)
        np.testing.assert_allclose(pm.body("LAnkleRoll")[1], [0.0, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(pm.body("RAnkleRoll")[1], [0.0, -target.ankle_distance, 0.0], atol=1e-12)
        for side in ("LAnkleRoll", "RAnkleRoll"):
            np.testing.assert_allclose(pm.body(side)[0][:, 2], [0.0, 0.0, 1.0], atol=1e-12)
        com_w = pm.com(q)
        np.testing.assert_allclose(r.com, com_w, rtol=0, atol=1e-12)
        np.testing.assert_allclose(com_in_support(pm.nao, joints), com_w, rtol=0, atol=1e-12)
        # the reachable target was built from the legs-only posture (arms at 0)
        np.testing.assert_allclose(com_in_support(pm.nao, target.joints),
                                   pm.com(pm.q(dict(target.joints), rot, target.torso_position)),
                                   rtol=0, atol=1e-12)


def test_support_frame_recovers_w():
    """support_frame gives W's axes and origin in the torso frame: R_TW = Rᵀ, origin = the
    left ankle, for a posture placed in W with a known torso pose."""
    model = load_model("v50")
    target = random_reachable_targets(1, seed=11)[0]
    rot = rotations.rpy_to_matrix(*target.torso_rpy)
    rot_tw, origin = support_frame(model, target.joints)
    np.testing.assert_allclose(rot_tw, rot.T, atol=1e-12)
    np.testing.assert_allclose(origin, -rot.T @ target.torso_position, atol=1e-12)
    com_w = target.torso_position + rot @ com_in_torso(model, target.joints)
    np.testing.assert_allclose(com_in_support(model, target.joints), com_w, atol=1e-12)


def test_urdf_writer_names_every_body():
    model = load_model("v40")
    text = urdf_from_model(model)
    for name in ALL_JOINT_NAMES:
        assert f'<joint name="{name}" type="revolute">' in text
        assert f'<link name="{link_name(name)}">' in text
    assert text.count("<mass ") == 27


# --------------------------------------------------------------------------- rotations

def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_axis_angle_matrix_is_rodrigues(pin):
    rng = np.random.default_rng(3)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = float(rng.uniform(-4, 4))
        r = rotations.axis_angle_matrix(axis, angle)
        np.testing.assert_allclose(r, pin.exp3(axis * angle), atol=1e-14)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(r @ axis, axis, atol=1e-14)
    np.testing.assert_allclose(rotations.axis_angle_matrix((1, 0, 0), 0.3), _rx(0.3), atol=1e-15)
    np.testing.assert_allclose(rotations.axis_angle_matrix((0, 1, 0), 0.3), _ry(0.3), atol=1e-15)
    np.testing.assert_allclose(rotations.axis_angle_matrix((0, 0, 1), 0.3), _rz(0.3), atol=1e-15)


def test_rpy_convention_and_round_trips():
    rng = np.random.default_rng(4)
    for _ in range(100):
        roll, yaw = rng.uniform(-math.pi, math.pi, 2)
        pitch = rng.uniform(-1.5, 1.5)
        r = rotations.rpy_to_matrix(roll, pitch, yaw)
        np.testing.assert_allclose(r, _rz(yaw) @ _ry(pitch) @ _rx(roll), atol=1e-15)
        np.testing.assert_allclose(rotations.matrix_to_rpy(r), (roll, pitch, yaw), atol=1e-12)
        quat = rotations.rpy_to_quaternion(roll, pitch, yaw)
        assert np.linalg.norm(quat) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(rotations.quaternion_to_matrix(*quat), r, atol=1e-14)
        np.testing.assert_allclose(rotations.quaternion_to_rpy(*quat), (roll, pitch, yaw), atol=1e-12)


def test_matrix_to_quaternion_at_every_angle():
    """Random rotations, half turns (trace −1) and pitch ±90° (gimbal lock for roll/pitch/yaw)."""
    rng = np.random.default_rng(5)
    quaternions = [q / np.linalg.norm(q) for q in rng.normal(size=(300, 4))]
    matrices = [rotations.quaternion_to_matrix(*q) for q in quaternions]
    matrices += [np.diag(d) for d in ((1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0))]
    matrices += [rotations.rpy_to_matrix(0.4, p, -2.0) for p in (math.pi / 2, -math.pi / 2)]
    for r in matrices:
        q = rotations.matrix_to_quaternion(r)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15) and q[3] >= 0.0
        np.testing.assert_allclose(rotations.quaternion_to_matrix(*q), r, atol=1e-14)
    for q in quaternions[:50]:  # the same quaternion back, up to sign
        sign = 1.0 if q[3] >= 0 else -1.0
        np.testing.assert_allclose(rotations.matrix_to_quaternion(rotations.quaternion_to_matrix(*q)),
                                   sign * q, atol=1e-14)


def test_chain_pose_is_body_poses_of_one_body():
    model = load_model("v50")
    rng = np.random.default_rng(6)
    for _ in range(20):
        q = {n: float(rng.uniform(j.lower, j.upper)) for n, j in model.joints.items()}
        poses = body_poses(model, q)
        for body in ("LAnkleRoll", "RAnkleRoll", "LHand", "HeadPitch", ""):
            rot, pos = chain_pose(model, q, body)
            assert np.array_equal(rot, poses[body][0]) and np.array_equal(pos, poses[body][1]), body
