"""NAO as a stick figure: the joint origins it is drawn through and the sole outlines, in W.

The points come from the whole-body forward kinematics (:func:`body_poses`) of a posture,
placed by the torso pose in W (``rotation``, ``origin``: torso axes and origin in W).
Both the matplotlib posture figure and the ROS markers draw :data:`CHAINS` through them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from ..model import NaoModel
from ..model.body_shapes import HEAD_RADIUS
from .forward_kinematics import Pose, body_poses, frame_pose
from .sole_outline import sole_outline

#: The stick figure's polylines: name -> the points (keys of StickFigure.points) it joins.
CHAINS: Mapping[str, tuple[str, ...]] = {
    "left leg": ("LHip", "LKnee", "LAnkle", "LSole"),
    "right leg": ("RHip", "RKnee", "RAnkle", "RSole"),
    "left arm": ("LShoulder", "LElbow", "LWrist", "LHand"),
    "right arm": ("RShoulder", "RElbow", "RWrist", "RHand"),
    "pelvis": ("LHip", "RHip"),
    "shoulders": ("LShoulder", "Neck", "RShoulder"),
    "spine": ("Pelvis", "Torso", "Neck"),
}
#: Point name -> (body frame of the model, offset in that frame (m)).
POINTS: Mapping[str, tuple[str, tuple[float, float, float]]] = {
    "Torso": ("", (0.0, 0.0, 0.0)),
    "Neck": ("HeadYaw", (0.0, 0.0, 0.0)),
    **{f"{s}{name}": (f"{s}{joint}", (0.0, 0.0, 0.0))
       for s in "LR"
       for name, joint in (("Hip", "HipYawPitch"), ("Knee", "KneePitch"), ("Ankle", "AnkleRoll"),
                           ("Shoulder", "ShoulderPitch"), ("Elbow", "ElbowYaw"),
                           ("Wrist", "WristYaw"), ("Hand", "Hand"))},
}
FSR_CORNERS = ("FL", "FR", "RR", "RL")


@dataclass
class StickFigure:
    """A posture's drawing points in W (m)."""

    points: dict[str, np.ndarray]  #: POINTS plus LSole/RSole (under the ankles) and Pelvis
    soles: dict[str, np.ndarray]  #: "L"/"R" -> 4×3 FSR corners (FL, FR, RR, RL)
    outlines: dict[str, np.ndarray]  #: "L"/"R" -> 4×3 sole outline corners (counter-clockwise)
    foot_forward: dict[str, np.ndarray]  #: "L"/"R" -> the sole's x axis in W (unit; its yaw)
    head_centre: np.ndarray  #: HEAD_RADIUS above the HeadPitch origin
    poses: dict[str, Pose]  #: every body's pose in the torso frame (the FK used)


def stick_figure(model: NaoModel, joint_positions: Mapping[str, float],
                 rotation: Optional[np.ndarray] = None,
                 origin: Optional[np.ndarray] = None) -> StickFigure:
    """The stick figure of ``joint_positions`` (rad, missing joints at 0) with the torso at
    ``origin`` turned by ``rotation`` in W (identity and 0: in the torso frame)."""
    rotation = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    poses = body_poses(model, joint_positions)

    def to_w(p_torso) -> np.ndarray:
        return origin + rotation @ np.asarray(p_torso, dtype=float)

    points = {}
    for name, (body, offset) in POINTS.items():
        rot, pos = poses[body]
        points[name] = to_w(pos + rot @ np.asarray(offset))
    for side, frame in (("L", "l_sole"), ("R", "r_sole")):
        points[f"{side}Sole"] = to_w(frame_pose(model, poses, frame)[1])
    points["Pelvis"] = 0.5 * (points["LHip"] + points["RHip"])
    soles, outlines, forward = {}, {}, {}
    for side in "LR":
        rot, pos = poses[f"{side}AnkleRoll"]
        forward[side] = rotation @ rot[:, 0]
        corners = [model.frames[f"{side}Fsr{c}_frame"][1] for c in FSR_CORNERS]
        soles[side] = np.array([to_w(pos + rot @ np.asarray(c)) for c in corners])
        sole_z = model.frames[f"{side.lower()}_sole"][1][2]
        outlines[side] = np.array([to_w(pos + rot @ np.array([x, y, sole_z]))
                                   for x, y in sole_outline(side, model.version)])
    head_rot, head_pos = poses["HeadPitch"]
    head = to_w(head_pos + head_rot @ np.array([0.0, 0.0, HEAD_RADIUS]))
    return StickFigure(points, soles, outlines, forward, head, poses)
