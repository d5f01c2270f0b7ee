"""Exceptions raised by nao_com_ik_ros.

Every invalid input raises :class:`InvalidInputError`, a :class:`ValueError` whose
``field`` attribute names the offending argument or message field.
"""
from __future__ import annotations


class ComIkError(Exception):
    """Base class of the package's own errors."""


class InvalidInputError(ComIkError, ValueError):
    """An input is malformed or out of its domain; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


class InfeasibleStanceError(InvalidInputError):
    """No double-support posture exists at all for this torso orientation and ankle distance.

    Distinct from an unreachable COM target: there the solver still returns the feasible
    posture whose COM is closest. Here there is no feasible posture to return.
    """
