"""What the nodes draw in RViz, without ROS: points, lines and spheres in the support frame W.

Each :class:`SceneItem` becomes one visualization_msgs/Marker (:mod:`nao_com_ik_ros.ros.markers`)
under its ``namespace`` and ``id``: the pair is stable, so a marker is replaced in place
from one publication to the next, and an item that is not drawn any more (no centre of
pressure while the robot is in the air, no planned ZMP once a motion ends) times out.

* :func:`com_ik_scene`: the target COM, the commanded COM and its ground projection, the
  support polygon of the commanded posture and, where a motion runs, its planned ZMP.
* :func:`sim_scene`: the measured COM and its ground projection, the centre of pressure,
  the robot as a stick figure through its joint origins, and both sole outlines.

The ground is W's sole plane, ``z = −foot_height`` (W's origin is an ankle centre).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from ..kinematics.forward_kinematics import chain_pose, support_frame
from ..kinematics.stick_figure import CHAINS, stick_figure
from ..solver.support_polygon import planted_stance_polygon

RGBA = tuple[float, float, float, float]
TARGET: RGBA = (0.84, 0.15, 0.16, 1.0)  # red
COMMANDED: RGBA = (0.17, 0.63, 0.17, 1.0)  # green
MEASURED: RGBA = (0.12, 0.47, 0.71, 1.0)  # blue
COP: RGBA = (0.89, 0.47, 0.76, 1.0)  # pink
ZMP: RGBA = (1.0, 0.5, 0.05, 1.0)  # orange
POLYGON: RGBA = (0.2, 0.2, 0.2, 1.0)
BODY: RGBA = (0.35, 0.35, 0.35, 1.0)
SOLE: RGBA = (0.55, 0.35, 0.1, 1.0)
POINT_SIZE = 0.02  #: m: sphere diameter of the COM, target, CoP, ZMP
SMALL_POINT = 0.012  #: m: the stick figure's joints, the ground projections
LINE_WIDTH = 0.004  #: m


@dataclass(frozen=True)
class SceneItem:
    """One drawn thing. ``kind``: "sphere" (at ``points[0]``), "spheres" (one per point),
    "line_strip" (through the points in order) or "line_list" (pairs of points);
    ``size`` (m) is a sphere's diameter or a line's width; ``points`` k×3 in W (m)."""

    namespace: str
    id: int
    kind: str
    points: np.ndarray
    colour: RGBA
    size: float


def _sphere(namespace: str, point, colour: RGBA, size: float = POINT_SIZE, id: int = 0) -> SceneItem:
    return SceneItem(namespace, id, "sphere", np.asarray(point, dtype=float).reshape(1, 3), colour, size)


def _projection(namespace: str, point, ground_z: float, colour: RGBA) -> list[SceneItem]:
    """The ground point under ``point`` and a vertical line down to it."""
    top = np.asarray(point, dtype=float)
    foot = np.array([top[0], top[1], ground_z])
    return [_sphere(namespace, foot, colour, SMALL_POINT, 0),
            SceneItem(namespace, 1, "line_strip", np.vstack([top, foot]), colour, LINE_WIDTH / 2)]


def _closed(polygon_xy, z: float) -> np.ndarray:
    """k×2 polygon -> (k+1)×3 closed strip at height ``z``."""
    xy = np.asarray(polygon_xy, dtype=float)[:, :2]
    xy = np.vstack([xy, xy[:1]])
    return np.column_stack([xy, np.full(len(xy), z)])


def com_ik_scene(target, com, support_polygon, ground_z: float,
                 planned_zmp: Optional[Sequence[Sequence[float]]] = None) -> list[SceneItem]:
    """The com_ik node's scene: ``target`` and commanded ``com`` (m, W; ``com`` None before
    the first solution), the k×2 ``support_polygon`` on the ground, and the motion's
    ``planned_zmp`` (k×2 or k×3, the first point the ZMP now) where a motion runs."""
    items = [_sphere("target_com", target, TARGET)]
    if com is not None:
        items.append(_sphere("commanded_com", com, COMMANDED))
        items += _projection("commanded_com_ground", com, ground_z, COMMANDED)
    if support_polygon is not None and len(support_polygon) >= 2:
        items.append(SceneItem("support_polygon", 0, "line_strip",
                               _closed(support_polygon, ground_z), POLYGON, LINE_WIDTH))
    if planned_zmp is not None and len(planned_zmp) > 0:
        zmp = np.asarray(planned_zmp, dtype=float)
        path = np.column_stack([zmp[:, :2], np.full(len(zmp), ground_z)])
        items.append(_sphere("planned_zmp", path[0], ZMP, POINT_SIZE, 0))
        if len(path) >= 2:
            items.append(SceneItem("planned_zmp", 1, "line_strip", path, ZMP, LINE_WIDTH))
    return items


def commanded_support_polygon(controller) -> Optional[np.ndarray]:
    """The support polygon (k×2, W) of the posture a ComIkController commands: its last
    result's, or before any result the stance's own (planted feet)."""
    result = controller.last_result
    if result is not None:
        return np.asarray(result.support_polygon, dtype=float)
    stance = controller.stance
    return planted_stance_polygon(stance.support, stance.other_ankle, stance.other_foot_yaw,
                                  controller.settings.model)


def controller_scene(controller) -> list[SceneItem]:
    """:func:`com_ik_scene` of a :class:`~.com_ik_controller.ComIkController`'s state.

    The planned ZMP is the controller's ``planned_zmp`` attribute where it has one (set by
    the motion planner while a motion runs: k×2 or k×3 points in W, the first one now;
    None or absent: nothing drawn).
    """
    return com_ik_scene(controller.target, controller.com, commanded_support_polygon(controller),
                        -controller.model.legs.foot_height, getattr(controller, "planned_zmp", None))


# --------------------------------------------------------------------------- the simulator

def _turn_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def sim_torso_pose(sim) -> tuple[np.ndarray, np.ndarray]:
    """The torso's axes (3×3) and origin (m) in the W the simulator reports its measured COM
    in (``sim.measured_com()``): the support foot's ankle frame in single support (and with
    physics in double support, unless its ``com_frame`` is "ankles"); otherwise the frame of
    the two ankles, turned about z so the commanded other ankle's direction holds.

    Found from the measured joint angles alone: the legs are a rigid chain, so the torso
    pose in a foot's frame is the inverse of that foot's pose in the torso frame.
    """
    q = sim.servos.position_dict()
    physics = getattr(sim, "physics", None)
    ankles_frame = physics is not None and physics.settings.com_frame == "ankles"
    if sim.support != "double" or (physics is not None and not ankles_frame):
        side = "R" if sim.support == "right" else "L"
        rot, origin = chain_pose(sim.model, q, f"{side}AnkleRoll")
        return rot.T, -rot.T @ origin
    rot, origin = support_frame(sim.model, q)  # y along the ankle line
    if physics is None:
        turn = _turn_z(math.atan2(sim.other_ankle[0], -sim.other_ankle[1]))
        rot_wt = turn @ rot.T
    else:
        rot_wt = rot.T
    return rot_wt, -rot_wt @ origin


def sim_scene(sim) -> list[SceneItem]:
    """The simulator's scene: measured COM and its ground projection, the centre of pressure
    (with physics, while a sole touches the floor), the stick figure and the sole outlines."""
    model = sim.model
    ground_z = -model.legs.foot_height
    rotation, origin = sim_torso_pose(sim)
    figure = stick_figure(model, sim.servos.position_dict(), rotation, origin)
    com = np.asarray(sim.measured_com(), dtype=float)
    items = [_sphere("measured_com", com, MEASURED)]
    items += _projection("measured_com_ground", com, ground_z, MEASURED)
    cop = sim.cop() if hasattr(sim, "cop") else None
    if cop is not None:
        items.append(_sphere("cop", cop, COP))
    segments = [figure.points[name] for chain in CHAINS.values()
                for a, b in zip(chain[:-1], chain[1:]) for name in (a, b)]
    items.append(SceneItem("stick_figure", 0, "line_list", np.array(segments), BODY, LINE_WIDTH * 2))
    joints = sorted({name for chain in CHAINS.values() for name in chain})
    items.append(SceneItem("stick_figure", 1, "spheres", np.array([figure.points[n] for n in joints]),
                           BODY, SMALL_POINT))
    items.append(_sphere("stick_figure", figure.head_centre, BODY, 0.08, 2))
    for index, side in enumerate("LR"):
        outline = figure.outlines[side]
        items.append(SceneItem("soles", index, "line_strip", np.vstack([outline, outline[:1]]),
                               SOLE, LINE_WIDTH))
    return items
