"""What a solve returns: its status, the single result, and the batch's per-row arrays.

Positions are in the support frame W (m), angles in rad, times in s.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Callable, Mapping, NamedTuple, Optional, Union

import numpy as np

from ..iteration.torso_update import IDENTITY


class SolveStatus(str, enum.Enum):
    """How a solve ended."""

    CONVERGED = "converged"  #: COM error ≤ tolerance
    MAX_ITERATIONS = "max_iterations"  #: pass or time budget used up, error still falling
    UNREACHABLE = "unreachable"  #: the closest feasible COM is farther than the tolerance
    #: no double-support posture exists for the row's stance (batch rows only: a single
    #: solve raises :class:`~nao_com_ik_ros.exceptions.InfeasibleStanceError` instead)
    INFEASIBLE_STANCE = "infeasible_stance"

    def __str__(self) -> str:
        return self.value


def outcome_reason(status: SolveStatus, error: float, passes: int, binding: str) -> str:
    """The human-readable outcome of a solve ending in ``status`` with COM error ``error`` (m)
    after ``passes``; ``binding`` describes what binds ("" where nothing does)."""
    if status is SolveStatus.CONVERGED:
        return f"COM within {error * 1e3:.3f} mm after {passes} passes"
    if status is SolveStatus.UNREACHABLE:
        return (f"target COM unreachable: {binding or 'the feasible set ends here'}; the closest "
                f"feasible COM is {error * 1e3:.2f} mm from the target")
    why = f" ({binding})" if binding else ""
    return f"pass or time budget used up after {passes} passes with the COM {error * 1e3:.2f} mm from the target{why}"


class Explanation(NamedTuple):
    """The parts of a result worked out only when read."""

    reason: str
    foot_yaw: tuple[float, float]
    binding_joint: Optional[str]
    error_history: list[float]


@dataclass(slots=True)
class ComIkResult:
    """One solve. Positions in W (m), angles in rad.

    ``reason``, ``foot_yaw``, ``binding_joint`` and ``error_history`` are worked out on
    first access: a controller at 100 Hz that reads only the joints does not pay for them.
    """

    status: SolveStatus
    joint_positions: dict[str, float]  #: the 12 leg joints
    com_error: float  #: ‖target − COM‖ of the returned posture (m)
    com: np.ndarray  #: COM of the returned posture in W
    iterations: int  #: passes (each one leg solution + COM)
    torso_position: np.ndarray  #: torso origin in W
    target: np.ndarray
    torso_rpy: tuple[float, float, float]
    ankle_distance: float
    model: str
    solve_time: float = 0.0  #: wall time of the solve (s)
    inverse_jacobian: tuple[float, ...] = field(default=IDENTITY, repr=False)  #: warm-start state
    #: warm-start state: (whose, the stance, what a warm start of that stance by the same
    #: solver takes over: the returned posture as its first pass, planted feet more)
    warm_posture: Optional[tuple] = field(default=None, repr=False, compare=False)
    _explain: Optional[Callable[[], Explanation]] = field(default=None, repr=False, compare=False)
    _explanation: Optional[Explanation] = field(default=None, repr=False, compare=False)

    def _explained(self) -> Explanation:
        if self._explanation is None:
            self._explanation, self._explain = self._explain(), None
        return self._explanation

    @property
    def reason(self) -> str:
        """Human-readable outcome; names the binding joint or leg when unreachable."""
        return self._explained().reason

    @property
    def foot_yaw(self) -> tuple[float, float]:
        """(left, right) yaw of each sole about W's z (rad)."""
        return self._explained().foot_yaw

    @property
    def binding_joint(self) -> Optional[str]:
        """The joint (or "LLeg"/"RLeg" at full stretch) that binds, if any."""
        return self._explained().binding_joint

    @property
    def error_history(self) -> list[float]:
        """COM error of the posture held after each pass (m), non-increasing."""
        return self._explained().error_history

    @property
    def converged(self) -> bool:
        return self.status is SolveStatus.CONVERGED


@dataclass
class BatchResult:
    """Many solves (N targets); joint_positions columns follow ``joint_names``.

    Every row holds a feasible posture, whatever its status; a row with status
    ``infeasible_stance`` holds the nominal posture (inside all limits) and its COM.
    """

    status: np.ndarray  #: (N,) of SolveStatus values as str
    com_error: np.ndarray  #: (N,) m
    iterations: np.ndarray  #: (N,)
    joint_positions: np.ndarray  #: (N, 12) rad
    joint_names: tuple[str, ...]
    com: np.ndarray  #: (N, 3)
    torso_position: np.ndarray  #: (N, 3)
    #: why each ``infeasible_stance`` row has no posture, by row index
    stance_reasons: Mapping[int, str] = field(default_factory=dict)

    def reason(self, row: int) -> str:
        """Human-readable outcome of one row."""
        status = str(self.status[row])
        if status == SolveStatus.INFEASIBLE_STANCE.value:
            return self.stance_reasons.get(row, "no double-support posture exists for this stance")
        error = 1e3 * float(self.com_error[row])
        if status == SolveStatus.CONVERGED.value:
            return f"COM within {error:.3f} mm after {int(self.iterations[row])} passes"
        if status == SolveStatus.UNREACHABLE.value:
            return f"target COM unreachable: the closest feasible COM is {error:.2f} mm from the target"
        return f"pass budget used up with the COM {error:.2f} mm from the target"


InitialGuess = Union[None, ComIkResult, Mapping[str, float]]
