"""The MuJoCo model of NAO (sim/mujoco_model.py) against the package's own model and FK.

Skips without ``mujoco`` (``pip install 'mujoco>=4.0,<5'``).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from nao_com_ik_ros.exceptions import InvalidInputError
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, com_in_torso
from nao_com_ik_ros.model import ALL_JOINT_NAMES, MODEL_VERSIONS, inertia_matrix, load_model
from nao_com_ik_ros.sim.mujoco_model import (SOLE_LENGTH, SOLE_WIDTH, MujocoSettings,
                                             actuator_joint_names, balanced_inertia, mjcf_xml,
                                             sole_box, sole_corners)

mujoco = pytest.importorskip("mujoco")


def _compiled(version: str, **settings):
    model = load_model(version)
    m = mujoco.MjModel.from_xml_string(mjcf_xml(model, MujocoSettings(**settings)))
    return model, m, mujoco.MjData(m)


def _id(m, kind, name):
    i = mujoco.mj_name2id(m, kind, name)
    assert i >= 0, name
    return i


def _random_posture(model, rng):
    q = {n: float(rng.uniform(j.lower, j.upper)) for n, j in model.joints.items()}
    q["RHipYawPitch"] = q["LHipYawPitch"]
    return q


def _random_rotation(rng):
    quat = rng.normal(size=4)
    return quat / np.linalg.norm(quat)


@pytest.mark.parametrize("version", MODEL_VERSIONS)
def test_total_mass_and_com_equal_the_package_fk(version):
    """Total mass and whole-body COM at random postures (torso anywhere, any orientation)
    equal the package's FK/COM to 1e-9."""
    model, m, d = _compiled(version)
    assert mujoco.mj_getTotalmass(m) == pytest.approx(model.total_mass, abs=1e-9)
    torso = _id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    joint_adr = {n: m.jnt_qposadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in ALL_JOINT_NAMES}
    rng = np.random.default_rng(100 + MODEL_VERSIONS.index(version))
    for _ in range(25):
        q = _random_posture(model, rng)
        d.qpos[:3] = rng.uniform(-1.0, 1.0, 3)
        d.qpos[3:7] = _random_rotation(rng)
        for name, value in q.items():
            d.qpos[joint_adr[name]] = value
        mujoco.mj_forward(m, d)
        rot, pos = d.xmat[torso].reshape(3, 3), d.xpos[torso]
        com_torso = rot.T @ (d.subtree_com[torso] - pos)
        np.testing.assert_allclose(com_torso, com_in_torso(model, q), rtol=0, atol=1e-9)
        # every body frame where the package's FK puts it
        poses = body_poses(model, q)
        for name in ALL_JOINT_NAMES:
            b = _id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            r_fk, p_fk = poses[name]
            np.testing.assert_allclose(rot.T @ (d.xpos[b] - pos), p_fk, rtol=0, atol=1e-9, err_msg=name)
            np.testing.assert_allclose(rot.T @ d.xmat[b].reshape(3, 3), r_fk, rtol=0, atol=1e-9,
                                       err_msg=name)


@pytest.mark.parametrize("version", MODEL_VERSIONS)
def test_bodies_carry_the_model_inertias(version):
    model, m, _ = _compiled(version)
    for name, joint in model.joints.items():
        b = _id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        assert m.body_mass[b] == pytest.approx(joint.mass, rel=1e-12)
        np.testing.assert_allclose(m.body_ipos[b], joint.com, rtol=0, atol=1e-12)
        # MuJoCo stores principal moments and the principal frame: rebuild the tensor
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.body_iquat[b])
        rot = rot.reshape(3, 3)
        tensor = rot @ np.diag(m.body_inertia[b]) @ rot.T
        expected = balanced_inertia(joint.inertia)
        np.testing.assert_allclose(tensor, expected, rtol=1e-6, atol=1e-12, err_msg=name)
        if not (version == "v33" and name in ("LHipRoll", "RHipRoll")):
            np.testing.assert_array_equal(expected, inertia_matrix(joint.inertia))


def test_balanced_inertia_fixes_only_unphysical_tensors():
    good = (2e-4, 1e-6, -2e-6, 3e-4, 0.0, 4e-4)
    np.testing.assert_array_equal(balanced_inertia(good), inertia_matrix(good))
    bad = (2.4849e-05, -5.97198e-07, 5.28803e-06, 6.16256e-05, -1.85886e-07, 0.000255291)  # V3.3 hip roll
    fixed = np.linalg.eigvalsh(balanced_inertia(bad))
    assert fixed[0] + fixed[1] >= fixed[2]
    assert np.abs(balanced_inertia(bad) - inertia_matrix(bad)).max() < 1e-4


@pytest.mark.parametrize("version", MODEL_VERSIONS)
def test_joints_actuators_and_limits(version):
    model, m, _ = _compiled(version)
    assert m.opt.timestep <= 0.002
    assert m.opt.gravity[2] == pytest.approx(-9.81)
    assert m.njnt == 27 and m.nu == 25  # free joint + 26 hinges; 25 motors
    motors = actuator_joint_names(model)
    assert "RHipYawPitch" not in motors and "LHipYawPitch" in motors and len(motors) == 25
    for name in ALL_JOINT_NAMES:
        j = _id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        joint = model.joints[name]
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(m.jnt_range[j], (joint.lower, joint.upper), rtol=0, atol=0)
        np.testing.assert_allclose(m.jnt_axis[j], joint.axis, rtol=0, atol=1e-15)
        assert m.dof_armature[m.jnt_dofadr[j]] > 0
    for name in motors:
        a = _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        assert m.actuator_trnid[a][0] == _id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        effort = model.joints[name].effort
        np.testing.assert_allclose(m.actuator_forcerange[a], (-effort, effort))
        assert m.actuator_forcelimited[a]
    # HipYawPitch: one motor, the right joint follows the left one
    assert m.neq == 1 and m.eq_type[0] == mujoco.mjtEq.mjEQ_JOINT
    assert m.eq_obj1id[0] == _id(m, mujoco.mjtObj.mjOBJ_JOINT, "RHipYawPitch")
    assert m.eq_obj2id[0] == _id(m, mujoco.mjtObj.mjOBJ_JOINT, "LHipYawPitch")


def test_soles_and_collisions():
    model, m, d = _compiled("v50")
    floor = _id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert m.geom_friction[floor][0] == pytest.approx(1.0)
    for side, geom_name in (("L", "l_sole"), ("R", "r_sole")):
        g = _id(m, mujoco.mjtObj.mjOBJ_GEOM, geom_name)
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        np.testing.assert_allclose(2 * m.geom_size[g][:2], (SOLE_LENGTH, SOLE_WIDTH))
        assert m.geom_bodyid[g] == _id(m, mujoco.mjtObj.mjOBJ_BODY, side + "AnkleRoll")
        centre, half = sole_box(model, side)
        # the bottom face is the URDF's sole plane, 0.04511 m below the ankle joint
        assert centre[2] - half[2] == pytest.approx(model.frames[side.lower() + "_sole"][1][2], abs=1e-15)
        assert centre[2] - half[2] == pytest.approx(-0.04511, abs=1e-12)
        corners = sole_corners(model, side)
        # the four FSRs lie on the sole, inside it
        for fsr in model.sole_outline(side):
            assert corners[:, 0].min() < fsr[0] < corners[:, 0].max()
            assert corners[:, 1].min() < fsr[1] < corners[:, 1].max()
    # the robot collides with the floor only, never with itself
    robot = [g for g in range(m.ngeom) if g != floor]
    assert all(m.geom_contype[g] & m.geom_conaffinity[floor] for g in robot)
    assert not any(m.geom_contype[a] & m.geom_conaffinity[b] for a in robot for b in robot)
    assert all(m.geom_contype[floor] == 0 for _ in robot)


def test_mjcf_needs_no_files_and_settings_are_checked():
    text = mjcf_xml(load_model("v40"))
    root = ET.fromstring(text)
    assert root.tag == "mujoco"
    assert "file=" not in text and "mesh" not in text
    assert root.find("option").get("timestep") == "0.001"
    for bad in (dict(timestep=0.005), dict(timestep=0.0), dict(kp=-1.0), dict(friction=math.nan),
                dict(torque_scale=0.0)):
        with pytest.raises(InvalidInputError):
            mjcf_xml(load_model("v40"), MujocoSettings(**bad))
