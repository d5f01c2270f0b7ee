"""The URDF the simulator publishes on /robot_description: it parses, names every joint of
joint_states with the model's limits, moves like the package's FK, and its visual shapes sit
on the bones they draw."""
from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from test_model import parse_urdf
from nao_com_ik_ros.kinematics.forward_kinematics import body_poses, frame_pose
from nao_com_ik_ros.model import ALL_JOINT_NAMES, load_model
from nao_com_ik_ros.model.body_shapes import body_shapes
from nao_com_ik_ros.model.urdf_export import link_name, urdf_from_model
from nao_com_ik_ros.nodes.simulated_nao import SimSettings, SimulatedNao

VERSIONS = ("v33", "v40", "v50")


def postures(model, count: int = 4, seed: int = 7) -> list[dict[str, float]]:
    """The zero posture and random ones inside the limits (HipYawPitch equal, as one motor)."""
    rng = np.random.default_rng(seed)
    out = [{}]
    for _ in range(count - 1):
        q = {n: float(rng.uniform(j.lower, j.upper)) for n, j in model.joints.items()}
        q["RHipYawPitch"] = q["LHipYawPitch"]
        out.append(q)
    return out


@pytest.fixture(scope="module", params=VERSIONS)
def described(request, tmp_path_factory):
    model = load_model(request.param)
    text = urdf_from_model(model)
    path = tmp_path_factory.mktemp("urdf") / f"nao_{request.param}.urdf"
    path.write_text(text, encoding="utf-8")
    return model, text, str(path)


def test_every_movable_joint_of_joint_states_is_in_it_with_the_model_limits(described):
    model, text, _ = described
    root = ET.fromstring(text)
    assert root.tag == "robot" and root.get("name") == f"nao_{model.version}"
    movable = {j.get("name"): j for j in root.findall("joint") if j.get("type") != "fixed"}
    names = SimulatedNao(SimSettings(model=model.version)).joint_names()
    assert set(names) == set(ALL_JOINT_NAMES) == set(movable)
    links = {link.get("name") for link in root.findall("link")}
    for name in names:
        joint, limit = movable[name], movable[name].find("limit")
        assert joint.get("type") == "revolute"
        assert joint.find("child").get("link") == link_name(name) and link_name(name) in links
        assert float(limit.get("lower")) == model.joints[name].lower
        assert float(limit.get("upper")) == model.joints[name].upper
        assert float(limit.get("velocity")) == model.joints[name].velocity


def test_its_forward_kinematics_equals_the_packages(described):
    model, _, path = described
    urdf = parse_urdf(path)
    for q in postures(model):
        ours = body_poses(model, q)
        theirs = urdf.poses(q)
        for name in ALL_JOINT_NAMES:
            rot, pos = theirs[link_name(name)]
            np.testing.assert_allclose(rot, ours[name][0], atol=1e-12)
            np.testing.assert_allclose(pos, ours[name][1], atol=1e-12)
        np.testing.assert_allclose(theirs["l_sole"][1], frame_pose(model, ours, "l_sole")[1], atol=1e-12)


def test_a_urdf_parser_builds_it_and_agrees(described):
    pin = pytest.importorskip("pinocchio")
    model, text, _ = described
    robot = pin.buildModelFromXML(text)
    data = robot.createData()
    assert robot.nq == len(ALL_JOINT_NAMES)
    for name in ALL_JOINT_NAMES:
        jid = robot.getJointId(name)
        i = robot.joints[jid].idx_q
        assert robot.lowerPositionLimit[i] == pytest.approx(model.joints[name].lower, abs=1e-12)
        assert robot.upperPositionLimit[i] == pytest.approx(model.joints[name].upper, abs=1e-12)
    for q in postures(model, seed=11):
        vector = pin.neutral(robot)
        for name, value in q.items():
            vector[robot.joints[robot.getJointId(name)].idx_q] = value
        pin.forwardKinematics(robot, data, vector)
        ours = body_poses(model, q)
        for name in ALL_JOINT_NAMES:
            placement = data.oMi[robot.getJointId(name)]
            np.testing.assert_allclose(placement.rotation, ours[name][0], atol=1e-12)
            np.testing.assert_allclose(placement.translation, ours[name][1], atol=1e-12)


def test_every_bone_cylinder_runs_from_its_joint_to_the_next(described):
    """Placed by a URDF parser (pinocchio's geometry model) at a random posture, each cylinder
    starts at its body's joint origin and ends at another joint origin."""
    pin = pytest.importorskip("pinocchio")
    model, text, _ = described
    robot = pin.buildModelFromXML(text)
    geometry = pin.buildGeomFromUrdfString(robot, text, pin.GeometryType.VISUAL)
    q = postures(model, seed=3)[-1]
    vector = pin.neutral(robot)
    for name, value in q.items():
        vector[robot.joints[robot.getJointId(name)].idx_q] = value
    data, geometry_data = robot.createData(), geometry.createData()
    pin.forwardKinematics(robot, data, vector)
    pin.updateGeometryPlacements(robot, data, geometry, geometry_data)
    origins = {name: pose[1] for name, pose in body_poses(model, q).items()}
    shapes, per_link = {}, {}
    for shape in body_shapes(model):  # pinocchio names a link's visuals <link>_<index>
        link = link_name(shape.body)
        shapes[f"{link}_{per_link.get(link, 0)}"] = shape
        per_link[link] = per_link.get(link, 0) + 1
    assert sorted(obj.name for obj in geometry.geometryObjects) == sorted(shapes)
    bones = 0
    for name, shape in shapes.items():
        if shape.kind != "cylinder" or shape.body == "HeadYaw":  # the neck is a disc at its joint
            continue
        placement = geometry_data.oMg[geometry.getGeometryId(name)]
        half = placement.rotation[:, 2] * shape.size[1] / 2.0
        start, end = placement.translation - half, placement.translation + half
        np.testing.assert_allclose(start, origins[shape.body], atol=1e-9)
        assert min(np.linalg.norm(end - p) for n, p in origins.items() if n != shape.body) < 1e-9
        bones += 1
    assert bones == 10  # thighs, tibias, upper arms, forearms, hands


def test_it_looks_like_nao(described):
    """Standing straight, the figure is NAO's 0.57 m tall and its feet are its soles."""
    model, text, _ = described
    root = ET.fromstring(text)
    poses = body_poses(model, {})
    tops, bottoms = [], []
    for shape in body_shapes(model):
        centre = poses[shape.body][1] + np.asarray(shape.xyz)
        half = shape.size[0] if shape.kind == "sphere" else (
            shape.size[2] / 2.0 if shape.kind == "box" else 0.0)
        tops.append(centre[2] + half)
        bottoms.append(centre[2] - half)
    assert 0.55 < max(tops) - min(bottoms) < 0.60
    assert min(bottoms) == pytest.approx(frame_pose(model, poses, "l_sole")[1][2], abs=1e-12)
    foot = [link for link in root.findall("link") if link.get("name") == "LAnkleRoll_link"][0]
    size = [float(v) for v in foot.find("visual/geometry/box").get("size").split()]
    assert size[:2] == pytest.approx([0.16, 0.088])
    materials = {m.get("name") for m in root.findall("material")}
    for visual in root.iter("visual"):
        assert visual.find("material").get("name") in materials
