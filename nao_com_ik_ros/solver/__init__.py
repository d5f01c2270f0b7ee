"""The iterative COM solver, in layers (each importing only those before it):

``numerics`` → ``legs`` (closed-form legs, eq. 9–14, and derivatives) → ``stances`` (the
stance, its postures and constraints, the support polygon) → ``verdicts`` (does a stance
admit a posture) → ``iteration`` (eq. 8 with Broyden's correction, constrained steps,
restarts) → ``results`` → ``modes`` (one request, paper's stance or any other) → ``batch``
(many requests) → ``com_ik_solver`` (:class:`ComIkSolver`, the facade).
"""
from .com_ik_solver import ComIkSolver
from .results.result_types import BatchResult, ComIkResult, SolveStatus

__all__ = ["BatchResult", "ComIkResult", "ComIkSolver", "SolveStatus"]
