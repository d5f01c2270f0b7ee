"""Solving the stance modes: planted feet, step stances, single support.

A posture of a stance (``stance_spec``) is a function of u (``stance_postures``): the
torso position p and, in planted mode, also the torso yaw ψ and the shared
``HipYawPitch`` h. For every u both legs come from the paper's closed form (eq. 9–14), so
soles are parallel to the ground and ankles in place by construction. The conditions are
the COM on target (3) and, planted, each foot's yaw on its own (2): 5 equations for 5
unknowns, or 3 for 3 with free feet.

Why planted feet need h: with h = 0 a leg below the torso is Rx(hip roll)·Ry(·)·Rx(ankle
roll), and a flat sole under a torso Rz(ψ)·Ry(θ)·Rx(φ) has the yaw ψ + atan(−tan(φ + hip
roll)·sin θ). With θ ≠ 0 both feet at one yaw force equal hip rolls, a condition on p
that leaves 5 equations for 4 unknowns (p, ψ): a generic COM target has no planted
posture with h = 0 (over 120 random reachable planted targets the best one misses by
0.8 mm median, 3.5 mm at the 95th percentile, a mrad of foot yaw counted as 0.1 mm). With
h free the system is square and has exact solutions (|h| median 0.007 rad, ≤ 0.053). With
θ = 0 the foot yaw equals ψ for any hip roll, so parallel planted feet are the paper's
posture with ψ = 0 and h = 0.

A solve iterates on the torso position p only, as the paper's does; in planted mode each
posture looked at is completed by the (ψ, h) that hold the feet's yaws
(``planted_surface``), so the planted postures are a 3-D surface over p like the paper's:

1. a feasible start: the torso placed by eq. 8 from the nominal bent-knee posture; if a
   joint or a leg's reach is violated there (or at the nominal torso position and a few
   heights), Newton steps along the violated constraints' gradients bring it inside, else
   :class:`InfeasibleStanceError` names the field (``other_ankle`` or ``ankle_distance``
   if no posture exists even with the torso upright, else ``other_foot_yaw`` if one exists
   with parallel feet, else ``torso_rpy``); ankles farther apart than the legs can span
   are refused from geometry alone. Where neither the start nor the nominal torso
   position is a posture, ``stance_verdict`` decides first: a stance (or, for the field,
   its upright or parallel-feet variant) that ``stance_mode_feasibility``'s necessary
   conditions rule out, or whose joint-space samples miss by far, is refused without
   projections; a sampled posture is the start should the projections fail; an
   undecided stance is refused only after projections from its nearest samples and a
   closer look with finer ones;
2. the free descent: p ← p + H·(X_tc − X_c) (eq. 8), H ≈ (∂X_c/∂p)⁻¹ from the model at a
   nominal stance, refined by Broyden's update after every pass;
3. where a step would leave the feasible set or stops lowering the error, the constrained
   search (its model and steps in ``stance_steps``): linearise the COM and the constraints
   g(p) ≤ 0 (forward differences), take
   section 2's damped least-squares step within the linearised limits (a small
   active-set QP), pull the result back onto the limits along the linearised constraints
   (the paper's clamp, generalised), and keep it only if the error falls (else halve it).
   It ends at the tolerance (converged) or at a constrained optimum (unreachable: the
   closest feasible posture, with the binding joints named).

Every returned posture comes out of the closed form at a u inside every limit, with (in
planted mode) both foot yaws within ``YAW_TOLERANCE`` of theirs.
"""
from __future__ import annotations

import math
import time
import weakref
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

import numpy as np

from ..exceptions import InfeasibleStanceError, InvalidInputError
from ..kinematics.forward_kinematics import body_poses
from ..kinematics.rotations import rpy_entries
from ..model import LEG_JOINT_NAMES, UPPER_BODY_JOINT_NAMES
from .planted_surface import PostureSurface
from .results import ComIkResult, Explanation, SolveStatus
from .stance_postures import StanceEvaluation, StanceModel, StancePostures
from .stance_results import StanceResult, as_paper_result
from .stance_mode_feasibility import StanceGeometry
from .stance_spec import StanceSpec, stance_spec
from .stance_steps import LIMIT_MARGIN, Linearisation, qp_step, restore_step
from .stance_verdict import StanceVerdicts, project_from
from .torso_update import placement_for_fixed_com
from .validation import finite_vector, leg_joint_angles, positive

if TYPE_CHECKING:
    from .com_ik_solver import ComIkSolver

BINDING_TOLERANCE = 1e-4  #: rad (or 0.1 mm of reach) within which a constraint binds
STEP_TOLERANCE = 1e-7  #: a constrained step shorter than this: an optimum
GAIN_TOLERANCE = 1e-6  #: m: a kept constrained step gaining less than this ends the search
CRAWL_GAIN, _CRAWL_STEPS = 1e-4, 6  #: m over kept steps: a search gaining less has ended
DAMPING = 1e-6  #: λ of section 2's step, relative to tr(AᵀA)/3
_FAR = 1e3
_HALVINGS = 5
_CLAMP_STEPS = 4  #: least-norm steps back onto the linearised limits per trial step


class _OutOfTime(Exception):
    """A run's deadline passed in the middle of a pass: the best posture so far stands
    (``max_iterations``), as when it passes between two."""


class _Run:
    """Iteration state of one stance solve."""

    def __init__(self, surface: PostureSurface, tolerance: float, budget: int, deadline: float,
                 checkpoint: Optional[Callable[[], None]] = None) -> None:
        self.surface, self.ps = surface, surface.ps
        self.tolerance, self.budget, self.deadline = tolerance, budget, deadline
        # called between passes (ComIkSolver.solve); a run with a deadline is bounded by it.
        # Also at each posture looked at: a constrained step here takes up to a millisecond,
        # so there a deadline, once a posture is held, ends the run (see _OutOfTime)
        if deadline == math.inf:
            self.checkpoint = surface.checkpoint = checkpoint
        else:
            self.checkpoint, surface.checkpoint = None, self._check_deadline
        self.passes = 0
        self.best: Optional[StanceEvaluation] = None
        self.best_error = math.inf
        self.history: list[float] = []
        self.stalled = False
        self.h: Optional[tuple[float, ...]] = None
        self.state: Optional[tuple] = None  #: (stance key, H, chord) for a warm start

    def _check_deadline(self) -> None:
        if self.best is not None and time.perf_counter() > self.deadline:
            raise _OutOfTime

    def out_of_budget(self) -> bool:
        if self.passes >= self.budget or (self.deadline != math.inf and time.perf_counter() > self.deadline):
            return True
        if self.checkpoint is not None:
            self.checkpoint()
        return False

    def record(self, ev: StanceEvaluation) -> float:
        """Count a pass at a feasible posture; returns its COM error."""
        self.passes += 1
        error = self.ps.com_error(ev)
        if error < self.best_error:
            self.best, self.best_error = ev, error
        self.history.append(self.best_error)
        return error


def _matvec(h: tuple[float, ...], v: Sequence[float]) -> tuple[float, float, float]:
    return (h[0] * v[0] + h[1] * v[1] + h[2] * v[2], h[3] * v[0] + h[4] * v[1] + h[5] * v[2],
            h[6] * v[0] + h[7] * v[1] + h[8] * v[2])


def _broyden(h: tuple[float, ...], dp: Sequence[float], dc: Sequence[float]) -> tuple[float, ...]:
    """Broyden's good update of H ≈ (∂X_c/∂p)⁻¹ (as ``torso_update``), skipped when degenerate."""
    hdc = _matvec(h, dc)
    u = (dp[0] - hdc[0], dp[1] - hdc[1], dp[2] - hdc[2])
    w = (dp[0] * h[0] + dp[1] * h[3] + dp[2] * h[6], dp[0] * h[1] + dp[1] * h[4] + dp[2] * h[7],
         dp[0] * h[2] + dp[1] * h[5] + dp[2] * h[8])
    denom = dp[0] * hdc[0] + dp[1] * hdc[1] + dp[2] * hdc[2]
    if not abs(denom) > 1e-3 * (dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]):
        return h
    k = 1.0 / denom
    out = tuple(h[3 * i + j] + u[i] * w[j] * k for i in range(3) for j in range(3))
    return out if max(abs(v) for v in out) < 5.0 else h


class StanceModes:
    """The stance-mode solves of one :class:`ComIkSolver` (its model, tolerance, budget)."""

    def __init__(self, solver: "ComIkSolver") -> None:
        self.solver = solver
        self.sm = StanceModel(solver.model)
        self.geometry = StanceGeometry(self.sm)  #: proofs that a stance has no posture
        self.verdicts = StanceVerdicts(self.sm, self.geometry)  #: decides a stance before any projection
        self._nominal_h = self._nominal_inverse_jacobian()

    # ------------------------------------------------------------------ public

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float], spec: StanceSpec,
              initial: Any = None, upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None, time_budget: Optional[float] = None,
              started: Optional[float] = None, checkpoint: Optional[Callable[[], None]] = None) -> StanceResult:
        """One solve of the stance ``spec`` (see :meth:`ComIkSolver.solve`)."""
        started = time.perf_counter() if started is None else started
        solver = self.solver
        target = finite_vector("com", com, 3)
        planted = spec.feet == "planted"
        rpy, yaw_given = self._rpy(torso_rpy, planted)
        budget = solver.max_iterations if max_iterations is None else _budget(max_iterations)
        deadline = math.inf if time_budget is None else started + positive("time_budget", time_budget)
        if upper_body:
            _check_upper_body(upper_body)
        norm = math.hypot(*target)
        goal = target if norm <= _FAR else tuple(v / norm * _FAR for v in target)
        yaw_targets = spec.foot_yaw_targets
        psi0 = rpy[2] if (not planted or yaw_given) else 0.5 * (yaw_targets[0] + yaw_targets[1])
        hyp0 = solver.hip_yaw_pitch
        ps = StancePostures(self.sm, rpy[0], rpy[1], spec.ankles, planted, rpy[2] if not planted else psi0,
                            hyp0 if not planted else 0.0, yaw_targets, self.sm.fixed_moment(upper_body), goal)
        surface = PostureSurface(ps)
        legs = solver.model.legs
        span = 2.0 * (abs(legs.hip_offset_y) + legs.thigh_length + legs.tibia_length)
        if math.dist(*spec.ankles) > span:  # decided from geometry alone: no torso reaches both
            field = "ankle_distance" if spec.support == "double" and spec.other_ankle[0] == 0.0 else "other_ankle"
            raise InfeasibleStanceError(
                field, f"the ankles are {math.dist(*spec.ankles):.4f} m apart, more than the legs can ever "
                f"span ({span:.4f} m: both straight out sideways)")
        key = (planted, rpy[0], rpy[1], spec.ankles, yaw_targets)
        p0, guess, h0 = self._start(ps, goal, psi0, initial)
        chord = None
        if h0 is not None:  # a warm start of the same stance: its H and chord carry over
            if h0[0] == key:
                h0, chord = h0[1], h0[2]
            else:
                h0 = None
        if chord is not None:
            surface.chord = chord
        run = _Run(surface, solver.tolerance, budget, deadline, checkpoint)
        ev = self._feasible_start(surface, p0, guess, spec, rpy, calibrate=chord is None)
        try:
            self._descend(run, ev, h0)
        except _OutOfTime:
            pass  # the best posture so far, not final (run.stalled stays False)
        run.state = (key, run.h, surface.chord) if run.h is not None else None
        if initial is not None and run.stalled:
            # as the paper's solver: an unreachable verdict and its posture are the request's
            # alone, the cold solve's with the same pass budget (and no deadline)
            return self.solve(com, torso_rpy, spec, None, upper_body, max_iterations, None, started, checkpoint)
        result = self._result(run, ps, spec, rpy, target)
        result.solve_time = time.perf_counter() - started
        return result

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _rpy(torso_rpy: Any, planted: bool) -> tuple[tuple[float, float, float], bool]:
        """(roll, pitch, yaw) and whether a yaw was given: planted mode takes (roll, pitch),
        or three values whose yaw is only the starting guess."""
        if planted:
            try:
                size = len(torso_rpy)
            except TypeError:
                size = 0
            if size == 2:
                roll, pitch = finite_vector("torso_rpy", list(torso_rpy) + [0.0], 3)[:2]
                return (roll, pitch, 0.0), False
        return finite_vector("torso_rpy", torso_rpy, 3), True

    def _nominal_inverse_jacobian(self) -> tuple[float, ...]:
        """(∂X_c/∂p)⁻¹ by central differences at the nominal upright stance."""
        ps = StancePostures(self.sm, 0.0, 0.0, ((0.0, 0.0, 0.0), (0.0, -0.1, 0.0)), False, 0.0,
                            self.solver.hip_yaw_pitch, (0.0, 0.0), self.sm.fixed_moment(None), (0.0, -0.05, 0.2))
        p = np.array(self._nominal_position(ps, 0.0))
        jac = np.empty((3, 3))
        for k in range(3):
            dp = np.zeros(3)
            dp[k] = 1e-5
            jac[:, k] = (np.array(ps.evaluate(tuple(p + dp)).com) - np.array(ps.evaluate(tuple(p - dp)).com)) / 2e-5
        return tuple(np.linalg.inv(jac).ravel().tolist())

    def _nominal_position(self, ps: StancePostures, psi: float) -> tuple[float, float, float]:
        """The torso with the hips' midpoint above the ankles' at the nominal height."""
        r = ps.rotation(psi)
        hip_mid = r @ np.array([0.0, 0.0, self.solver.model.legs.hip_offset_z])
        mid = 0.5 * (np.array(ps.ankles[0]) + np.array(ps.ankles[1]))
        return tuple((mid + np.array([0.0, 0.0, self.sm.nominal_hip_height]) - hip_mid).tolist())

    def _start(self, ps: StancePostures, goal: Sequence[float], psi0: float,
               initial: Any) -> tuple[tuple[float, float, float], tuple[float, float], Optional[tuple]]:
        """Starting torso position, (ψ, h) guess and H (None: the nominal one)."""
        hyp0 = ps.fixed_hyp if not ps.planted else 0.0
        if initial is None:
            # eq. 8 from the nominal posture: the torso where the COM would be on target were
            # it fixed in the body
            r = rpy_entries(ps.roll, ps.pitch, psi0)
            return placement_for_fixed_com(r, self.sm.nominal_com_in_torso, goal), (psi0, hyp0), None
        if isinstance(initial, ComIkResult):
            psi = float(initial.torso_rpy[2]) if ps.planted else ps.fixed_yaw
            hyp = float(initial.joint_positions["LHipYawPitch"]) if ps.planted else ps.fixed_hyp
            state = getattr(initial, "stance_state", None)
            h = state if isinstance(state, tuple) and len(state) == 3 else None
            return tuple(float(v) for v in initial.torso_position), (psi, hyp), h
        q = leg_joint_angles(initial)
        hyp = q.get("LHipYawPitch", hyp0) if ps.planted else ps.fixed_hyp
        q["LHipYawPitch"] = q["RHipYawPitch"] = hyp
        # the support ankle at its place under the given angles fixes the torso position
        side = "R" if ps.ankles[1] == (0.0, 0.0, 0.0) and ps.ankles[0] != (0.0, 0.0, 0.0) else "L"
        ankle = body_poses(self.solver.model, q)[side + "AnkleRoll"][1]
        support = np.array(ps.ankles[0 if side == "L" else 1])
        return tuple((support - ps.rotation(psi0) @ ankle).tolist()), (psi0, hyp), None

    def _feasible_start(self, surface: PostureSurface, p0: tuple[float, float, float], guess: tuple[float, float],
                        spec: StanceSpec, rpy: tuple[float, float, float], calibrate: bool = True) -> StanceEvaluation:
        ps = surface.ps
        start_guess = surface.calibrate(p0, *guess) if ps.planted and calibrate else guess
        ev = surface.at(p0, guess=start_guess)
        if ev.feasible:
            return ev
        binding = ev.binding
        # far from any posture (a leg out of reach, or the yaws not holdable there): the
        # calibration there means nothing either; start again at the nominal torso position
        within = ev.violation != math.inf and ev.legs[0].reach_excess <= 0.0 and ev.legs[1].reach_excess <= 0.0
        nominal = self._nominal_position(ps, guess[0])
        nominal_guess = surface.calibrate(nominal, *guess) if ps.planted else guess
        tries = [ev] if within else []
        tries.append(surface.at(nominal, guess=nominal_guess))
        witness, near = None, ()
        verdicts = self.verdicts
        if not tries[-1].feasible:
            # the stance in doubt: decided from the geometry where it can be (stance_verdict):
            # a refusal needs no projections, a witness is the start they may fail to find
            verdict = verdicts.decide(ps)
            if verdict.impossible is not None:
                raise self._infeasible(ps, spec, rpy, f"{verdict.impossible}; binding at the start: {binding}")
            witness, near = verdict.posture, verdict.near
        for dz in (-0.02, -0.04, 0.015):
            tries.append(surface.at((nominal[0], nominal[1], nominal[2] + dz), guess=nominal_guess))
        for start in tries:
            found = self._project(surface, start)
            if found is not None:
                return found
        if witness is not None:
            return witness
        if near:  # undecided: a closer look, from the samples nearest to fitting, then finer ones
            found = project_from(self._project, surface, near)
            if found is None:
                found, closer = verdicts.closer_look(ps)
                found = found or project_from(self._project, surface, closer)
            if found is not None:
                return found
        raise self._infeasible(ps, spec, rpy, f"binding: {binding}")

    def _infeasible(self, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float],
                    why: str) -> InfeasibleStanceError:
        """The error for a stance without posture, naming the field :meth:`_blame` picks."""
        return InfeasibleStanceError(
            self._blame(ps, spec, rpy),
            f"no {spec.feet}-feet {spec.support}-support posture exists with the torso at roll/pitch "
            f"{[round(v, 4) for v in rpy[:2]]} rad and the other ankle at {list(spec.other_ankle)}"
            + (f", the other foot's yaw {spec.other_foot_yaw} rad" if spec.feet == "planted" else "")
            + f" ({why})")

    def _blame(self, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float]) -> str:
        """Which input makes the stance impossible: the other ankle's place (or the ankle
        distance) if it is impossible even with the torso upright, else the other foot's
        yaw if a planted stance with parallel feet exists, else the torso orientation."""
        def possible(roll: float, pitch: float, yaws: tuple[float, float]) -> bool:
            trial = StancePostures(self.sm, roll, pitch, spec.ankles, ps.planted, 0.0, ps.fixed_hyp, yaws,
                                   ps.fixed_moment, ps.target)
            surface = PostureSurface(trial)
            nominal = self._nominal_position(trial, 0.5 * (yaws[0] + yaws[1]))
            guess = surface.calibrate(nominal, 0.5 * (yaws[0] + yaws[1]), 0.0) if ps.planted else (0.0, 0.0)
            starts = []
            for dz in (0.0, -0.02, -0.04):  # one at a time: the first is usually a posture
                starts.append(surface.at((nominal[0], nominal[1], nominal[2] + dz), guess=guess))
                if starts[-1].feasible:
                    return True
            # the field is a hint, not a verdict: the quick checks, then the projections as ever
            verdict = self.verdicts.decide(trial, quick=True)
            if verdict.posture is not None or verdict.impossible is not None:
                return verdict.posture is not None
            return any(start.violation != math.inf and self._project(surface, start) is not None for start in starts)

        ankle_field = ("ankle_distance" if spec.support == "double" and spec.other_ankle[0] == 0.0
                       else "other_ankle")
        if not possible(0.0, 0.0, (0.0, 0.0) if ps.planted else ps.yaw_targets):
            return ankle_field
        if ps.planted and spec.other_foot_yaw != 0.0 and possible(rpy[0], rpy[1], (0.0, 0.0)):
            return "other_foot_yaw"
        return "torso_rpy"

    def _project(self, surface: PostureSurface, ev: StanceEvaluation, steps: int = 8) -> Optional[StanceEvaluation]:
        """Newton steps (least norm) onto g ≤ −margin for the violated constraints, the
        gradients taken afresh at every step; None if that fails."""
        for _ in range(steps):
            if ev.feasible:
                return ev
            if ev.violation == math.inf or not all(math.isfinite(v) for v in ev.u):
                return None
            ev = restore_step(surface, ev, Linearisation(surface, ev))
            if ev is None:
                return None
        return ev if ev.feasible else None

    # ------------------------------------------------------------------ the search

    def _descend(self, run: _Run, ev: StanceEvaluation, h0: Optional[tuple]) -> None:
        """Eq. 8 with Broyden's correction while the steps stay feasible and the error falls;
        then the constrained search."""
        surface, ps = run.surface, run.ps
        h = h0 if h0 is not None else self._nominal_h
        error = run.record(ev)
        t = ps.target
        while True:
            if error <= run.tolerance:
                run.h = h
                return
            if run.out_of_budget():
                run.h = h
                return
            run.h = h  # what a warm start takes on, should the deadline pass in this pass
            c, p = ev.com, ev.p
            dp = _matvec(h, (t[0] - c[0], t[1] - c[1], t[2] - c[2]))
            trial = surface.at((p[0] + dp[0], p[1] + dp[1], p[2] + dp[2]), near=ev)
            if not trial.feasible:
                break
            new_error = run.record(trial)
            tc = trial.com
            h = _broyden(h, dp, (tc[0] - c[0], tc[1] - c[1], tc[2] - c[2]))
            if new_error >= error:
                break
            ev, error = trial, new_error
        run.h = None  # secants along a boundary describe the boundary, not the COM
        self._constrained(run, run.best)

    def _constrained(self, run: _Run, ev: StanceEvaluation) -> None:
        """Section 2's damped steps within the linearised limits (module doc, 3)."""
        surface, ps = run.surface, run.ps
        error = ps.com_error(ev)
        target = np.array(ps.target)
        recent = [math.inf] * _CRAWL_STEPS  # the error some kept steps ago
        while not run.out_of_budget():
            if error <= run.tolerance:
                return
            lin = Linearisation(surface, ev)
            step = qp_step(lin.jc, lin.com - target, lin.g + 2 * LIMIT_MARGIN, lin.jg, DAMPING)
            if not float(np.sqrt(step @ step)) >= STEP_TOLERANCE:
                run.stalled = True
                return
            for _ in range(_HALVINGS):
                p = ev.p
                trial = surface.at((p[0] + float(step[0]), p[1] + float(step[1]), p[2] + float(step[2])), near=ev)
                for _ in range(_CLAMP_STEPS):  # the clamp: back onto the limits along the linearised constraints
                    if trial is None or trial.feasible or trial.violation == math.inf:
                        break
                    trial = restore_step(surface, trial, lin)
                if trial is not None and trial.feasible:
                    trial_error = run.record(trial)
                    if trial_error < error:
                        break
                    if run.out_of_budget():
                        return
                step = 0.5 * step
            else:
                run.stalled = True
                return
            gain, ev, error = error - trial_error, trial, trial_error
            if error <= run.tolerance:
                return
            recent = recent[1:] + [error + gain]
            # a crawl along a curved edge, far from the tolerance, that no longer gains
            # CRAWL_GAIN over _CRAWL_STEPS kept steps: the end of that edge
            if gain < GAIN_TOLERANCE or (recent[0] - error < CRAWL_GAIN and error - CRAWL_GAIN > run.tolerance):
                run.stalled = True
                return

    # ------------------------------------------------------------------ results

    def _result(self, run: _Run, ps: StancePostures, spec: StanceSpec, rpy: tuple[float, float, float],
                target: tuple[float, ...]) -> StanceResult:
        best = run.best
        error = math.dist(best.com, target)
        status = (SolveStatus.CONVERGED if error <= run.tolerance else
                  SolveStatus.UNREACHABLE if run.stalled else SolveStatus.MAX_ITERATIONS)
        joints = ps.joint_positions(best)
        solved_rpy = (rpy[0], rpy[1], best.psi)
        history = list(run.history)
        solver = self.solver

        def explain() -> Explanation:
            bindings = self._bindings(ps, best, status is SolveStatus.UNREACHABLE)
            if status is SolveStatus.CONVERGED:
                reason = f"COM within {error * 1e3:.3f} mm after {run.passes} passes"
            else:
                described = "; ".join(solver.describe_binding(b, joints) for b in bindings)
                if status is SolveStatus.UNREACHABLE:
                    reason = (f"target COM unreachable: {described or 'the feasible set ends here'}; the "
                              f"closest feasible COM is {error * 1e3:.2f} mm from the target")
                else:
                    why = f" ({described})" if described else ""
                    reason = (f"pass or time budget used up after {run.passes} passes with the COM "
                              f"{error * 1e3:.2f} mm from the target{why}")
            return Explanation(reason=reason, foot_yaw=best.yaw, binding_joint=bindings[0] if bindings else None,
                               error_history=_non_increasing(history))

        return StanceResult(
            status=status, joint_positions=joints, com_error=error, com=np.array(best.com),
            iterations=run.passes, torso_position=np.array(best.p), target=np.array(target),
            torso_rpy=solved_rpy, ankle_distance=spec.ankle_distance, model=solver.model.version,
            _explain=explain, inverse_jacobian=self._nominal_h,
            feet=spec.feet, support=spec.support, other_ankle=spec.other_ankle,
            other_foot_yaw=spec.other_foot_yaw if spec.feet == "planted" else None,
            ankles=spec.ankles, bearing=spec.bearing, stance_state=getattr(run, "state", None))

    @staticmethod
    def _bindings(ps: StancePostures, ev: StanceEvaluation, at_least_one: bool) -> list[str]:
        g = ps.values(ev)
        names = ps.constraint_names()
        slack = []
        for i, (v, name) in enumerate(zip(g, names)):
            room = -v / 0.1 if 20 <= i < 22 else -v  # reach slack (m) over a 0.1 m lever
            slack.append((room, name))
        slack.sort()
        binding = []
        for room, name in slack:
            if room < BINDING_TOLERANCE and name not in binding:
                binding.append(name)
        return binding or ([slack[0][1]] if at_least_one else [])


def _non_increasing(history: list[float]) -> list[float]:
    out, low = [], math.inf
    for v in history:
        low = min(low, v)
        out.append(low)
    return out


def _check_upper_body(upper_body: Mapping[str, float]) -> None:
    if not isinstance(upper_body, Mapping):
        raise InvalidInputError("upper_body", "expected a mapping of joint names to angles (rad)")
    unknown = set(upper_body) - set(UPPER_BODY_JOINT_NAMES) - set(LEG_JOINT_NAMES)
    if unknown:
        raise InvalidInputError("upper_body", f"unknown joint names {sorted(unknown)}")
    try:
        finite = all(math.isfinite(float(v)) for v in upper_body.values())
    except (TypeError, ValueError):
        finite = False
    if not finite:
        raise InvalidInputError("upper_body", "joint angles must be finite numbers")


def _budget(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInputError("max_iterations", f"must be an integer ≥ 1, got {value!r}")
    return int(value)




# ---------------------------------------------------------------------- entry points

_MODES: "weakref.WeakKeyDictionary[Any, StanceModes]" = weakref.WeakKeyDictionary()


def modes_of(solver: "ComIkSolver") -> StanceModes:
    """The :class:`StanceModes` of ``solver`` (built on first use, then kept with it)."""
    modes = _MODES.get(solver)
    if modes is None or modes.solver is not solver:
        modes = StanceModes(solver)
        _MODES[solver] = modes
    return modes


def solve_stance(solver: "ComIkSolver", com: Sequence[float], torso_rpy: Sequence[float] = (0.0, 0.0, 0.0),
                 ankle_distance: Optional[float] = None, initial: Any = None, *, feet: str = "free",
                 support: str = "double", other_ankle: Any = None, other_foot_yaw: Optional[float] = None,
                 upper_body: Optional[Mapping[str, float]] = None, max_iterations: Optional[int] = None,
                 time_budget: Optional[float] = None,
                 checkpoint: Optional[Callable[[], None]] = None) -> ComIkResult:
    """:meth:`ComIkSolver.solve` for any stance (``stance_spec``). The paper's own stance
    (free feet, double support, right ankle at (0, −d, 0)) goes to the paper's solver and
    comes back as a :class:`PaperResult`; any other to :class:`StanceModes`. Both carry
    ``feet, support, other_ankle, support_polygon, support_margin``."""
    started = time.perf_counter()
    if other_ankle is not None and ankle_distance is not None:
        raise InvalidInputError("other_ankle", "give either ankle_distance or other_ankle, not both")
    spec = stance_spec(feet, support, ankle_distance, other_ankle, other_foot_yaw)
    if spec.is_paper:
        result = solver.solve(com, torso_rpy, -spec.other_ankle[1], initial, upper_body=upper_body,
                              max_iterations=max_iterations, time_budget=time_budget, checkpoint=checkpoint)
        return as_paper_result(result)
    return modes_of(solver).solve(com, torso_rpy, spec, initial, upper_body, max_iterations, time_budget,
                                  started=started, checkpoint=checkpoint)
