"""Solving the stance modes: planted feet, step stances, single support.

Unknown u (``stance_postures``): the torso position p, and in planted mode also the torso
yaw ψ and the shared ``HipYawPitch`` h. For every u both legs come from the paper's closed
form (eq. 9–14), so soles are parallel to the ground and ankles in place by construction;
what is iterated on is

    F(u) = (X_c(u) − X_tc,  yaw_L(u) − yaw_L*,  yaw_R(u) − yaw_R*)      (planted: 5 × 5)
    F(u) =  X_c(u) − X_tc                                               (free: 3 × 3)

Why planted feet need h: with h = 0 a leg below the torso is Rx(hip roll)·Ry(·)·Rx(ankle
roll), and a flat sole under a torso Rz(ψ)·Ry(θ)·Rx(φ) has the yaw ψ + atan(−tan(φ + hip
roll)·sin θ). With θ ≠ 0 both feet at one yaw force equal hip rolls, a condition on p
that leaves 5 equations for 4 unknowns (p, ψ): a generic COM target has no planted
posture with h = 0 (the residual is 0.1–20 mm/mrad; checked numerically). With h free
the system is square and has exact solutions (|h| ≲ 0.03 rad for ordinary stances). With
θ = 0 the foot yaw equals ψ for any hip roll, so parallel planted feet are the paper's
posture with ψ = 0 and h = 0.

A solve:

1. a feasible start: the torso placed by eq. 8 from the nominal bent-knee posture (ψ the
   mean foot yaw, h the solver's); if a joint or a leg's reach is violated there, Newton
   steps along the violated constraints' gradients (and, planted, the yaw conditions)
   bring it inside, else :class:`InfeasibleStanceError`;
2. the free descent: quasi-Newton u ← u − H·F(u), H ≈ (∂F/∂u)⁻¹ from forward differences
   at the start (the last one for the same stance is reused) and refined by Broyden's
   update after every pass — the paper's eq. 8 generalised to the extra unknowns;
3. where a step would leave the feasible set or stops lowering the error, the constrained
   search: linearise F and the constraints g(u) ≤ 0 (forward differences), take the damped
   least-squares step of section 2 on the COM error within the linearised limits and on
   the yaw conditions' tangent space (a small active-set QP), restore the yaw conditions
   and the limits along the linearised constraints (the paper's clamp, generalised), and
   keep the step only if the error falls (λ halved; else the step is halved). It ends at
   the tolerance (converged) or at a constrained optimum (unreachable: the closest
   feasible planted posture, with the binding joints named).

Every returned posture comes out of the closed form at a u inside every limit, with (in
planted mode) both foot yaws within ``YAW_TOLERANCE`` of theirs.
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

import numpy as np

from ..exceptions import InfeasibleStanceError, InvalidInputError
from ..kinematics.forward_kinematics import body_poses
from ..kinematics.rotations import rpy_to_matrix
from ..model import LEG_JOINT_NAMES
from .results import ComIkResult, Explanation, SolveStatus
from .stance_postures import StanceEvaluation, StanceModel, StancePostures
from .stance_results import StanceResult
from .stance_spec import StanceSpec
from .validation import finite_vector

if TYPE_CHECKING:
    from .com_ik_solver import ComIkSolver

YAW_TOLERANCE = 1e-7  #: rad: a planted foot's yaw in every returned posture (10 nm at the toe)
LIMIT_MARGIN = 1e-9  #: rad (m for reach) kept inside a bound by a correction
BINDING_TOLERANCE = 1e-4  #: rad (or 0.1 mm of reach) within which a constraint binds
PROBE = 1e-6  #: forward-difference step (m, rad)
STEP_TOLERANCE = 1e-7  #: a constrained step shorter than this: an optimum
GAIN_TOLERANCE = 1e-6  #: m: a kept constrained step gaining less than this ends the search
DAMPING = 1e-6  #: λ of section 2's step, relative to tr(AᵀA)/3
YAW_WEIGHT = 0.1  #: m per rad: weight of yaw errors in the free descent's merit
_FAR = 1e3
_HALVINGS = 5


class _Run:
    """Iteration state of one stance solve."""

    def __init__(self, ps: StancePostures, tolerance: float, budget: int, deadline: float) -> None:
        self.ps, self.tolerance, self.budget, self.deadline = ps, tolerance, budget, deadline
        self.passes = 0
        self.best: Optional[StanceEvaluation] = None  #: best planted (yaws within tolerance) posture
        self.best_error = math.inf
        self.history: list[float] = []
        self.stalled = False

    def out_of_budget(self) -> bool:
        return self.passes >= self.budget or (self.deadline != math.inf and time.perf_counter() > self.deadline)

    def planted_ok(self, ev: StanceEvaluation) -> bool:
        if not self.ps.planted:
            return True
        ey, ez = self.ps.yaw_error(ev)
        return abs(ey) <= YAW_TOLERANCE and abs(ez) <= YAW_TOLERANCE

    def record(self, ev: StanceEvaluation) -> float:
        """Count a pass at a feasible evaluation; returns its COM error."""
        self.passes += 1
        error = self.ps.com_error(ev)
        if self.planted_ok(ev) and error < self.best_error:
            self.best, self.best_error = ev, error
        self.history.append(self.best_error if self.best is not None else error)
        return error

    def merit(self, ev: StanceEvaluation) -> float:
        f = self.ps.residual(ev)
        if self.ps.planted:
            f[3] *= YAW_WEIGHT
            f[4] *= YAW_WEIGHT
        return math.sqrt(sum(v * v for v in f))


class _Linearisation:
    """F and g and their Jacobians at one u (forward differences)."""

    def __init__(self, ps: StancePostures, ev: StanceEvaluation) -> None:
        n = ps.size
        f0 = np.array(ps.residual(ev))
        g0 = np.array(ps.values(ev))
        jf = np.empty((len(f0), n))
        jg = np.empty((len(g0), n))
        for k in range(n):
            step = PROBE
            for _ in range(2):
                u = list(ev.u)
                u[k] += step
                probe = ps.evaluate(u)
                if probe.legs[0].reach_excess <= 0.0 and probe.legs[1].reach_excess <= 0.0:
                    break
                step = -step
            jf[:, k] = (np.array(ps.residual(probe)) - f0) / step
            jg[:, k] = (np.array(ps.values(probe)) - g0) / step
        self.ev, self.f, self.g, self.jf, self.jg = ev, f0, g0, jf, jg


def _qp_step(a: np.ndarray, r: np.ndarray, b: np.ndarray, bg: np.ndarray, damping: float) -> np.ndarray:
    """min ‖r + A·z‖² + λs‖z‖²  s.t.  b + B·z ≤ 0, by a small primal active set (the current
    point z = 0 is feasible: b ≤ 0)."""
    n = a.shape[1]
    ata = a.T @ a
    q = ata + damping * (np.trace(ata) / n + 1e-300) * np.eye(n)
    q_inv = np.linalg.inv(q)
    free = -q_inv @ (a.T @ r)
    size = np.sqrt((bg * bg).sum(axis=1)) + 1e-300
    working: list[int] = []
    step = free
    for _ in range(3 * n):
        excess = (b + bg @ step) / size
        if working:
            excess[working] = -np.inf
        worst = int(np.argmax(excess))
        if excess[worst] <= 1e-12:
            return step
        if len(working) == n:
            break
        working.append(worst)
        while working:
            g_w = bg[working]
            w = q_inv @ g_w.T
            mu = np.linalg.lstsq(g_w @ w, g_w @ free + b[working], rcond=None)[0]
            if mu.min() >= 0.0:
                step = free - w @ mu
                break
            del working[int(np.argmin(mu))]
        else:
            step = free
    # cycling or degenerate: the longest fraction of the free step that stays inside
    growth = bg @ free
    with np.errstate(divide="ignore", invalid="ignore"):
        limits = np.where(growth > 0.0, -b / growth, np.inf)
    return free * max(0.0, min(1.0, float(limits.min())))


class StanceModes:
    """The stance-mode solves of one :class:`ComIkSolver` (its model, tolerance, budget)."""

    def __init__(self, solver: "ComIkSolver") -> None:
        self.solver = solver
        self.sm = StanceModel(solver.model)
        self._nominal: dict[tuple, np.ndarray] = {}  # H₀ per (planted, roll, pitch) grid point
        self._nominal_h3 = self._nominal_inverse_jacobian(False, 0.0, 0.0)

    # ------------------------------------------------------------------ public

    def solve(self, com: Sequence[float], torso_rpy: Sequence[float], spec: StanceSpec,
              initial: Any = None, upper_body: Optional[Mapping[str, float]] = None,
              max_iterations: Optional[int] = None, time_budget: Optional[float] = None,
              started: Optional[float] = None) -> StanceResult:
        started = time.perf_counter() if started is None else started
        solver = self.solver
        target = finite_vector("com", com, 3)
        planted = spec.feet == "planted"
        rpy = self._rpy(torso_rpy, planted)
        budget = solver.max_iterations if max_iterations is None else _budget(max_iterations)
        deadline = math.inf if time_budget is None else started + _positive("time_budget", time_budget)
        if upper_body:
            solver._fixed_moment(upper_body)  # the paper's solver's checks of the names and values
        norm = math.hypot(*target)
        goal = target if norm <= _FAR else tuple(v / norm * _FAR for v in target)
        yaw_targets = spec.foot_yaw_targets
        psi0 = rpy[2] if (not planted or len(torso_rpy) == 3) else 0.5 * (yaw_targets[0] + yaw_targets[1])
        hyp0 = solver.hip_yaw_pitch
        ps = StancePostures(self.sm, rpy[0], rpy[1], spec.ankles, planted, rpy[2], hyp0, yaw_targets,
                            self.sm.fixed_moment(upper_body), goal)
        key = (planted, rpy[0], rpy[1], None if planted else rpy[2], spec.ankles, yaw_targets)
        u0, h0 = self._start(ps, goal, psi0, hyp0, initial, key)
        run = _Run(ps, solver.tolerance, budget, deadline)
        ev = self._feasible_start(ps, u0, spec, rpy)
        self._descend(run, ev, h0, key)
        if run.best is None:  # the budget ended before the yaws were held: hold them now
            run.best = self._replant(ps, ev if run.best is None else run.best)
            run.best_error = ps.com_error(run.best)
        result = self._result(run, ps, spec, rpy, target)
        result.solve_time = time.perf_counter() - started
        return result

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _rpy(torso_rpy: Any, planted: bool) -> tuple[float, float, float]:
        if planted:
            try:
                size = len(torso_rpy)
            except TypeError:
                size = 0
            if size == 2:
                roll, pitch = finite_vector("torso_rpy", list(torso_rpy) + [0.0], 3)[:2]
                return roll, pitch, 0.0
        return finite_vector("torso_rpy", torso_rpy, 3)

    def _nominal_inverse_jacobian(self, planted: bool, roll: float, pitch: float) -> np.ndarray:
        """H₀ = (∂F/∂u)⁻¹ by forward differences at the nominal stance (ankles 0.1 m apart,
        feet at yaw 0, the torso at the nominal height) with the torso's roll and pitch
        rounded to the 0.1 rad grid: the entries that vary between stances (∂yaw/∂p ∝ sin
        pitch) follow the stance; Broyden's update does the rest."""
        key = (planted, round(roll * 10.0), round(pitch * 10.0))
        h = self._nominal.get(key)
        if h is None:
            ps = StancePostures(self.sm, key[1] / 10.0, key[2] / 10.0, ((0.0, 0.0, 0.0), (0.0, -0.1, 0.0)),
                                planted, 0.0, self.solver.hip_yaw_pitch, (0.0, 0.0), self.sm.fixed_moment(None),
                                (0.0, -0.05, 0.2))
            ev = ps.evaluate(self._nominal_position(ps, 0.0, 0.0))
            h = np.linalg.inv(_Linearisation(ps, ev).jf)
            self._nominal[key] = h
        return h

    def _start_inverse_jacobian(self, ps: StancePostures, ev: StanceEvaluation) -> np.ndarray:
        """H₀: the nominal COM rows (:meth:`_nominal_inverse_jacobian`) and, planted, the yaw
        rows by forward differences at the start (five probes of the yaws alone)."""
        h = self._nominal_inverse_jacobian(ps.planted, ps.roll, ps.pitch)
        if not ps.planted:
            return h
        jac = np.linalg.inv(h)
        y0 = ev.yaw
        for k in range(5):
            u = list(ev.u)
            u[k] += PROBE
            y = ps.yaws(u)
            jac[3, k] = (y[0] - y0[0]) / PROBE
            jac[4, k] = (y[1] - y0[1]) / PROBE
        try:
            return np.linalg.inv(jac)
        except np.linalg.LinAlgError:
            return h

    def _nominal_position(self, ps: StancePostures, psi: float, hyp: float) -> tuple[float, ...]:
        """The torso with the hips' midpoint above the ankles' at the nominal height."""
        r = ps.rotation(psi)
        hip_mid = r @ np.array([0.0, 0.0, self.solver.model.legs.hip_offset_z])
        mid = 0.5 * (np.array(ps.ankles[0]) + np.array(ps.ankles[1]))
        p = mid + np.array([0.0, 0.0, self.sm.nominal_hip_height]) - hip_mid
        return ps.unknowns(p, psi, hyp)

    def _start(self, ps: StancePostures, goal: Sequence[float], psi0: float, hyp0: float, initial: Any,
               key: tuple) -> tuple[tuple[float, ...], Optional[np.ndarray]]:
        if initial is None:
            r = ps.rotation(psi0)
            p = np.array(goal) - r @ np.array(self.sm.nominal_com_in_torso)  # eq. 8 from the nominal posture
            return ps.unknowns(p, psi0, hyp0), None
        if isinstance(initial, ComIkResult):
            psi = float(initial.torso_rpy[2]) if ps.planted else ps.fixed_yaw
            hyp = float(initial.joint_positions["LHipYawPitch"]) if ps.planted else ps.fixed_hyp
            state = getattr(initial, "stance_state", None)
            h = state[1] if state is not None and state[0] == key else None
            return ps.unknowns(initial.torso_position, psi, hyp), h
        if not isinstance(initial, Mapping):
            raise InvalidInputError("initial", "expected None, a ComIkResult or a mapping of joint angles")
        q = {}
        for name, value in initial.items():
            if name not in LEG_JOINT_NAMES:
                raise InvalidInputError("initial", f"unknown leg joint {name!r}")
            if not math.isfinite(float(value)):
                raise InvalidInputError("initial", f"{name} must be finite")
            q[name] = float(value)
        hyp = q.get("LHipYawPitch", hyp0) if ps.planted else ps.fixed_hyp
        q["LHipYawPitch"] = q["RHipYawPitch"] = hyp
        # the support ankle at its place under the given angles fixes the torso position
        side = "R" if ps.ankles[1] == (0.0, 0.0, 0.0) and ps.ankles[0] != (0.0, 0.0, 0.0) else "L"
        ankle = body_poses(self.solver.model, q)[side + "AnkleRoll"][1]
        support = np.array(ps.ankles[0 if side == "L" else 1])
        return ps.unknowns(support - ps.rotation(psi0) @ ankle, psi0, hyp), None

    def _feasible_start(self, ps: StancePostures, u0: tuple[float, ...], spec: StanceSpec,
                        rpy: tuple[float, float, float]) -> StanceEvaluation:
        ev = ps.evaluate(u0)
        if ev.feasible:
            return ev
        tries = [u0, self._nominal_position(ps, u0[3] if ps.planted else ps.fixed_yaw,
                                            u0[4] if ps.planted else ps.fixed_hyp)]
        for dz in (-0.02, -0.04, 0.015):
            u = list(tries[1])
            u[2] += dz
            tries.append(tuple(u))
        binding = ev.binding
        for u in tries:
            found = self._project(ps, ps.evaluate(u))
            if found is not None:
                return found
        what = "the other ankle's place" if not spec.is_paper or spec.support != "double" else "the stance"
        field = "other_ankle" if spec.other_ankle[0] != 0.0 or spec.other_ankle[2] != 0.0 or \
            spec.support != "double" else "torso_rpy"
        if spec.feet == "planted" and spec.other_foot_yaw != 0.0:
            field = "other_foot_yaw"
        raise InfeasibleStanceError(
            field, f"no {spec.feet}-feet {spec.support}-support posture exists with the torso at roll/pitch "
            f"{[round(v, 4) for v in rpy[:2]]} rad and {what} {list(spec.other_ankle)} "
            f"(binding: {binding})")

    def _project(self, ps: StancePostures, ev: StanceEvaluation, steps: int = 12) -> Optional[StanceEvaluation]:
        """Newton steps (least norm) onto g ≤ −margin for the violated constraints and,
        planted, onto the yaw conditions; the gradients taken afresh at every step."""
        for _ in range(steps):
            yaw_ok = not ps.planted or max(abs(v) for v in ps.yaw_error(ev)) <= YAW_TOLERANCE
            if ev.feasible and yaw_ok:
                return ev
            if not all(math.isfinite(v) for v in ev.u):
                return None
            lin = _Linearisation(ps, ev)
            ev = self._restore_step(ps, ev, lin)
            if ev is None:
                return None
        yaw_ok = not ps.planted or max(abs(v) for v in ps.yaw_error(ev)) <= YAW_TOLERANCE
        return ev if ev.feasible and yaw_ok else None

    @staticmethod
    def _restore_step(ps: StancePostures, ev: StanceEvaluation, lin: _Linearisation) -> Optional[StanceEvaluation]:
        """One least-norm step from ``ev`` onto the violated constraints (and the yaw
        conditions), along ``lin``'s gradients."""
        g = np.array(ps.values(ev))
        reach = g[20:22] > 0.0
        violated = np.flatnonzero(g > 0.0) if not reach.any() else np.flatnonzero(reach) + 20
        rows = [lin.jg[violated]]
        rhs = [g[violated] + LIMIT_MARGIN]
        if ps.planted:
            rows.append(lin.jf[3:5])
            rhs.append(np.array(ps.yaw_error(ev)))
        a = np.concatenate(rows)
        c = np.concatenate(rhs)
        if not len(c):
            return ev
        try:
            step = a.T @ np.linalg.solve(a @ a.T + 1e-18 * np.eye(len(c)), c)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(a, c, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            return None
        return ps.evaluate(tuple((np.array(ev.u) - step).tolist()))

    def _replant(self, ps: StancePostures, ev: StanceEvaluation) -> StanceEvaluation:
        """A planted posture near ``ev`` (the yaws held, every limit kept)."""
        found = self._project(ps, ev, steps=20)
        if found is None:
            raise InfeasibleStanceError("torso_rpy", "no planted posture found near the iterate "
                                                     "(the feet's yaws cannot be held)")
        return found

    # ------------------------------------------------------------------ the search

    def _descend(self, run: _Run, ev: StanceEvaluation, h0: Optional[np.ndarray], key: tuple) -> None:
        ps = run.ps
        h = h0 if h0 is not None else self._start_inverse_jacobian(ps, ev)
        error = run.record(ev)
        f = np.array(ps.residual(ev))
        merit = run.merit(ev)
        outcome = "boundary"
        while True:
            if error <= run.tolerance and run.planted_ok(ev):
                outcome = "converged"
                break
            if run.out_of_budget():
                outcome = "budget"
                break
            step = -(h @ f)
            trial = ps.evaluate(tuple((np.array(ev.u) + step).tolist()))
            if not trial.feasible:
                break
            new_error = run.record(trial)
            new_f = np.array(ps.residual(trial))
            df = new_f - f
            denom = float(step @ (h @ df))
            if abs(denom) > 1e-12 * float(step @ step):
                h = h + np.outer(step - h @ df, step @ h) / denom  # Broyden's good update
            new_merit = run.merit(trial)
            if new_merit >= merit:
                break
            ev, f, merit, error = trial, new_f, new_merit, new_error
        run.h = h if np.all(np.isfinite(h)) and np.abs(h).max() < 50.0 else None
        if outcome == "boundary":
            self._constrained(run, ev)

    def _constrained(self, run: _Run, ev: StanceEvaluation) -> None:
        """The damped least-squares steps within the linearised limits (module doc, 3)."""
        ps = run.ps
        if not run.planted_ok(ev):
            ev = self._project(ps, ev)
            if ev is None:
                run.stalled = True
                return
            run.record(ev)
        error = ps.com_error(ev)
        target = np.array(ps.target)
        while not run.out_of_budget():
            if error <= run.tolerance:
                return
            lin = _Linearisation(ps, ev)
            jc = lin.jf[:3]
            r = np.array(ev.com) - target
            if ps.planted:  # steps in the yaw conditions' tangent space
                jy = lin.jf[3:5]
                base = -np.linalg.pinv(jy) @ lin.f[3:5]
                null = np.linalg.svd(jy)[2][2:].T  # (5, 3)
            else:
                base, null = np.zeros(3), np.eye(3)
            a = jc @ null
            z = _qp_step(a, r + jc @ base, lin.g + lin.jg @ base + 2 * LIMIT_MARGIN, lin.jg @ null, DAMPING)
            step = base + null @ z
            if not float(np.sqrt(step @ step)) >= STEP_TOLERANCE:
                run.stalled = True
                return
            for _ in range(_HALVINGS):
                trial = ps.evaluate(tuple((np.array(ev.u) + step).tolist()))
                for _ in range(4):  # the clamp: back onto the limits and the yaw conditions
                    if trial is None or (trial.feasible and run.planted_ok(trial)):
                        break
                    trial = self._restore_step(ps, trial, lin)
                if trial is not None and trial.feasible and run.planted_ok(trial):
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
            if gain < GAIN_TOLERANCE:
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
        bindings = self._bindings(ps, best, status is SolveStatus.UNREACHABLE)
        history = list(run.history)
        solver = self.solver

        def explain() -> Explanation:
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

        key = (ps.planted, rpy[0], rpy[1], None if ps.planted else rpy[2], spec.ankles, spec.foot_yaw_targets)
        h = getattr(run, "h", None)
        return StanceResult(
            status=status, joint_positions=joints, com_error=error, com=np.array(best.com),
            iterations=run.passes, torso_position=np.array(best.p), target=np.array(target),
            torso_rpy=solved_rpy, ankle_distance=spec.ankle_distance, model=solver.model.version,
            _explain=explain, inverse_jacobian=tuple(self._nominal_h3.ravel().tolist()),
            feet=spec.feet, support=spec.support, other_ankle=spec.other_ankle,
            other_foot_yaw=spec.other_foot_yaw if spec.feet == "planted" else None,
            ankles=spec.ankles, bearing=spec.bearing, stance_state=(key, h) if h is not None else None)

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


def _budget(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InvalidInputError("max_iterations", f"must be an integer ≥ 1, got {value!r}")
    return int(value)


def _positive(field: str, value: Any) -> float:
    from .validation import positive

    return positive(field, value)


def rotation_of(rpy: Sequence[float]) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) of a result's ``torso_rpy``."""
    return rpy_to_matrix(*rpy)
