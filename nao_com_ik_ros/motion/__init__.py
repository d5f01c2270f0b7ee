"""Motion generation: the COM moves to a target along a planned, bounded reference.

ROS-free; imports the solver, kinematics and model only.
"""
from .com_planner import MotionRefused, plan_com_segment
from .com_segment import ComSegment
from .limits import GRAVITY, MotionLimits
from .state import ReferenceState

__all__ = ["ComSegment", "GRAVITY", "MotionLimits", "MotionRefused", "ReferenceState", "plan_com_segment"]
