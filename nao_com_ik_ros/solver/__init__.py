"""The iterative COM solver and its parts.

``com_ik_solver`` (the solver) runs ``outer_iteration`` (eq. 8, closed-form legs of
``leg_kinematics``) and, where limits bind, ``constrained_search`` (``active_set`` steps
on the linearised ``feasible_set``, ``restarts``); ``stance_feasibility`` decides whether
a stance admits any posture; ``batch`` does it all on arrays; ``results`` holds what
comes back.
"""
from .com_ik_solver import ComIkSolver
from .results import BatchResult, ComIkResult, SolveStatus

__all__ = ["BatchResult", "ComIkResult", "ComIkSolver", "SolveStatus"]
