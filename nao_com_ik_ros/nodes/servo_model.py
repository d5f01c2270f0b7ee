"""Moved to :mod:`nao_com_ik_ros.sim.servo_model` (the simulated robot's dynamics live in
``sim/``, below ``nodes/``); this name stays for existing imports."""
from ..sim.servo_model import (HIP_YAW_PITCH, POSTURES, STAND_POSTURE, CommandOutcome,  # noqa: F401
                               ServoModel)

__all__ = ["HIP_YAW_PITCH", "POSTURES", "STAND_POSTURE", "CommandOutcome", "ServoModel"]
