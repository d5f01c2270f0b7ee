"""NAO model data (V3.3, V4.0, V5.0) carried by the package."""
from .nao_model import (ALL_JOINT_NAMES, LEG_JOINT_NAMES, MODEL_VERSIONS, UPPER_BODY_JOINT_NAMES,
                        Joint, LegDimensions, NaoModel, inertia_matrix, load_model)

__all__ = ["ALL_JOINT_NAMES", "LEG_JOINT_NAMES", "MODEL_VERSIONS", "UPPER_BODY_JOINT_NAMES",
           "Joint", "LegDimensions", "NaoModel", "inertia_matrix", "load_model"]
