"""Solve times of the stance modes beside the paper's mode (``python -m nao_com_ik_ros bench``).

Targets are random reachable postures of each stance made by forward kinematics: a random
torso roll and pitch (no pitch in ``upright``, planted double support as the node starts;
yaw too, free feet), a random stance, a random torso position near
the nominal one; in planted mode the torso yaw and ``HipYawPitch`` that hold both feet's
yaws are found by Newton's method; the posture is kept when every joint is inside its
limits, and the target COM is computed from the joint angles by the independent
whole-body FK (``kinematics.forward_kinematics``). Every solve starts from the default
start. Then, per kind, unreachable targets (those COMs moved 4 cm–2 m in random
directions; best of 3 each, as the reachable ones) and impossible stances (planted double
support, step stance, single support, free feet, planted with no torso pitch: a random
torso roll/pitch and other ankle, until 200 were refused with ``InfeasibleStanceError``),
one solve each, with how each was refused
(``stance_refusal_check.refusal_kind``). Prints
figures; asserts nothing. Whether those refusals are right is ``stance_refusal_check``'s
measurement (minutes; not part of the bench).
"""
from __future__ import annotations

import math
import time
from typing import NamedTuple, Optional

import numpy as np

from ..kinematics.forward_kinematics import com_in_torso
from ..kinematics.rotations import rpy_to_matrix
from ..solver.stances.stance_postures import StanceModel, StancePostures
from ..solver.stances.sole_overlap import sole_overlap
from ..solver.stances.stance_spec import StanceSpec, stance_spec
from .stance_refusal_check import refusal_kind

KINDS = ("paper", "planted", "upright", "step", "single")
_BATCH_REPEATS = 7  #: batches timed per kind (the best counts: the machine's load only slows one down)


class StanceTarget(NamedTuple):
    """One reachable request and the posture that reaches it."""

    com: tuple[float, float, float]  #: target COM in W (m)
    torso_rpy: tuple[float, ...]  #: (roll, pitch) planted, (roll, pitch, yaw) free
    spec: StanceSpec
    joint_positions: dict  #: the 12 leg joints reaching it
    torso_position: tuple[float, float, float]
    torso_yaw: float


def _random_spec(kind: str, rng: np.random.Generator) -> StanceSpec:
    if kind == "paper":
        return stance_spec("free", "double", ankle_distance=float(rng.uniform(0.08, 0.16)))
    if kind in ("planted", "upright"):
        return stance_spec("planted", "double", ankle_distance=float(rng.uniform(0.08, 0.16)))
    if kind == "step":
        other = (float(rng.uniform(-0.06, 0.06)), -float(rng.uniform(0.08, 0.14)), 0.0)
        return stance_spec("planted", "double", other_ankle=other, other_foot_yaw=float(rng.uniform(-0.15, 0.15)))
    support = "left" if rng.uniform() < 0.5 else "right"
    sign = -1.0 if support == "left" else 1.0
    other = (float(rng.uniform(-0.04, 0.04)), sign * float(rng.uniform(0.09, 0.13)), float(rng.uniform(0.0, 0.04)))
    return stance_spec("planted", support, other_ankle=other, other_foot_yaw=float(rng.uniform(-0.1, 0.1)))


def _plant(ps: StancePostures, p: np.ndarray) -> Optional[tuple[float, float]]:
    """(ψ, h) holding both feet's yaws with the torso at p, by Newton's method."""
    psi, h = 0.5 * sum(ps.yaw_targets), 0.0
    for _ in range(12):
        ev = ps.evaluate((*p, psi, h))
        err = np.array(ps.yaw_error(ev))
        if np.abs(err).max() < 1e-13:
            return psi, h
        jac = np.empty((2, 2))
        for k, (dpsi, dh) in enumerate(((1e-7, 0.0), (0.0, 1e-7))):
            probe = ps.evaluate((*p, psi + dpsi, h + dh))
            jac[:, k] = (np.array(ps.yaw_error(probe)) - err) / 1e-7
        try:
            dpsi, dh = np.linalg.solve(jac, -err)
        except np.linalg.LinAlgError:
            return None
        psi, h = psi + dpsi, h + dh
    return None


def random_stance_targets(model_name: str, kind: str, count: int, seed: int = 0) -> list[StanceTarget]:
    """``count`` reachable targets of ``kind`` ("paper" | "planted" | "upright" | "step" | "single";
    upright: planted side by side with no torso pitch)."""
    from ..model import load_model

    model = load_model(model_name)
    sm = StanceModel(model)
    rng = np.random.default_rng(seed)
    out: list[StanceTarget] = []
    while len(out) < count:
        spec = _random_spec(kind, rng)
        planted = spec.feet == "planted"
        roll, pitch = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.2, 0.25))
        pitch = 0.0 if kind == "upright" else pitch  # the node's default: no torso pitch
        yaw = 0.0 if planted else float(rng.uniform(-0.3, 0.3))
        ps = StancePostures(sm, roll, pitch, spec.ankles, spec.foot_yaw_targets, sm.fixed_moment(None), (0.0, 0.0, 0.0))
        r = ps.rotation(yaw)
        mid = 0.5 * (np.array(spec.ankles[0]) + np.array(spec.ankles[1]))
        if spec.support != "double":  # over the support foot, mostly
            mid = 0.7 * np.array(spec.ankles[0 if spec.support == "left" else 1]) + 0.3 * mid
        p = (mid + np.array([0.0, 0.0, sm.nominal_hip_height]) - r @ np.array([0.0, 0.0, model.legs.hip_offset_z])
             + rng.uniform([-0.03, -0.02, -0.04], [0.03, 0.02, 0.01]))
        if planted:
            solved = _plant(ps, p)
            if solved is None:
                continue
            yaw, h = solved
            ev = ps.evaluate((*p, yaw, h))
        else:  # free feet: the posture at the torso's yaw and HipYawPitch 0
            ev = ps.evaluate((*p, yaw, 0.0))
        yaws = spec.foot_yaw_targets if planted else (yaw, yaw)
        if not ev.feasible or sole_overlap(spec.ankles, yaws, model_name) is not None:
            continue  # a stance whose soles overlap is not one a robot can take (refused)
        q = ps.joint_positions(ev)
        com = p + rpy_to_matrix(roll, pitch, yaw) @ com_in_torso(model, q)  # the independent FK
        rpy = (roll, pitch) if planted else (roll, pitch, yaw)
        out.append(StanceTarget(tuple(float(v) for v in com), rpy, spec, q, tuple(float(v) for v in p), yaw))
    return out


def _solve_kwargs(t: StanceTarget) -> dict:
    s = t.spec
    if s.is_paper:
        return {"ankle_distance": -s.other_ankle[1]}
    kw = {"feet": s.feet, "support": s.support, "other_ankle": s.other_ankle}
    if s.feet == "planted":
        kw["other_foot_yaw"] = s.other_foot_yaw
    return kw


def _trajectory(kind: str, steps: int) -> tuple[list, tuple, dict]:
    """A node-like COM trajectory (a slow sway) for one stance, each solve warm-started."""
    k = np.arange(steps)
    coms = np.stack([0.01 + 0.02 * np.sin(k / 30.0), -0.05 + 0.025 * np.cos(k / 20.0),
                     0.2 + 0.01 * np.sin(k / 15.0)], -1)
    if kind == "paper":
        return coms.tolist(), (0.05, 0.1, 0.0), {"ankle_distance": 0.1}
    if kind == "planted":
        return coms.tolist(), (0.05, 0.1), {"feet": "planted"}
    if kind == "upright":
        return coms.tolist(), (0.0, 0.0), {"feet": "planted"}
    if kind == "step":
        return (coms + [0.02, 0.0, 0.0]).tolist(), (0.05, 0.1), {"feet": "planted", "other_ankle": (0.04, -0.1, 0.0)}
    single = np.stack([0.01 + 0.015 * np.sin(k / 30.0), -0.02 + 0.008 * np.cos(k / 20.0),
                       0.21 + 0.005 * np.sin(k / 15.0)], -1)  # reachable all along (v40, v50)
    return single.tolist(), (0.0, 0.05), {"feet": "planted", "support": "left", "other_ankle": (0.0, -0.1, 0.02)}


LABELS = {"paper": "paper's mode (free feet, double)", "planted": "planted, double support",
          "upright": "planted, double, no torso pitch (node default)",
          "step": "planted, step stance", "single": "planted, single support (swing foot lifted)"}


def run_stance_benchmark(model: str = "v40", targets: int = 200, seed: int = 1, repeats: int = 3,
                         steps: int = 400) -> dict:
    """Per stance kind: cold solves of random reachable targets (median / p99 time, passes;
    best of ``repeats`` runs each, as the paper's benchmark) and a warm-started trajectory
    (each solve from the previous result, as the node does). Prints one line per figure."""
    from ..solver import ComIkSolver

    solver = ComIkSolver(model=model)
    figures: dict = {}
    print(f"stance modes (model {model}, tolerance {solver.tolerance * 1e3:.1f} mm, planted foot yaws to "
          f"1e-7 rad): {targets} random reachable targets per kind by FK, default start, best of {repeats}; "
          f"then a {steps}-step trajectory per kind, each solve warm-started from the last; the kinds "
          f"interleaved target by target, so the machine's load drifts alike for all")
    rows = {kind: random_stance_targets(model, kind, targets, seed) for kind in KINDS}
    cold = {kind: ([], [], [0]) for kind in KINDS}  # times, passes, converged
    for i in range(targets):
        for kind in KINDS:
            t = rows[kind][i]
            kw = _solve_kwargs(t)
            best = math.inf
            for _ in range(repeats):
                start = time.perf_counter()
                r = solver.solve(t.com, t.torso_rpy, **kw)
                best = min(best, time.perf_counter() - start)
            times, passes, converged = cold[kind]
            times.append(best)
            passes.append(r.iterations)
            converged[0] += r.status.value == "converged"
    paths = {kind: _trajectory(kind, steps) for kind in KINDS}
    warm = {kind: ([], [], [None]) for kind in KINDS}  # times, passes, previous result
    for i in range(steps):
        for kind in KINDS:
            coms, rpy, kw = paths[kind]
            times, passes, previous = warm[kind]
            start = time.perf_counter()
            previous[0] = solver.solve(coms[i], rpy, initial=previous[0], **kw)
            times.append(time.perf_counter() - start)
            passes.append(previous[0].iterations)
    for kind in KINDS:
        times, passes, (converged,) = (np.array(cold[kind][0]), np.array(cold[kind][1]), cold[kind][2])
        w, wp = np.array(warm[kind][0]), np.array(warm[kind][1])
        f = figures[kind] = {
            "median_us": float(np.median(times) * 1e6), "p99_us": float(np.percentile(times, 99) * 1e6),
            "passes_median": float(np.median(passes)), "passes_p99": float(np.percentile(passes, 99)),
            "converged": converged, "targets": targets,
            "warm_median_us": float(np.median(w) * 1e6), "warm_p99_us": float(np.percentile(w, 99) * 1e6),
            "warm_passes_median": float(np.median(wp))}
        print(f"  {LABELS[kind]:<44} cold: median {f['median_us']:6.1f} µs, p99 {f['p99_us']:6.1f} µs, passes "
              f"median {f['passes_median']:.0f} / p99 {f['passes_p99']:.0f}, converged {converged}/{targets}; "
              f"warm: median {f['warm_median_us']:6.1f} µs, p99 {f['warm_p99_us']:6.1f} µs, passes "
              f"{f['warm_passes_median']:.0f}")
    base = figures["paper"]
    for kind in KINDS[1:]:
        figures[kind]["cold_ratio"] = figures[kind]["median_us"] / base["median_us"]
        figures[kind]["warm_ratio"] = figures[kind]["warm_median_us"] / base["warm_median_us"]
    print("  median time against the paper's mode (cold / warm): " + ", ".join(
        f"{kind} {figures[kind]['cold_ratio']:.1f}× / {figures[kind]['warm_ratio']:.1f}×" for kind in KINDS[1:]))
    figures["batch"] = _batch_figures(solver, rows)
    figures["unreachable"] = _unreachable_figures(solver, rows, seed, {k: figures[k]["median_us"] for k in KINDS})
    return figures


def _batch_figures(solver, rows: dict, size: int = 2000) -> dict:
    """Each kind's targets tiled to ``size`` rows and solved by one ``solve_batch`` (other
    ankle, other foot's yaw and, single support, the support per row), best of
    :data:`_BATCH_REPEATS`, the kinds taking turns (the machine's speed drifts alike for all)."""
    requests = {}
    for kind in KINDS:
        ts = [rows[kind][i % len(rows[kind])] for i in range(size)]
        args = (np.array([t.com for t in ts]), np.array([t.torso_rpy for t in ts]))
        if kind == "paper":
            args += (np.array([-t.spec.other_ankle[1] for t in ts]),)
            kw: dict = {}
        else:
            kw = dict(feet="planted", support=[t.spec.support for t in ts],
                      other_foot_yaw=np.array([t.spec.other_foot_yaw for t in ts]),
                      other_ankle=np.array([t.spec.other_ankle for t in ts]))
        requests[kind] = (args, kw)
    best = dict.fromkeys(KINDS, math.inf)
    for _ in range(_BATCH_REPEATS):
        for kind, (args, kw) in requests.items():
            start = time.perf_counter()
            solver.solve_batch(*args, **kw)
            best[kind] = min(best[kind], time.perf_counter() - start)
    rates = {kind: {"solves_per_s": size / best[kind]} for kind in KINDS}
    base = rates["paper"]["solves_per_s"]
    shares = "; ".join(f"{kind} {r['solves_per_s']:,.0f}/s ({r['solves_per_s'] / base * 100:.1f} % of the paper "
                       f"mode's)" for kind, r in rates.items())
    print(f"  batch ({size} rows per kind, its {len(rows['paper'])} targets tiled; best of {_BATCH_REPEATS}): {shares}")
    return rates


def _impossible_line(label: str, times: list, how: dict, overlapped: list) -> dict:
    """Figures and a printed line for impossible stances (times in s): all of them, and
    those refused for something else than overlapping soles."""
    times, overlapped = np.array(times), np.array(overlapped, dtype=bool)
    rest = times[~overlapped]
    f = {"median_ms": float(np.median(times) * 1e3), "p95_ms": float(np.percentile(times, 95) * 1e3),
         "max_ms": float(times.max() * 1e3), "kinds": how,
         "not_overlap_p95_ms": float(np.percentile(rest, 95) * 1e3) if len(rest) else math.nan,
         "not_overlap_count": int(len(rest))}
    print(f"  impossible {label}: median {f['median_ms']:.2f} ms, p95 {f['p95_ms']:.2f} ms, max {f['max_ms']:.2f} ms"
          f" {how}; the {len(rest)} not for overlapping soles: p95 {f['not_overlap_p95_ms']:.2f} ms")
    return f


def _unreachable_figures(solver, rows: dict, seed: int, reachable_us: dict, count: int = 60,
                         impossible: int = 200, repeats: int = 3) -> dict:
    """Unreachable targets (the reachable ones moved 4 cm–2 m in random directions), best of
    ``repeats`` cold solves each as the reachable ones (the joint-space samples a restart
    draws are kept per stance: forgotten before each solve), then per stance kind solves
    until ``impossible`` stances were refused (a random torso roll and pitch, none for
    ``upright``, and the other ankle), each timed once; prints one line per kind."""
    from ..exceptions import InfeasibleStanceError

    rng = np.random.default_rng(seed + 7)
    out: dict = {}
    for kind in KINDS:
        times, passes, statuses = [], [], []
        for t in rows[kind][:count]:
            direction = rng.normal(size=3)
            com = np.array(t.com) + direction / np.linalg.norm(direction) * rng.uniform(0.04, 2.0)
            best = math.inf
            for _ in range(repeats):
                for space in (solver.paper.space, solver.paper.stance_model.space):
                    space.sample_cache.clear()
                start = time.perf_counter()
                r = solver.solve(com.tolist(), t.torso_rpy, **_solve_kwargs(t))
                best = min(best, time.perf_counter() - start)
            times.append(best)
            passes.append(r.iterations)
            statuses.append(r.status.value)
        times = np.array(times)
        f = out[kind] = {"median_ms": float(np.median(times) * 1e3), "p95_ms": float(np.percentile(times, 95) * 1e3),
                         "max_ms": float(times.max() * 1e3), "passes_median": float(np.median(passes)),
                         "statuses": {k: statuses.count(k) for k in sorted(set(statuses))}}
        f["ratio"] = f["median_ms"] * 1e3 / reachable_us[kind]
        print(f"  {LABELS[kind]:<44} unreachable ({count} targets 4 cm–2 m beyond, best of {repeats}): "
              f"median {f['median_ms']:.2f} ms, "
              f"p95 {f['p95_ms']:.2f} ms, max {f['max_ms']:.2f} ms, passes median {f['passes_median']:.0f} "
              f"{f['statuses']}; median {f['ratio']:.1f}× its reachable median")
    def side_by_side(pitched: bool):  # a random torso roll (and pitch) and ankle distance
        rpy = rng.uniform(-np.pi, np.pi, 2).tolist()
        d = float(np.exp(rng.uniform(np.log(1e-3), 0.0)))
        return (0.0, -d / 2.0, 0.2), rpy if pitched else [rpy[0], 0.0], {"feet": "planted", "ankle_distance": d}

    def anywhere(feet: str, support: str):  # a random torso roll/pitch, the other ankle 1 mm–1 m away
        rpy = rng.uniform(-np.pi, np.pi, 2).tolist() + ([0.0] if feet == "free" else [])
        d, angle = float(np.exp(rng.uniform(np.log(1e-3), 0.0))), float(rng.normal(0.0, 0.5))
        lift = float(rng.uniform(0.0, 0.2)) if support != "double" else 0.0  # mostly sideways; lifted, single
        other = (d * math.sin(angle) + (0.01 if support == "double" else 0.0), -d * math.cos(angle), lift)
        return (0.0, -d / 2.0, 0.2), rpy, {"feet": feet, "support": support, "other_ankle": other}

    for name, label, draw in (
            ("planted", "planted, double support", lambda: side_by_side(True)),
            ("step", "planted, step stance", lambda: anywhere("planted", "double")),
            ("single", "planted, left single support", lambda: anywhere("planted", "left")),
            ("free", "free feet, left single support", lambda: anywhere("free", "left")),
            ("upright", "planted, double, no torso pitch", lambda: side_by_side(False))):
        times, how, overlapped = [], {}, []
        while len(times) < impossible:
            com, rpy, kw = draw()
            start = time.perf_counter()
            try:
                solver.solve(com, rpy, **kw)
            except InfeasibleStanceError as error:
                times.append(time.perf_counter() - start)
                kind = refusal_kind(str(error))
                how[kind] = how.get(kind, 0) + 1
                overlapped.append(kind == "soles overlap")
        out["impossible_" + name] = _impossible_line(f"stance, {label} ({impossible} refused)", times, how, overlapped)
    return out


if __name__ == "__main__":  # pragma: no cover
    run_stance_benchmark()

