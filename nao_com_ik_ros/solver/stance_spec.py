"""The stance's spec under its first import path (``stances.stance_spec`` holds it): motion
generation and the node logic import it from here."""
from .stances.stance_spec import FEET_MODES, SUPPORT_MODES, StanceSpec, stance_spec  # noqa: F401
