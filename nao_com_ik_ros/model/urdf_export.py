"""A URDF written from the package's own model data (for pinocchio checks, peer IK libraries, rviz).

One link per movable body: ``torso`` (the root) and ``<joint name>_link`` for the body each
revolute joint moves, with the lumped mass and COM the package carries; the named fixed
frames (``l_sole``, the FSRs, ...) become massless links on fixed joints. Inertia tensors
are the lumped ones of the model data (about the body COM, body axes).
"""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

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


def urdf_from_model(model: NaoModel) -> str:
    """The URDF text of ``model``."""
    parts = ['<?xml version="1.0"?>\n', f'<robot name={quoteattr("nao_" + model.version)}>\n']
    parts.append('  <link name="torso">\n' + _inertial(model.torso_mass, model.torso_com, model.torso_inertia) + '  </link>\n')
    for joint in model.joints.values():
        child = link_name(joint.name)
        parts.append(f'  <link name="{child}">\n' + _inertial(joint.mass, joint.com, joint.inertia) + '  </link>\n')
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


def write_urdf(model: NaoModel, path) -> None:
    """Write :func:`urdf_from_model` to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(urdf_from_model(model))
