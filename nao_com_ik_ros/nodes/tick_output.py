"""What one com_ik tick produced (:class:`TickOutput`), for the node to publish."""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .com_ik_status import Controller, StatusReport


class TickOutput:
    """What a tick produced; ``joint_positions`` is None only before any solution,
    ``joint_velocities`` (rad/s along the reference) None in direct mode.

    ``status`` (the :class:`StatusReport`) is worked out on first access: formatting it and
    the result's explanations costs more than a tick's solve, and the status goes out at
    ``status_rate`` only.
    """

    __slots__ = ("joint_positions", "joint_velocities", "com", "result", "solve_time", "reference", "zmp", "_controller",
                 "_status")

    def __init__(self, controller: Controller, result=None, solve_time: float = 0.0) -> None:
        self.joint_positions: Mapping[str, float] | None = controller.joint_positions
        self.joint_velocities: Mapping[str, float] | None = controller.joint_velocities
        self.com: np.ndarray | None = controller.com
        reference = controller.reference
        #: smooth motion: the moving COM reference (m, W) and its planned ZMP (on the floor)
        self.reference: np.ndarray | None = None if reference is None else reference.com
        self.zmp: np.ndarray | None = None if reference is None else np.array(
            [reference.zmp[0], reference.zmp[1], -controller.model.legs.foot_height])
        self.result = result  #: the solver's ComIkResult that ended in this tick, if any
        self.solve_time = solve_time  #: s this tick spent solving (0.0 when nothing was solved)
        self._controller = controller
        self._status: StatusReport | None = None

    @property
    def status(self) -> StatusReport:
        if self._status is None:
            self._status = self._controller.status(self.result, self.solve_time)
        return self._status
