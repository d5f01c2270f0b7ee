"""Levenberg–Marquardt with the paper's damping rule and limit clamping (section 2, eq. 1–4).

    Δθ = (JᵀJ + λI)⁻¹ Jᵀ (−F(θ_k))      (1)   sign chosen so that F decreases
    θ_{k+1} = clamp(θ_k + Δθ)           (2)

After each step: if ‖F(θ_{k+1})‖ < ‖F(θ_k)‖ the step is kept and λ halved, otherwise it
is undone and λ doubled (large λ: short gradient-like steps; small λ: Gauss–Newton).
Angles beyond their limits are clamped to the nearest bound; a caller may pass a
``project`` function instead, a clamp onto a set that is not a box. The iteration stops
when a kept step is shorter than ``step_tolerance``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

Residual = Callable[[np.ndarray], np.ndarray]
FreeDirections = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
Jacobian = Callable[[np.ndarray], np.ndarray]
Projection = Callable[[np.ndarray], Optional[np.ndarray]]


@dataclass
class DampingRule:
    """λ of eq. 1: halved after a step that lowers ‖F‖, doubled after one that does not."""

    damping: float = 1e-2
    minimum: float = 1e-12
    maximum: float = 1e12

    def accept(self) -> None:
        self.damping = max(self.minimum, self.damping / 2.0)

    def reject(self) -> None:
        self.damping = min(self.maximum, self.damping * 2.0)

    def step(self, jacobian: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """Δθ of eq. 1, with λ scaled by the size of JᵀJ so it is unit-free."""
        jtj = jacobian.T @ jacobian
        scale = max(float(np.trace(jtj)) / max(jtj.shape[0], 1), 1e-300)
        return np.linalg.solve(jtj + self.damping * scale * np.eye(jtj.shape[0]),
                               -(jacobian.T @ residual))


def clamp(x: np.ndarray, lower: Optional[np.ndarray], upper: Optional[np.ndarray]) -> np.ndarray:
    """Each component to the nearest bound when outside [lower, upper]."""
    if lower is not None:
        x = np.maximum(x, lower)
    if upper is not None:
        x = np.minimum(x, upper)
    return x


@dataclass
class LmResult:
    """Outcome of :func:`levenberg_marquardt`."""

    x: np.ndarray
    residual: np.ndarray
    steps: int  #: residual evaluations after the first
    stalled: bool  #: stopped because a kept step was shorter than the tolerance
    damping: float
    history: list[float] = field(default_factory=list)  #: ‖F‖ of every kept point

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.residual))


def box_free_directions(x: np.ndarray, jac: np.ndarray, f: np.ndarray,
                        lower: Optional[np.ndarray], upper: Optional[np.ndarray]) -> np.ndarray:
    """Columns of the identity for the components not held on a bound: a component on
    its bound is held when the descent direction −Jᵀ·F points out of the box."""
    descent = -(jac.T @ f)
    held = np.zeros(len(x), dtype=bool)
    if lower is not None:
        held |= (x <= lower) & (descent < 0)
    if upper is not None:
        held |= (x >= upper) & (descent > 0)
    return np.eye(len(x))[:, ~held]


def levenberg_marquardt(residual: Residual, jacobian: Jacobian, x0: np.ndarray, *,
                        lower: Optional[np.ndarray] = None, upper: Optional[np.ndarray] = None,
                        project: Optional[Projection] = None,
                        free_directions: Optional[FreeDirections] = None, damping: float = 1e-2,
                        max_steps: int = 100, step_tolerance: float = 1e-10,
                        residual_tolerance: float = 0.0, improvement_tolerance: float = 0.0,
                        should_stop: Optional[Callable[[], bool]] = None) -> LmResult:
    """Minimise ‖F(x)‖ from ``x0`` with box limits (``lower``/``upper``) or a ``project``.

    ``project(x)`` returns the clamped point or None when it cannot clamp (the step then
    counts as a failed one); ``free_directions(x, J, F)`` returns an n×k basis the step is
    confined to (default: the components not held on a box bound). Stops after ``max_steps`` evaluations, when ‖F‖ ≤
    ``residual_tolerance``, when a kept step is shorter than ``step_tolerance`` or lowers
    ‖F‖ by less than ``improvement_tolerance``, when λ
    saturates, or when ``should_stop()`` says so.
    """
    def clamped(x: np.ndarray) -> Optional[np.ndarray]:
        return project(x) if project is not None else clamp(x, lower, upper)

    rule = DampingRule(damping)
    x = clamped(np.asarray(x0, dtype=float))
    if x is None:
        raise ValueError("x0: cannot be clamped onto the feasible set")
    f = residual(x)
    norm = float(np.linalg.norm(f))
    history = [norm]
    steps, stalled = 0, False
    while steps < max_steps and norm > residual_tolerance:
        if should_stop is not None and should_stop():
            break
        jac = jacobian(x)
        basis = (free_directions(x, jac, f) if free_directions is not None
                 else box_free_directions(x, jac, f, lower, upper))
        if basis.shape[1] == 0:  # every direction is held on a bound: a constrained optimum
            stalled = True
            break
        dx = basis @ rule.step(jac @ basis, f)
        x_new = clamped(x + dx)
        if x_new is None:
            rule.reject()
            if rule.damping >= rule.maximum:
                stalled = True
                break
            continue
        steps += 1
        f_new = residual(x_new)
        norm_new = float(np.linalg.norm(f_new))
        if norm_new < norm:
            moved = float(np.linalg.norm(x_new - x))
            gained = norm - norm_new
            x, f, norm = x_new, f_new, norm_new
            history.append(norm)
            rule.accept()
            if moved < step_tolerance or gained < improvement_tolerance:
                stalled = True
                break
        else:
            rule.reject()  # a clamp that undid the step also lands here: shorter steps next
            if float(np.linalg.norm(dx)) < step_tolerance or rule.damping >= rule.maximum:
                stalled = True
                break
    return LmResult(x, f, steps, stalled, rule.damping, history)
