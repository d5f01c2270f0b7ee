"""nao_com_ik_ros: centre-of-mass inverse kinematics for NAO in double support.

    from nao_com_ik_ros import ComIkSolver
    result = ComIkSolver(model="v50").solve(com=(0.0, -0.05, 0.2), torso_rpy=(0, 0, 0),
                                            ankle_distance=0.1)
"""
from .exceptions import ComIkError, InfeasibleStanceError, InvalidInputError
from .solver import BatchResult, ComIkResult, ComIkSolver, SolveStatus

__all__ = ["BatchResult", "ComIkError", "ComIkResult", "ComIkSolver", "InfeasibleStanceError",
           "InvalidInputError", "SolveStatus"]
__version__ = "0.1.0"
