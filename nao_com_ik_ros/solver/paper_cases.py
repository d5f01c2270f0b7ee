"""The paper's five test inputs (section 5, Table 1) and their mapping into W.

The paper's frame has its origin at the right ankle, X to the robot's right along the
ankle line, Y forward, Z up; its Euler angles (α, β, γ) act as Rz(α)·Rx(β)·Ry(γ) in its
own axes. So a paper input (x, y, z, α, β, γ, d) in mm is, in W:
COM (y, −(x + d), z) mm, yaw = α, pitch = −β, roll = γ, ankle distance d.
"""
from __future__ import annotations

from typing import NamedTuple


class PaperCase(NamedTuple):
    """A paper input: COM (mm) in the paper's frame, Euler angles (rad), ankle distance (mm)."""

    x: float
    y: float
    z: float
    alpha: float
    beta: float
    gamma: float
    d: float


PAPER_CASES: dict[str, PaperCase] = {
    "A": PaperCase(-50, 0, 200, 0, 0, 0, 100),
    "B": PaperCase(-80, 20, 180, 0, 0, 0, 100),
    "C": PaperCase(-50, 0, 200, 0, 0.4, 0, 100),
    "D": PaperCase(-50, 0, 200, 0.2, 0.4, 0, 200),  # needs LAnkleRoll beyond NAO's limit
    "E": PaperCase(0, 0, 240, 0, 0.2, 0, 200),  # unreachable in the paper too
}

#: Table 1 of the paper (degrees), for side-by-side display only: its model differs.
PAPER_TABLE_1: dict[str, dict[str, float]] = {
    "A": {"LHipRoll": 1.60, "LHipPitch": -52.11, "LKneePitch": 100.06, "LAnklePitch": -48.0,
          "LAnkleRoll": -1.60, "RHipRoll": 1.60, "RHipPitch": -52.11, "RKneePitch": 100.06,
          "RAnklePitch": -47.93, "RAnkleRoll": -1.60},
    "B": {"LHipRoll": -16.70, "LHipPitch": -46.53, "LKneePitch": 113.31, "LAnklePitch": -66.74,
          "LAnkleRoll": 16.70, "RHipRoll": -16.70, "RHipPitch": -46.53, "RKneePitch": 113.31,
          "RAnklePitch": -66.74, "RAnkleRoll": 16.70},
    "C": {"LHipRoll": 1.87, "LHipPitch": -8.73, "LKneePitch": 94.65, "LAnklePitch": -62.95,
          "LAnkleRoll": -1.72, "RHipRoll": 1.87, "RHipPitch": -8.73, "RKneePitch": 94.65,
          "RAnklePitch": -62.95, "RAnkleRoll": -1.72},
    "D": {"LHipRoll": 42.13, "LHipPitch": -13.13, "LKneePitch": 64.37, "LAnklePitch": -21.55,
          "LAnkleRoll": -38.16, "RHipRoll": 6.84, "RHipPitch": -4.95, "RKneePitch": 91.81,
          "RAnklePitch": -63.77, "RAnkleRoll": -6.30},
    "E": {"LHipRoll": 43.64, "LHipPitch": -78.10, "LKneePitch": 121.0, "LAnklePitch": -58.55,
          "LAnkleRoll": -42.55, "RHipRoll": 18.80, "RHipPitch": -45.94, "RKneePitch": 49.62,
          "RAnklePitch": -15.77, "RAnkleRoll": -18.39},
}


def paper_to_w(case: PaperCase) -> tuple[tuple[float, float, float], tuple[float, float, float], float]:
    """(com (m), torso_rpy (rad), ankle_distance (m)) in W for a paper input."""
    com = (case.y / 1000.0, -(case.x + case.d) / 1000.0, case.z / 1000.0)
    rpy = (float(case.gamma), -float(case.beta), float(case.alpha))
    return com, rpy, case.d / 1000.0
