"""The iterative COM solver and its parts (LM, closed-form legs, torso update)."""
from .com_ik_solver import BatchResult, ComIkResult, ComIkSolver, SolveStatus

__all__ = ["BatchResult", "ComIkResult", "ComIkSolver", "SolveStatus"]
