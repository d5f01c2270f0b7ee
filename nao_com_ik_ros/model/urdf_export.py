"""A URDF written from the package's own model data (for pinocchio checks, peer IK libraries, rviz).

One link per movable body: ``torso`` (the root) and ``<joint name>_link`` for the body each
revolute joint moves, with the lumped mass and COM the package carries; the named fixed
frames (``l_sole``, the FSRs, ...) become massless links on fixed joints. Inertia tensors
are the lumped ones of the model data (about the body COM, body axes). With ``visuals``
each link also carries the simple shapes of :mod:`.body_shapes` (boxes, cylinders, a
sphere; NAO's meshes are not part of the package), so robot_state_publisher and RViz show
the robot.
"""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

from .body_shapes import MATERIALS, Shape, body_shapes
from .nao_model import NaoModel

def _xyz(v) -> str:
    return " ".join(repr(float(c)) for c in v)


def link_name(body: str) -> str:
    """URDF link of a model body ("" is the torso)."""
    return "torso" if body == "" else f"{body}_link"


def _inertial(mass: float, com, inertia) -> str:
    values = " ".join(f'{key}="{float(v)!r}"'
                      for key, v in zip(("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), inertia))
    return (f'    <inertial>\n'
            f'      <origin xyz="{_xyz(com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{float(mass)!r}"/>\n'
            f'      <inertia {values}/>\n'
            f'    </inertial>\n')


_GEOMETRY = {"box": lambda size: f'<box size="{_xyz(size)}"/>',
             "cylinder": lambda size: f'<cylinder radius="{float(size[0])!r}" length="{float(size[1])!r}"/>',
             "sphere": lambda size: f'<sphere radius="{float(size[0])!r}"/>'}


def _visual(shape: Shape) -> str:
    return (f'    <visual>\n'
            f'      <origin xyz="{_xyz(shape.xyz)}" rpy="{_xyz(shape.rpy)}"/>\n'
            f'      <geometry>{_GEOMETRY[shape.kind](shape.size)}</geometry>\n'
            f'      <material name="{shape.material}"/>\n'
            f'    </visual>\n')


def urdf_from_model(model: NaoModel, visuals: bool = True) -> str:
    """The URDF text of ``model``, with the visual shapes unless ``visuals`` is False."""
    shapes: dict[str, list[Shape]] = {}
    for shape in body_shapes(model) if visuals else ():
        shapes.setdefault(shape.body, []).append(shape)

    def link(body: str, mass: float, com, inertia) -> str:
        return (f'  <link name="{link_name(body)}">\n' + _inertial(mass, com, inertia)
                + "".join(_visual(s) for s in shapes.get(body, ())) + '  </link>\n')

    parts = ['<?xml version="1.0"?>\n', f'<robot name={quoteattr("nao_" + model.version)}>\n']
    if visuals:
        parts += [f'  <material name="{name}"><color rgba="{_xyz(rgba)}"/></material>\n'
                  for name, rgba in MATERIALS.items()]
    parts.append(link("", model.torso_mass, model.torso_com, model.torso_inertia))
    for joint in model.joints.values():
        child = link_name(joint.name)
        parts.append(link(joint.name, joint.mass, joint.com, joint.inertia))
        parts.append(
            f'  <joint name="{joint.name}" type="revolute">\n'
            f'    <parent link="{link_name(joint.parent)}"/>\n'
            f'    <child link="{child}"/>\n'
            f'    <origin xyz="{_xyz(joint.origin)}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{_xyz(joint.axis)}"/>\n'
            f'    <limit lower="{joint.lower!r}" upper="{joint.upper!r}" '
            f'effort="{joint.effort!r}" velocity="{joint.velocity!r}"/>\n'
            f'  </joint>\n')
    for frame, (body, offset) in model.frames.items():
        parts.append(f'  <link name="{frame}"/>\n')
        parts.append(
            f'  <joint name="{frame}_fixed" type="fixed">\n'
            f'    <parent link="{link_name(body)}"/>\n'
            f'    <child link="{frame}"/>\n'
            f'    <origin xyz="{_xyz(offset)}" rpy="0 0 0"/>\n'
            f'  </joint>\n')
    parts.append('</robot>\n')
    return "".join(parts)
