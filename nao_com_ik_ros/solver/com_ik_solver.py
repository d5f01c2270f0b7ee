"""The solver: Wang & Ou's iterative centre-of-mass inverse kinematics for NAO, any stance.

:class:`ComIkSolver` is the one entry point. It validates a request's stance
(``stances.stance_spec``) and hands it to the mode that solves it: free feet, the paper's
own stance (double support, the right ankle at (0, −d, 0)) and any other, to
:class:`PaperMode` (``modes.paper_mode``), planted feet to :class:`StanceModes`
(``modes.stance_modes``);
many targets at once to the batch solvers (``batch``). Every result carries its stance
and its support polygon (``results.stance_results``).
"""
from __future__ import annotations

import time
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from ..exceptions import InvalidInputError
from ..model import NaoModel
from .batch.paper_batch import solve_batch as solve_paper_batch
from .batch.stance_batch import solve_stance_batch
from .modes.paper_mode import NOMINAL_ANKLE_PITCH, NOMINAL_HIP_PITCH, NOMINAL_KNEE, PaperMode
from .modes.stance_modes import StanceModes
from .results.result_types import BatchResult, ComIkResult, InitialGuess, SolveStatus
from .results.stance_results import as_paper_result
from .stances.feasible_set import TorsoSpace
from .stances.stance_spec import stance_spec

__all__ = ["BatchResult", "ComIkResult", "ComIkSolver", "NOMINAL_ANKLE_PITCH", "NOMINAL_HIP_PITCH",
           "NOMINAL_KNEE", "SolveStatus"]

_DEFAULT_DISTANCE = object()  # ankle_distance not given: 0.1 m in the paper's stance


class ComIkSolver:
    """Wang & Ou's iterative COM inverse kinematics for NAO.

    Parameters: ``model`` "v33" | "v40" | "v50"; ``tolerance`` COM error (m) to stop at;
    ``max_iterations`` pass budget; ``hip_yaw_pitch`` the fixed shared HipYawPitch (rad) of
    free-feet stances (planted stances solve it).
    """

    def __init__(self, model: str = "v50", tolerance: float = 5e-4, max_iterations: int = 50,
                 hip_yaw_pitch: float = 0.0) -> None:
        #: the paper's mode; its model data and nominal stance serve the batch solvers too
        self.paper = PaperMode(model, tolerance, max_iterations, hip_yaw_pitch)
        self._stance_modes: Optional[StanceModes] = None

    @property
    def model(self) -> NaoModel:
        return self.paper.model

    @property
    def tolerance(self) -> float:
        return self.paper.tolerance

    @property
    def max_iterations(self) -> int:
        return self.paper.max_iterations

    @property
    def hip_yaw_pitch(self) -> float:
        return self.paper.hip_yaw_pitch

    @property
    def space(self) -> TorsoSpace:
        """Free-feet postures as functions of the torso position (``stances.feasible_set``)."""
        return self.paper.space

    @property
    def stance_modes(self) -> StanceModes:
        """The solver of planted stances: built on first use (its pitch tables
        take some 30 ms), then kept. It keeps sampler state between calls: one thread at a
        time."""
        if self._stance_modes is None:
            self._stance_modes = StanceModes(self.paper)
        return self._stance_modes

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float] = (0.0, 0.0, 0.0),
              ankle_distance: Any = _DEFAULT_DISTANCE, initial: InitialGuess = None, *,
              feet: str = "free", support: str = "double", other_ankle: Any = None,
              other_foot_yaw: Optional[float] = None,
              upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None,
              time_budget: Optional[float] = None,
              checkpoint: Optional[Callable[[], None]] = None) -> ComIkResult:
        """Leg angles putting the whole-body COM at ``com`` (m, in W).

        ``torso_rpy`` is the torso orientation in W (R = Rz·Ry·Rx, rad; with
        ``feet="planted"`` (roll, pitch), the yaw being solved), ``ankle_distance`` the
        distance d (m, default 0.1) of the other ankle at (0, ∓d, 0). ``initial``
        warm-starts from a previous result or from leg joint angles; ``upper_body`` gives
        head and arm angles counted in the COM (0 where missing). ``max_iterations`` and
        ``time_budget`` (s) bound this call. ``feet`` ("free" | "planted"), ``support``
        ("double" | "left" | "right"), ``other_ankle`` ((x, y, z) in W instead of
        ``ankle_distance``) and ``other_foot_yaw`` (rad, planted) choose the stance.

        A warm-started solve that ends ``unreachable`` returns the cold solve's answer
        instead (``initial=None`` and the solver's own pass budget, not bounded by
        ``max_iterations`` or ``time_budget``): an unreachable verdict and its posture
        depend on the request alone, not on where the search started. Its ``iterations``
        and ``error_history`` are the cold solve's.

        ``checkpoint``, if given, is called with no arguments between the passes of the
        search parts that have no deadline: all of a solve without ``time_budget``, and the
        cold re-solve above (a part with a deadline is bounded by it). It may block, pausing
        the solve, which then gives the same answer however long it is paused; or raise,
        which ends the solve with that exception.

        Raises :class:`InvalidInputError` on bad input and :class:`InfeasibleStanceError`
        when no posture of the stance exists at all.
        """
        if feet == "free" and support == "double" and other_ankle is None and other_foot_yaw is None:
            d = 0.1 if ankle_distance is _DEFAULT_DISTANCE else ankle_distance
            return as_paper_result(self.paper.solve(com, torso_rpy, d, initial, upper_body, max_iterations,
                                                    time_budget, checkpoint))
        started = time.perf_counter()
        d = None if ankle_distance is _DEFAULT_DISTANCE else ankle_distance
        if other_ankle is not None and d is not None:
            raise InvalidInputError("other_ankle", "give either ankle_distance or other_ankle, not both")
        spec = stance_spec(feet, support, d, other_ankle, other_foot_yaw)
        if spec.is_paper:
            return as_paper_result(self.paper.solve(com, torso_rpy, -spec.other_ankle[1], initial, upper_body,
                                                    max_iterations, time_budget, checkpoint))
        if spec.feet == "free":
            return self.paper.solve_stance(com, torso_rpy, spec, initial, upper_body, max_iterations, time_budget,
                                           checkpoint, started)
        return self.stance_modes.solve(com, torso_rpy, spec, initial, upper_body, max_iterations, time_budget,
                                       started=started, checkpoint=checkpoint)

    def solve_batch(self, coms: Any, torso_rpys: Any, ankle_distances: Any = None, *, feet: str = "free",
                    support: Any = "double", other_ankle: Any = None,
                    other_foot_yaw: Optional[float] = None) -> BatchResult:
        """Many targets at once: arrays (N, 3), (N, 3), (N,) (see ``batch``). Never fails
        as a whole for a row's sake: each row gets a status, ``infeasible_stance`` where
        no posture exists (holding the nominal posture). The stance keywords are
        :meth:`solve`'s; ``support`` may be one for all rows or N (one per row),
        ``other_ankle`` (3,) or (N, 3), ``ankle_distances`` and ``other_foot_yaw`` one for all
        rows or (N,)."""
        if (feet == "free" and isinstance(support, str) and support == "double" and other_ankle is None
                and other_foot_yaw is None
                and (ankle_distances is None or np.ndim(ankle_distances) > 0)):
            return solve_paper_batch(self.paper, coms, torso_rpys, ankle_distances)
        return solve_stance_batch(self.paper, lambda: self.stance_modes, coms, torso_rpys, ankle_distances,
                                  feet=feet, support=support, other_ankle=other_ankle,
                                  other_foot_yaw=other_foot_yaw)

    def describe_binding(self, name: str, angles: Mapping[str, float]) -> str:
        """"LAnkleRoll at its lower limit (-22.79°)", or what a stretched leg means."""
        return self.paper.describe_binding(name, angles)
