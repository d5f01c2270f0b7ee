"""The COM of a measured posture in W, the frame of the stance in force, without ROS.

Used where only joint angles are known: the kinematic simulator's ``~/com``, and com_ik's
start from the measured posture when it is enabled.

* Single support: W is the support foot's frame (origin its ankle, axes the foot's).
* Double support: z the soles' mean normal, origin the left ankle, y the horizontal
  direction from the right ankle to the left one (the ankle line), turned about z so that
  the measured right ankle lies in the commanded direction of the other ankle ``(x, y)``:
  with the ankles side by side (x = 0) no turn at all, in a step stance by
  atan2(x, −y).
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from ..kinematics.forward_kinematics import com_in_foot_frame, com_in_torso, support_frame
from ..model import NaoModel


def measured_com_in_w(model: NaoModel, joint_positions: Mapping[str, float], support: str,
                      other_ankle: Sequence[float]) -> np.ndarray:
    """Whole-body COM (m) in W of a posture (all joints by name, rad; missing ones at 0)
    standing in ``support`` ("double", "left", "right") with the other ankle commanded at
    ``other_ankle`` (m, W)."""
    q = joint_positions
    if support != "double":
        return com_in_foot_frame(model, q, "R" if support == "right" else "L")
    rot, origin = support_frame(model, q)  # y along the ankle line
    in_ankle_line = rot.T @ (com_in_torso(model, q) - origin)
    turn = math.atan2(float(other_ankle[0]), -float(other_ankle[1]))
    c, s = math.cos(turn), math.sin(turn)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ in_ankle_line
