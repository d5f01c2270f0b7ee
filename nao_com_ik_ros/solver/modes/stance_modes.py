"""Solving the planted stances: double support side by side, step stances, single support.

Free-feet stances are the paper's mode's (``paper_mode``). A posture of a planted stance
(``stance_spec``) is a function of u (``stance_postures``): the torso position p, the torso
yaw ψ and the shared ``HipYawPitch`` h. For every u both legs come from the paper's closed
form (eq. 9–14), so soles are parallel to the ground and ankles in place by construction.
The conditions are the COM on target (3) and each foot's yaw on its own (2): 5 equations
for 5 unknowns.

Why planted feet need h: with h = 0 a leg below the torso is Rx(hip roll)·Ry(·)·Rx(ankle
roll), and a flat sole under a torso Rz(ψ)·Ry(θ)·Rx(φ) has the yaw ψ + atan(−tan(φ + hip
roll)·sin θ). With θ ≠ 0 both feet at one yaw force equal hip rolls, a condition on p
that leaves 5 equations for 4 unknowns (p, ψ): a generic COM target has no planted
posture with h = 0 (over 120 random reachable planted targets the best one misses by
0.8 mm median, 3.5 mm at the 95th percentile, a mrad of foot yaw counted as 0.1 mm). With
h free the system is square and has exact solutions (|h| median 0.007 rad, ≤ 0.053). With
θ = 0 the foot yaw equals ψ for any hip roll (the torso not rolled so far that a sole's
total pitch is π: :meth:`StanceModes.free_feet`), so parallel planted feet are the paper's
posture with ψ = 0 and h = 0: such a stance (the node's default) is solved by the paper's
mode itself, postures, warm starts, answers and verdicts alike (over 4,000 random such
requests its verdicts were the planted verdict's, at a sixth of its 95th-percentile time).

A solve iterates on the torso position p only, as the paper's does; each posture looked
at is completed by the (ψ, h) that hold the feet's yaws
(``planted_surface``), so the planted postures are a 3-D surface over p like the paper's:

1. a feasible start: the torso placed by eq. 8 from the nominal bent-knee posture, with
   the legs' response to where the ankles are (``torso_update``); if a
   joint or a leg's reach is violated there (or at the nominal torso position and a few
   heights), Newton steps along the violated constraints' gradients bring it inside, else
   :class:`InfeasibleStanceError` names the field (``other_ankle`` or ``ankle_distance``
   if no posture exists even with the torso upright, else ``other_foot_yaw`` if one exists
   with parallel feet, else ``torso_rpy``); ankles farther apart than the legs can span
   and soles that overlap (``sole_overlap``) are refused from geometry alone. Where
   neither the start nor the nominal torso position is a posture, ``stance_verdict``
   decides first: a stance (or, for the field, its upright or parallel-feet variant) that
   ``stance_mode_feasibility``'s necessary conditions rule out, or whose joint-space samples miss by far, is refused without
   projections; a sampled posture is the start should the projections fail; an
   undecided stance is refused only after projections from its nearest samples and a
   closer look with finer ones;
2. the search of every stance (``search``), the paper's mode's own, on the planted
   postures (``planted_space``: the same methods as the free feet's TorsoSpace, h's limits
   among the constraints): eq. 8 with Broyden's correction while free, the paper's clamp,
   the constrained search where a limit binds, and restarts from the joint-space samples
   of the free-feet stance with the posture's torso yaw and h. It ends at the tolerance
   (converged) or at a constrained optimum (unreachable: the closest feasible posture,
   with the binding joints named).

Every returned posture comes out of the closed form at a u inside every limit, with both
foot yaws within ``YAW_TOLERANCE`` of theirs.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import time
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

import numpy as np

from ...exceptions import InfeasibleStanceError
from ...kinematics.rotations import rpy_entries, yaw_turned
from ..iteration.outer_iteration import OutOfTime, Run
from ..iteration.search import search
from ..iteration.torso_update import placement_for_stance
from ..results.result_types import ComIkResult, Explanation, SolveStatus, outcome_reason
from ..results.stance_results import StanceResult
from ..stances.planted_space import PlantedSpace
from ..stances.planted_surface import PostureSurface
from ..stances.sole_overlap import placement_refusal
from ..stances.stance_postures import StanceEvaluation, StancePostures
from ..stances.stance_spec import StanceSpec
from ..stances.validation import finite_vector, leg_joint_angles, pass_budget, positive
from ..verdicts.stance_mode_feasibility import StanceGeometry
from ..verdicts.stance_verdict import StanceVerdicts, project_from

if TYPE_CHECKING:
    from .paper_mode import PaperMode

_FAR = 1e3


class StanceModes:
    """The planted stances' solves for one solver's settings: ``solver`` the :class:`PaperMode`
    whose model, tolerance, pass budget and fixed HipYawPitch they share."""

    def __init__(self, solver: "PaperMode") -> None:
        self.solver = solver
        self.sm = solver.stance_model
        self.geometry = StanceGeometry(self.sm)  #: proofs that a stance has no posture
        self.verdicts = StanceVerdicts(self.sm, self.geometry)  #: decides a stance before any projection
        self.nominal_h = solver.initial_inverse_jacobian
        #: torso rolls φ with cos(φ + hip roll) > 0 over both legs' hip-roll ranges (see
        #: free_feet); none where the solver's fixed HipYawPitch is not 0
        self._free_rolls = ((max(-0.5 * math.pi - leg.lower[0] for leg in self.sm.legs),
                             min(0.5 * math.pi - leg.upper[0] for leg in self.sm.legs))
                            if solver.hip_yaw_pitch == 0.0 else (0.0, 0.0))
        self.sm.nominal_jacobian = np.linalg.inv(np.reshape(self.nominal_h, (3, 3))).tolist()

    # ------------------------------------------------------------------ public

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float], spec: StanceSpec,
              initial: Any = None, upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None, time_budget: Optional[float] = None,
              started: Optional[float] = None, checkpoint: Optional[Callable[[], None]] = None) -> StanceResult:
        """One solve of the stance ``spec`` (see :meth:`ComIkSolver.solve`)."""
        started = time.perf_counter() if started is None else started
        solver = self.solver
        target = finite_vector("com", com, 3)
        rpy, yaw_given = self._rpy(torso_rpy)
        yaw_targets = spec.foot_yaw_targets
        if self.free_feet(rpy[0], rpy[1], *yaw_targets):  # (its budgets are checked there)
            return self._as_free_feet(started, target, rpy, spec, initial, upper_body, max_iterations, time_budget,
                                      checkpoint)
        budget = solver.max_iterations if max_iterations is None else pass_budget("max_iterations", max_iterations)
        deadline = math.inf if time_budget is None else started + positive("time_budget", time_budget)
        norm = math.hypot(*target)
        goal = target if norm <= _FAR else tuple(v / norm * _FAR for v in target)
        psi0 = rpy[2] if yaw_given else 0.5 * (yaw_targets[0] + yaw_targets[1])
        ps = StancePostures(self.sm, rpy[0], rpy[1], spec.ankles, yaw_targets, self.sm.fixed_moment(upper_body), goal,
                            psi0)
        key = (rpy[0], rpy[1], spec.ankles, yaw_targets)
        # a warm start of a stance this solver solved: (fixed moment, posture, the stance's
        # terms, and H with ∂(ψ, h)/∂p unless that solve's path met a limit) carry over
        warm = getattr(initial, "warm_posture", None)
        warm = warm[2] if warm is not None and warm[0] is self.sm and warm[1] == key else None
        surface = PostureSurface(ps, None if warm is None else warm[2])
        held, h0 = None, None
        if warm is None:
            refusal = placement_refusal(spec, rpy[2], solver.max_ankle_distance, solver.model.version)
            if refusal is not None:
                raise refusal
        else:  # (its stance passed the placement checks when it was solved)
            held = self._held_posture(ps, warm[0], warm[1])
            if warm[3] is not None:
                h0, surface.sensitivity = warm[3]
        p0, guess = self._start(ps, spec, goal, psi0, initial)
        space = PlantedSpace(surface)
        run = Run(space, ps, solver.tolerance, budget, deadline, self.nominal_h if h0 is None else h0,
                  self.nominal_h, checkpoint)
        # a constrained step looks at many postures (up to a millisecond): a deadline is
        # looked at before each, a deadline-free solve's checkpoint likewise
        surface.checkpoint = checkpoint if deadline == math.inf else run.check_deadline
        ev = held or self._feasible_start(surface, p0, guess, spec, rpy)
        space.last = ev
        try:
            search(run, ev)
        except OutOfTime:
            pass  # the best posture so far, not final (run.stalled stays False)
        if initial is not None and run.stalled:
            # as the paper's solver: an unreachable verdict and its posture are the request's
            # alone, the cold solve's with the same pass budget (and no deadline)
            return self.solve(com, torso_rpy, spec, None, upper_body, max_iterations, None, started, checkpoint)
        result = self._result(run, ps, spec, rpy, target)
        # a warm start of this stance takes H and ∂(ψ, h)/∂p on only from a free descent
        descent = (run.h, surface.sensitivity) if run.free else None
        result.warm_posture = (self.sm, key, (ps.fixed_moment, run.best, surface.terms, descent))
        result.solve_time = time.perf_counter() - started
        return result

    def free_feet(self, roll: Any, pitch: Any, yaw_left: Any, yaw_right: Any) -> Any:
        """Whether a planted stance is the free-feet one with the torso at the feet's yaw: no
        torso pitch, parallel feet, HipYawPitch 0, and a torso roll φ with cos(φ + r) > 0 for
        every hip roll r, so that the sole's total pitch atan2(0, cos(φ + r)) is 0, not π (a
        torso turned over would put a foot at the torso's yaw + π). Floats, or arrays of rows."""
        lo, hi = self._free_rolls
        return (pitch == 0.0) & (yaw_left == yaw_right) & (roll > lo) & (roll < hi)

    def _as_free_feet(self, started: float, target: tuple[float, float, float], rpy: tuple[float, float, float],
                      spec: StanceSpec, initial: Any, upper_body: Optional[Mapping[str, float]],
                      max_iterations: Optional[int], time_budget: Optional[float],
                      checkpoint: Optional[Callable[[], None]]) -> StanceResult:
        """A stance :meth:`free_feet` holds for. At h = 0 the sole's total pitch is then 0
        whatever the hip rolls, so each foot's yaw is the torso's: the planted postures are the
        free-feet ones with the torso at the feet's yaw, the paper mode's problem, solved and
        (where there is no posture) decided by it."""
        refusal = placement_refusal(spec, rpy[2], self.solver.max_ankle_distance, self.solver.model.version)
        if refusal is not None:
            raise refusal
        return self.solver.solve_checked(started, target, (rpy[0], 0.0, spec.foot_yaw_targets[0]), spec, initial,
                                         upper_body, max_iterations, time_budget, checkpoint)

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _rpy(torso_rpy: Any) -> tuple[tuple[float, float, float], bool]:
        """(roll, pitch, yaw) and whether a yaw was given: (roll, pitch), or three values
        whose yaw is only the starting guess."""
        try:
            size = len(torso_rpy)
        except TypeError:
            size = 0
        if size == 2:
            roll, pitch = torso_rpy
            if type(roll) is float and type(pitch) is float and math.isfinite(roll + pitch):
                return (roll, pitch, 0.0), False  # the common case, checked without a list
            roll, pitch = finite_vector("torso_rpy", list(torso_rpy) + [0.0], 3)[:2]
            return (roll, pitch, 0.0), False
        return finite_vector("torso_rpy", torso_rpy, 3), True

    def nominal_position(self, ps: StancePostures, psi: float) -> tuple[float, float, float]:
        """The torso with the hips' midpoint above the ankles' at the nominal height, its yaw ψ."""
        return self.solver.nominal_torso_position(rpy_entries(ps.roll, ps.pitch, psi), ps.ankles)

    def _start(self, ps: StancePostures, spec: StanceSpec, goal: Sequence[float], psi0: float,
               initial: Any) -> tuple[tuple[float, float, float], tuple[float, float]]:
        """Starting torso position and (ψ, h) guess."""
        if initial is None:
            # eq. 8 from the nominal posture, with the legs' response to where the ankles are
            r = yaw_turned(ps.r0, math.cos(psi0), math.sin(psi0))
            return placement_for_stance(r, self.sm.nominal_com_in_torso, self.sm.nominal_ankles, self.nominal_h,
                                        ps.ankles, goal), (psi0, 0.0)
        if isinstance(initial, ComIkResult):
            psi = float(initial.torso_rpy[2])
            hyp = float(initial.joint_positions["LHipYawPitch"])
            return tuple(float(v) for v in initial.torso_position), (psi, hyp)
        q = leg_joint_angles(initial)
        hyp = q.get("LHipYawPitch", 0.0)
        q["LHipYawPitch"] = q["RHipYawPitch"] = hyp
        return self.solver.torso_on_support(q, spec, ps.rotation(psi0)), (psi0, hyp)

    def _held_posture(self, ps: StancePostures, fixed: tuple, ev: StanceEvaluation) -> StanceEvaluation:
        """A warm start's posture ``ev``, the previous solve's of this stance with the fixed
        moment ``fixed``, for the first pass: the legs depend on the stance and the torso
        alone, the COM on the upper body too, moved here by R·Δ(fixed moment)/M."""
        if fixed != ps.fixed_moment:
            r = yaw_turned(ps.r0, math.cos(ev.psi), math.sin(ev.psi))
            shift = self.sm.space.com_offset(r, [a - b for a, b in zip(ps.fixed_moment, fixed)])
            ev = dataclasses.replace(ev, com=tuple(c + d for c, d in zip(ev.com, shift)))
        return ev

    def _feasible_start(self, surface: PostureSurface, p0: tuple[float, float, float], guess: tuple[float, float],
                        spec: StanceSpec, rpy: tuple[float, float, float]) -> StanceEvaluation:
        ps = surface.ps
        ev = surface.at(p0, guess=guess)
        if ev.feasible:
            return ev
        binding = ev.binding
        # far from any posture (a leg out of reach, or the yaws not holdable there): no start
        # for the projections; start again at the nominal torso position
        within = ev.violation != math.inf and ev.legs[0].reach_excess <= 0.0 and ev.legs[1].reach_excess <= 0.0
        nominal = self.nominal_position(ps, guess[0])
        tries = [ev] if within else []
        tries.append(surface.at(nominal, guess=guess))
        witness, near = None, ()
        verdicts = self.verdicts
        if not tries[-1].feasible:
            # the stance in doubt: decided from the geometry where it can be (stance_verdict):
            # a refusal needs no projections, a witness is the start they may fail to find
            verdict = verdicts.decide(ps)
            if verdict.impossible is not None:
                raise self._infeasible(ps, spec, rpy, f"{verdict.impossible}; binding at the start: {binding}")
            witness, near = verdict.posture, verdict.near
        heights = (surface.at((nominal[0], nominal[1], nominal[2] + dz), guess=guess) for dz in (-0.02, -0.04, 0.015))
        for start in itertools.chain(tries, heights):  # the other heights only where these fail
            found = self.project(surface, start)
            if found is not None:
                return found
        if witness is not None:
            return witness
        if near:  # undecided: a closer look, from the samples nearest to fitting, then finer ones
            found = project_from(self.project, surface, near)
            if found is None:
                found, closer = verdicts.closer_look(ps)
                found = found or project_from(self.project, surface, closer)
            if found is not None:
                return found
        raise self._infeasible(ps, spec, rpy, f"binding: {binding}")

    def _infeasible(self, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float],
                    why: str) -> InfeasibleStanceError:
        """The error for a stance without posture, naming the field :meth:`_blame` picks."""
        return InfeasibleStanceError(self._blame(ps, spec, rpy), spec.no_posture(rpy, why))

    def _blame(self, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float]) -> str:
        """Which input makes the stance impossible: the other ankle's place (or the ankle
        distance) if it is impossible even with the torso upright, else the other foot's
        yaw if a planted stance with parallel feet exists, else the torso orientation."""
        def possible(roll: float, pitch: float, yaws: tuple[float, float]) -> bool:
            trial = StancePostures(self.sm, roll, pitch, spec.ankles, yaws, ps.fixed_moment, ps.target)
            surface = PostureSurface(trial)
            nominal = self.nominal_position(trial, 0.5 * (yaws[0] + yaws[1]))
            guess = (0.5 * (yaws[0] + yaws[1]), 0.0)
            starts = []
            for dz in (0.0, -0.02, -0.04):  # one at a time: the first is usually a posture
                starts.append(surface.at((nominal[0], nominal[1], nominal[2] + dz), guess=guess))
                if starts[-1].feasible:
                    return True
            # the field is a hint, not a verdict: the quick checks, then the projections as ever
            verdict = self.verdicts.decide(trial, quick=True)
            if verdict.posture is not None or verdict.impossible is not None:
                return verdict.posture is not None
            return any(start.violation != math.inf and self.project(surface, start) is not None for start in starts)

        if not possible(0.0, 0.0, (0.0, 0.0)):
            return spec.ankle_field
        if spec.other_foot_yaw != 0.0 and possible(rpy[0], rpy[1], (0.0, 0.0)):
            return "other_foot_yaw"
        return "torso_rpy"

    @staticmethod
    def project(surface: PostureSurface, ev: StanceEvaluation, steps: int = 8) -> Optional[StanceEvaluation]:
        """Newton steps (least norm) onto g = −margin for the violated or binding
        constraints, the gradients taken afresh at every step (``PlantedSpace.project``);
        None if that fails."""
        return PlantedSpace(surface).project(ev, steps)

    # ------------------------------------------------------------------ results

    def _result(self, run: Run, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float],
                target: tuple[float, ...]) -> StanceResult:
        best = run.best
        error = math.dist(best.com, target)
        status = (SolveStatus.CONVERGED if error <= run.tolerance else
                  SolveStatus.UNREACHABLE if run.stalled else SolveStatus.MAX_ITERATIONS)
        joints = ps.joint_positions(best)
        solved_rpy = (rpy[0], rpy[1], best.psi)
        solver = self.solver

        def explain() -> Explanation:
            bindings = run.space.bindings(best, status is SolveStatus.UNREACHABLE)
            described = "; ".join(solver.describe_binding(b, joints) for b in bindings)
            return Explanation(reason=outcome_reason(status, error, run.passes, described), foot_yaw=best.yaw,
                               binding_joint=bindings[0] if bindings else None,
                               error_history=[math.dist(c, target) for c in run.history])  # after each pass

        return StanceResult(
            status=status, joint_positions=joints, com_error=error, com=np.array(best.com),
            iterations=run.passes, torso_position=np.array(best.p), target=np.array(target),
            torso_rpy=solved_rpy, ankle_distance=spec.ankle_distance, model=solver.model.version,
            _explain=explain, inverse_jacobian=self.nominal_h,
            feet=spec.feet, support=spec.support, other_ankle=spec.other_ankle,
            other_foot_yaw=spec.other_foot_yaw,
            ankles=spec.ankles, bearing=spec.bearing)

