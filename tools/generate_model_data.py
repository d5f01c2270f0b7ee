#!/usr/bin/env python3
"""Regenerate ``nao_com_ik_ros/model/nao_data.py`` from the public NAO URDFs.

Developer tool, not needed at run time. Each movable body of the package's model
is one revolute joint's child link plus every link hung below it by fixed joints
or by the finger joints (mimic joints of ``LHand``/``RHand``, taken at angle 0):
their masses, centres of mass and inertia tensors are lumped into that body, so the
total mass, the zero-pose COM and every body's inertia equal the URDF's. Inertias are
rotated into the body frame (the link frame's rotation times the ``<inertial>``
origin's) and moved to the lumped COM with the parallel-axis theorem.

Usage: python tools/generate_model_data.py ../shared/reference/nao
"""
from __future__ import annotations

import pathlib
import sys
import xml.etree.ElementTree as ET

import numpy as np

VERSIONS = {"v33": "naoV33.urdf", "v40": "naoV40.urdf", "v50": "naoV50.urdf"}


def _vec(text: str | None) -> np.ndarray:
    return np.array([float(v) for v in (text or "0 0 0").split()])


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def extract(urdf: pathlib.Path) -> dict:
    root = ET.parse(urdf).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = root.findall("joint")
    parent_of = {j.find("child").get("link"): j for j in joints}
    revolute = [j for j in joints if j.get("type") == "revolute"]

    def owner(link: str) -> tuple[str, np.ndarray, np.ndarray]:
        """Movable body owning ``link`` and the link frame's pose in that body's frame."""
        rot, pos = np.eye(3), np.zeros(3)
        while link in parent_of and parent_of[link].get("type") != "revolute":
            joint = parent_of[link]
            o = joint.find("origin")
            r = _rpy_matrix(_vec(o.get("rpy")))
            pos = _vec(o.get("xyz")) + r @ pos
            rot = r @ rot
            link = joint.find("parent").get("link")
        return (parent_of[link].get("name") if link in parent_of else ""), rot, pos

    mass: dict[str, float] = {}
    moment: dict[str, np.ndarray] = {}
    parts: dict[str, list] = {}  # body -> [(mass, com, inertia about that com), ...] in the body frame
    for name, link in links.items():
        inertial = link.find("inertial")
        if inertial is None:
            continue
        m = float(inertial.find("mass").get("value"))
        o = inertial.find("origin")
        body, rot, pos = owner(name)
        c = pos + rot @ _vec(o.get("xyz") if o is not None else None)
        rot_i = rot @ _rpy_matrix(_vec(o.get("rpy") if o is not None else None))
        inertia = rot_i @ _inertia_matrix(inertial.find("inertia")) @ rot_i.T
        mass[body] = mass.get(body, 0.0) + m
        moment[body] = moment.get(body, np.zeros(3)) + m * c
        parts.setdefault(body, []).append((m, c, inertia))

    def lumped_inertia(body: str) -> tuple[float, ...]:
        """Inertia (ixx, ixy, ixz, iyy, iyz, izz) of ``body``'s parts about their joint COM."""
        com = moment[body] / mass[body]
        total = np.zeros((3, 3))
        for m, c, inertia in parts[body]:
            d = c - com
            total += inertia + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))  # parallel axes
        return (total[0, 0], total[0, 1], total[0, 2], total[1, 1], total[1, 2], total[2, 2])

    out_joints = []
    for j in revolute:
        o = j.find("origin")
        assert np.allclose(_vec(o.get("rpy")), 0.0), j.get("name")
        parent_link = j.find("parent").get("link")
        parent_body, rot, pos = owner(parent_link)
        assert np.allclose(rot, np.eye(3))
        lim = j.find("limit")
        name = j.get("name")
        out_joints.append(dict(
            name=name, parent=parent_body, origin=tuple(pos + _vec(o.get("xyz"))),
            axis=tuple(_vec(j.find("axis").get("xyz"))),
            lower=float(lim.get("lower")), upper=float(lim.get("upper")),
            velocity=float(lim.get("velocity")), effort=float(lim.get("effort")),
            mass=mass.get(name, 0.0),
            com=tuple(moment[name] / mass[name]) if name in mass else (0.0, 0.0, 0.0),
            inertia=lumped_inertia(name) if name in mass else (0.0,) * 6,
        ))
    frames = {}
    for frame in ("l_sole", "r_sole", "LFsrFL_frame", "LFsrFR_frame", "LFsrRL_frame", "LFsrRR_frame",
                  "RFsrFL_frame", "RFsrFR_frame", "RFsrRL_frame", "RFsrRR_frame",
                  "LFootBumperLeft_frame", "LFootBumperRight_frame",
                  "RFootBumperLeft_frame", "RFootBumperRight_frame"):
        body, rot, pos = owner(frame)
        frames[frame] = (body, tuple(pos))
    return dict(torso_mass=mass[""], torso_com=tuple(moment[""] / mass[""]),
                torso_inertia=lumped_inertia(""), joints=out_joints, frames=frames)


def _inertia_matrix(element) -> np.ndarray:
    g = {k: float(element.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    return np.array([[g["ixx"], g["ixy"], g["ixz"]],
                     [g["ixy"], g["iyy"], g["iyz"]],
                     [g["ixz"], g["iyz"], g["izz"]]])


def _f(x: float) -> str:
    return repr(round(float(x), 9))


def _g(x: float) -> str:
    """An inertia entry (kg·m²) to 10 significant digits (they go down to 1e-9)."""
    return repr(float(f"{float(x):.10g}")) if x != 0 else "0.0"


def render(data: dict[str, dict]) -> str:
    lines = [
        '"""NAO body data for V3.3, V4.0 and V5.0 (generated by tools/generate_model_data.py).',
        "",
        "Facts from the public ros-naoqi ``nao_description`` URDFs: joint origins (m) in the parent",
        "body's frame, joint axes, limits (rad, rad/s, N·m), lumped body masses (kg), body COMs (m)",
        "in the body's own frame and body inertia tensors (ixx, ixy, ixz, iyy, iyz, izz; kg·m²)",
        "about the body's COM in the body's axes. Body ``\"\"`` is the torso; every other body is",
        "named after the revolute joint that moves it. Do not edit by hand.",
        '"""',
        "",
        "# fmt: off",
        "MODEL_DATA = {",
    ]
    for version, d in data.items():
        lines.append(f"    {version!r}: {{")
        lines.append(f"        'torso_mass': {_f(d['torso_mass'])},")
        lines.append(f"        'torso_com': ({', '.join(_f(v) for v in d['torso_com'])}),")
        lines.append(f"        'torso_inertia': ({', '.join(_g(v) for v in d['torso_inertia'])}),")
        lines.append("        'joints': (")
        for j in d["joints"]:
            lines.append(
                f"            ({j['name']!r}, {j['parent']!r}, ({', '.join(_f(v) for v in j['origin'])}), "
                f"({', '.join(_f(v) for v in j['axis'])}), {_f(j['lower'])}, {_f(j['upper'])}, "
                f"{_f(j['velocity'])}, {_f(j['effort'])}, {_f(j['mass'])}, "
                f"({', '.join(_f(v) for v in j['com'])}), "
                f"({', '.join(_g(v) for v in j['inertia'])})),")
        lines.append("        ),")
        lines.append("        'frames': {")
        for name, (body, pos) in d["frames"].items():
            lines.append(f"            {name!r}: ({body!r}, ({', '.join(_f(v) for v in pos)})),")
        lines.append("        },")
        lines.append("    },")
    lines.append("}")
    lines.append("# fmt: on")
    return "\n".join(lines) + "\n"


def main() -> None:
    folder = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/reference/nao")
    data = {v: extract(folder / f) for v, f in VERSIONS.items()}
    target = pathlib.Path(__file__).resolve().parents[1] / "nao_com_ik_ros" / "model" / "nao_data.py"
    target.write_text(render(data))
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
