"""The solver's unknown, the torso position p in W, and the set of p the legs allow.

For a fixed torso orientation and two ankles anywhere in W (a :class:`Stance`: the paper's
(0, 0, 0) and (0, −d, 0), a step stance, a swing foot lifted), every p gives one posture
by the closed-form legs (``leg_kinematics``, eq. 9–14): soles flat
and ankles in place by construction. The posture is *feasible* when each leg reaches its
ankle and its ten joint angles are inside their limits; these are the 22 constraints
g(p) ≤ 0, in this order:

    g[0:10]  = angle − upper   (left leg's five joints, then the right's; rad)
    g[10:20] = lower − angle   (rad)
    g[20:22] = reach excess    (hip–ankle distance − thigh − tibia; m)

The whole-body COM is X_c(p) = p + R·(fixed moment)/M + Σ leg moments/M, nearly affine in
p (∂X_c/∂p ≈ 0.8·I on NAO). :class:`TorsoSpace` evaluates postures, COMs and constraints
at a p, linearises them, and brings points back into the feasible set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Collection, NamedTuple, Optional, Sequence

import numpy as np

from ..numerics.small_systems import solve_small as _solve_small
from ..legs.leg_derivatives import scalar_leg_gradients
from ..legs.leg_linearisation import linearise_legs, smooth_limits
from ..legs.leg_kinematics import LegBodies, LegFrame, LegSolution, leg_frame, scalar_leg_solver

Vector = tuple[float, float, float]

CONSTRAINT_COUNT = 22
LIMIT_MARGIN = 1e-9  #: rad kept inside a bound after a correction, so outputs never touch it
REACH_MARGIN = 1e-10  #: m kept inside full stretch after a correction
BINDING_TOLERANCE = 1e-4  #: rad (or 0.1 mm of reach) within which a constraint binds in a result
PROBE_STEP = 1e-6  #: m, forward-difference step of the batch's linearisation and clamp
_FAR_OUT = 1e-4  #: m out of reach beyond which a correction restores the reach alone


@dataclass(slots=True)
class Stance:
    """Everything fixed during one solve: the two legs' frames and the COM's constant part."""

    r: tuple[float, ...]  #: torso orientation T→W, row-major
    frames: tuple[LegFrame, LegFrame]
    com_offset: Vector  #: R·(moment of bodies fixed to the torso)/M
    target: Vector

    @property
    def rotation(self) -> np.ndarray:
        return np.array(self.r).reshape(3, 3)


@dataclass(slots=True)
class Evaluation:
    """The legs solved at one torso position, and their largest constraint violation."""

    p: Vector
    legs: tuple[LegSolution, LegSolution]
    violation: float  #: largest violation (rad, or m of reach); ≤ 0 when feasible
    binding: tuple[int, int, int]  #: (leg, joint index or -1 for reach, +1 upper / −1 lower)
    g: Optional[list] = None  #: :meth:`TorsoSpace.values` here, once worked out

    @property
    def feasible(self) -> bool:
        return self.violation <= 0.0


class Linearisation(NamedTuple):
    """First-order model at a feasible p: X_c(p + δ) ≈ com + J·δ, g(p + δ) ≈ g + G·δ.
    Plain lists: the search that uses it works on three unknowns."""

    com: Vector  #: m
    jacobian: list[list[float]]  #: (3, 3) ∂X_c/∂p, by rows
    values: list[float]  #: (22,) g(p)
    gradients: list[list[float]]  #: (22, 3) ∂g/∂p, by rows
    #: a leg is at full stretch (see :meth:`TorsoSpace.linearise`)
    stretched: bool


class TorsoSpace:
    """Postures, COM and constraints as functions of the torso position, for one model."""

    def __init__(self, legs: tuple[LegBodies, LegBodies], hyp_transposed: tuple, hips_in_pelvis: tuple,
                 total_mass: float) -> None:
        self.legs = legs
        #: ``solve_leg`` on floats per leg, its constants bound once (the same result to the bit)
        self.leg_solvers = (scalar_leg_solver(legs[0]), scalar_leg_solver(legs[1]))
        self.leg_gradients = (scalar_leg_gradients(legs[0]), scalar_leg_gradients(legs[1]))
        self._hyp_transposed = hyp_transposed
        self._hips_in_pelvis = hips_in_pelvis
        self.inverse_mass = 1.0 / total_mass
        self.lower = legs[0].lower + legs[1].lower
        self.upper = legs[0].upper + legs[1].upper
        self.names = legs[0].names + legs[1].names
        self._lower_slack = tuple(v + BINDING_TOLERANCE for v in self.lower)
        self._upper_slack = tuple(v - BINDING_TOLERANCE for v in self.upper)
        self.sample_cache: dict = {}  #: per stance, ``stance_feasibility``'s joint-space samples
        self._margin_list = [LIMIT_MARGIN] * 20 + [REACH_MARGIN] * 2
        #: kept inside each bound by a constrained step (``active_set``)
        self.search_margins = [2.0 * m for m in self._margin_list]
        self._margins = np.array(self._margin_list)

    # ------------------------------------------------------------------ one posture

    def stance(self, target: Sequence[float], r: tuple[float, ...], ankles: tuple[Vector, Vector],
               fixed_moment: Sequence[float]) -> Stance:
        """The constants of one solve: torso rotation ``r`` (T→W, 9 entries), the (left,
        right) ``ankles`` in W (m), ``fixed_moment`` Σ m·r of the bodies moving with the torso
        (kg·m, T)."""
        frames = (leg_frame(r, ankles[0], self._hyp_transposed[0], self._hips_in_pelvis[0]),
                  leg_frame(r, ankles[1], self._hyp_transposed[1], self._hips_in_pelvis[1]))
        return Stance(r, frames, self.com_offset(r, fixed_moment), tuple(target))

    def com_offset(self, r: tuple[float, ...], fixed_moment: Sequence[float]) -> Vector:
        """R·(fixed moment)/M: the COM's part that moves with the torso (m, W)."""
        k = self.inverse_mass
        fx, fy, fz = (float(v) * k for v in fixed_moment)
        return (r[0] * fx + r[1] * fy + r[2] * fz, r[3] * fx + r[4] * fy + r[5] * fz,
                r[6] * fx + r[7] * fy + r[8] * fz)

    def legs_at(self, stance: Stance, p: Vector) -> tuple[LegSolution, LegSolution]:
        px, py, pz = p
        frames, (left, right) = stance.frames, self.leg_solvers
        return left(frames[0], px, py, pz), right(frames[1], px, py, pz)

    def com(self, stance: Stance, ev: Evaluation) -> Vector:
        """Whole-body COM in W: X_c = p + R·(fixed moment)/M + Σ leg moments/M."""
        (lx, ly, lz), (rx, ry, rz) = ev.legs[0].moment, ev.legs[1].moment
        (px, py, pz), (ox, oy, oz), k = ev.p, stance.com_offset, self.inverse_mass
        return (px + ox + (lx + rx) * k, py + oy + (ly + ry) * k, pz + oz + (lz + rz) * k)

    def evaluate(self, stance: Stance, p: Vector, near: Optional[Evaluation] = None) -> Evaluation:
        """The posture at p (``near``, a posture nearby, is of no use here: the legs are closed form)."""
        return self.evaluate_at(stance.frames, p)

    def evaluate_at(self, frames: tuple[LegFrame, LegFrame], p: Vector) -> Evaluation:
        """Both legs in closed form for the torso at p and the legs' ``frames`` (any two
        ankles, any torso rotation and ``HipYawPitch``), and the largest violation."""
        px, py, pz = p
        solve_left, solve_right = self.leg_solvers
        legs = left, right = solve_left(frames[0], px, py, pz), solve_right(frames[1], px, py, pz)
        lo, hi = self.lower, self.upper
        if (left.reach_excess <= 0.0 and right.reach_excess <= 0.0
                and lo[0] <= left[0] <= hi[0] and lo[1] <= left[1] <= hi[1]
                and lo[2] <= left[2] <= hi[2] and lo[3] <= left[3] <= hi[3]
                and lo[4] <= left[4] <= hi[4] and lo[5] <= right[0] <= hi[5]
                and lo[6] <= right[1] <= hi[6] and lo[7] <= right[2] <= hi[7]
                and lo[8] <= right[3] <= hi[8] and lo[9] <= right[4] <= hi[9]):
            return Evaluation(p, legs, -1.0, (0, 0, 0))  # the common case, checked flat
        worst, binding = -math.inf, (0, 0, 0)
        for i, (leg, sol) in enumerate(zip(self.legs, legs)):
            if sol.reach_excess > 0.0:  # out of reach: the angles mean nothing, reach first
                return Evaluation(p, legs, sol.reach_excess, (i, -1, 1))
            for j in range(5):
                over = sol[j] - leg.upper[j]
                if over > worst:
                    worst, binding = over, (i, j, 1)
                under = leg.lower[j] - sol[j]
                if under > worst:
                    worst, binding = under, (i, j, -1)
        return Evaluation(p, legs, worst, binding)

    def values(self, ev: Evaluation) -> list[float]:
        """g(p) of the module doc, > 0 where violated, the pitch limits in the form that stays
        smooth at full stretch (``leg_linearisation``; what :meth:`linearise` differentiates)."""
        if ev.g is None:
            ev.g = smooth_limits(self.legs, ev.legs)
        return ev.g

    # ------------------------------------------------------------------ first-order model

    def linearise(self, stance: Stance, ev: Evaluation,
                  nominal_jacobian: Optional[np.ndarray] = None) -> Linearisation:
        """COM, constraints and their gradients at a feasible p, in closed form
        (``leg_linearisation``; at full stretch the COM's response along the reach sphere's
        normal is ``nominal_jacobian``'s)."""
        jac, rows, stretched, _, _ = linearise_legs(self.leg_gradients, stance.frames, ev.p, ev.legs,
                                                 self.inverse_mass, nominal_jacobian)
        return Linearisation(self.com(stance, ev), jac, list(self.values(ev)), rows, stretched)

    def correct(self, stance: Stance, ev: Evaluation, gradients: list[list[float]],
                steps: int = 5) -> Optional[Evaluation]:
        """A point just outside the feasible set brought back in (:func:`correct_point`)."""
        return correct_point(self, stance, ev, gradients, steps)

    def newton_step(self, stance: Stance, ev: Evaluation,
                    gradients: Optional[list[list[float]]] = None) -> Optional[Evaluation]:
        """One least-norm Newton step from an infeasible ``ev`` onto g = −margin for every
        violated or binding constraint (at most the three most violated; a leg far out of
        reach alone), along ``gradients`` (22, 3; None: taken afresh here) and the reach
        spheres' exact normals; None where the step is undefined."""
        margins = self._margin_list
        g = self.values(ev)
        picked = constraints_to_restore(g, margins)
        if gradients is None:  # fresh, for the legs of the picked constraints only
            gradients = self._gradients(stance, ev, {(i % 10) // 5 for i in picked if i < 20})
        step = least_norm_step(g, margins, picked, [self._reach_normal(stance, ev.p, i - 20) if i >= 20
                                                    else gradients[i] for i in picked])
        if step is None:
            return None
        p = ev.p
        return self.evaluate(stance, (p[0] - step[0], p[1] - step[1], p[2] - step[2]))

    @staticmethod
    def _reach_normal(stance: Stance, p: Vector, leg: int) -> list[float]:
        """∂(reach excess)/∂p: the hip–ankle distance is ‖p − c‖, c = Mᵀ·q the torso
        position that would put the hip on the ankle."""
        m, q = stance.frames[leg].m, stance.frames[leg].q
        u = [p[k] - (m[k] * q[0] + m[3 + k] * q[1] + m[6 + k] * q[2]) for k in range(3)]
        length = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) or 1.0
        return [u[0] / length, u[1] / length, u[2] / length]

    def project(self, stance: Stance, p: Vector, steps: int = 12) -> Optional[Evaluation]:
        """Clamp any torso position onto the feasible set: :meth:`newton_step`s along the
        constraints' gradients taken afresh at every step; None if that fails. A leg far
        out of reach is brought back first."""
        return project_point(self, stance, self.evaluate(stance, p), steps)

    def _gradients(self, stance: Stance, ev: Evaluation, legs: Collection[int] = (0, 1)) -> list[list[float]]:
        """∂g/∂p at any p in closed form (``leg_derivatives``): (22, 3), by rows; those of
        legs not in ``legs`` left empty."""
        out: list[list[float]] = [[]] * CONSTRAINT_COUNT
        for leg in legs:
            up, lo, normal, _, _ = self.leg_gradients[leg](stance.frames[leg], ev.p, ev.legs[leg], False)
            out[5 * leg:5 * leg + 5], out[10 + 5 * leg:15 + 5 * leg], out[20 + leg] = up, lo, normal
        return out

    def retract(self, stance: Stance, anchor: Evaluation, p: Vector, tolerance: float = 1e-9) -> Evaluation:
        """p if feasible, else the last feasible point on the segment from the feasible
        ``anchor`` to p (bisection to ``tolerance``, m)."""
        return retract(self, stance, anchor, p, tolerance)

    def sampling_stance(self, stance: Stance, ev: Evaluation) -> tuple["TorsoSpace", Stance]:
        """The free-feet stance whose joint-space samples seed a restart: this one."""
        return self, stance

    # ------------------------------------------------------------------ naming

    def binding_name(self, binding: tuple[int, int, int]) -> str:
        leg, joint, _ = binding
        return self.legs[leg].side + "Leg" if joint < 0 else self.legs[leg].names[joint]

    def bindings(self, ev: Evaluation, at_least_one: bool = False,
                 more: Sequence[tuple[float, str]] = ()) -> list[str]:
        """Names of the constraints binding at a feasible point (slack below tolerance),
        tightest first: joints, or "LLeg"/"RLeg" for a leg at full stretch (reach slack in m
        counts as rad over a 0.1 m lever). ``at_least_one``: the tightest even if slack.
        ``more``: (slack, name) of further constraints (a planted stance's ``HipYawPitch``)."""
        left, right = ev.legs
        angles = left[:5] + right[:5]
        reach = (-left.reach_excess / 0.1, -right.reach_excess / 0.1)
        lo, hi = self._lower_slack, self._upper_slack
        if (not at_least_one and reach[0] >= BINDING_TOLERANCE and reach[1] >= BINDING_TOLERANCE
                and all(lo[j] <= angles[j] <= hi[j] for j in range(10))
                and all(room >= BINDING_TOLERANCE for room, _ in more)):
            return []  # the common case: nothing near a limit
        lo, hi = self.lower, self.upper
        rooms = [min(hi[j] - a, a - lo[j]) for j, a in enumerate(angles)]
        slack = sorted(list(zip(rooms, self.names)) + [(reach[0], "LLeg"), (reach[1], "RLeg")] + list(more))
        binding = [name for room, name in slack if room < BINDING_TOLERANCE]
        return binding or ([slack[0][1]] if at_least_one else [])


def retract(space, stance, anchor, p: Sequence[float], tolerance: float = 1e-9):
    """p if feasible in ``space`` (TorsoSpace, or the planted postures' PlantedSpace), else
    the last feasible point on the segment from the feasible ``anchor`` to p (bisection to
    ``tolerance``, m)."""
    ev = space.evaluate(stance, p, near=anchor)
    if ev.feasible:
        return ev
    a, step = anchor.p, (p[0] - anchor.p[0], p[1] - anchor.p[1], p[2] - anchor.p[2])
    length = math.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2)
    inside, outside, best = 0.0, 1.0, anchor
    while (outside - inside) * length > tolerance:
        mid = 0.5 * (inside + outside)
        ev = space.evaluate(stance, (a[0] + mid * step[0], a[1] + mid * step[1], a[2] + mid * step[2]), near=best)
        if ev.feasible:
            inside, best = mid, ev
        else:
            outside = mid
    return best


def constraints_to_restore(g: Sequence[float], margins: Sequence[float]) -> list[int]:
    """The constraints a step back into the feasible set aims at: every violated or binding
    one (g > −2·margin), at most the three most violated (three planes meet in a point); a
    leg far out of reach alone (the angles mean nothing there). g[20:22] are the reaches."""
    if g[20] > _FAR_OUT or g[21] > _FAR_OUT:
        return [i for i in (20, 21) if g[i] > 0.0]
    near = [(-g[i], i) for i in range(len(g)) if g[i] > -2.0 * margins[i]]
    return [i for _, i in sorted(near)[:3]]


def least_norm_step(g: Sequence[float], margins: Sequence[float], picked: list[int],
                    rows: list[Sequence[float]]) -> Optional[list[float]]:
    """The least-norm step δ with rowsᵀ·δ = g + margin for the ``picked`` constraints (their
    gradient ``rows``): the torso moves by −δ. Where their normals are nearly parallel (a
    pitch limit meeting the reach sphere at full stretch), the most violated one alone;
    None where the step is undefined."""
    gram = [[r[0] * q[0] + r[1] * q[1] + r[2] * q[2] for q in rows] for r in rows]
    mu = _solve_small(gram, [g[i] + margins[i] for i in picked])
    if mu is None:
        picked, rows = picked[:1], rows[:1]
        mu = _solve_small([[rows[0][0] ** 2 + rows[0][1] ** 2 + rows[0][2] ** 2]], [g[picked[0]] + margins[picked[0]]])
        if mu is None:
            return None
    step = [sum(m * r[k] for m, r in zip(mu, rows)) for k in range(3)]
    return step if all(math.isfinite(v) for v in step) else None


def correct_point(space, stance, ev, gradients: list[list[float]], steps: int):
    """``space``'s (TorsoSpace or PlantedSpace) point ``ev`` just outside the feasible set
    brought back in: ``steps`` Newton steps along the ``gradients`` of a nearby point (a
    chord method), then one along gradients taken where it has got to (the chord converges
    only linearly; the fresh step saves the searches' bisection one time in five); None if
    that fails."""
    for k in range(steps + 1):
        if ev.feasible:
            return ev
        if ev.violation == math.inf:
            return None
        ev = space.newton_step(stance, ev, gradients if k < steps else None)
        if ev is None:
            return None
    return ev if ev.feasible else None


def project_point(space, stance, ev, steps: int):
    """``space``'s point ``ev`` clamped onto the feasible set: Newton steps along gradients
    taken afresh at every step; None if that fails."""
    for _ in range(steps):
        if ev.feasible:
            return ev
        if ev.violation == math.inf or not all(math.isfinite(v) for v in ev.p):
            return None
        ev = space.newton_step(stance, ev)
        if ev is None:
            return None
    return ev if ev.feasible else None
