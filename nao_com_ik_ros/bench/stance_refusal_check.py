"""Refusals of impossible stances against a search far more thorough than a solve's.

``refusal_check`` solves random requests (half of them absurd), and every stance that
``solve()`` refuses with ``InfeasibleStanceError`` is searched again by
``thorough_search`` (a dense joint-space sampler, then many projection steps from its
nearest samples and the nominal torso position): a posture found there is a false
refusal. Counted by the kind of refusal (proved from the geometry, the sampled check,
zoomed in, the projections). A measurement for ``stance_verdict``'s thresholds, not a
test; prints its figures.

    python -m nao_com_ik_ros.bench.stance_refusal_check [count] [seed]
"""
from __future__ import annotations

import math
import sys

import numpy as np

from ..solver.stances.stance_postures import StancePostures

def thorough_search(modes, ps, sampler, starts: int = 16, steps: int = 40):
    """A posture of a planted stance ``ps`` by a search far more thorough than a solve's: a
    dense sampler (``stance_witness.PostureSampler`` with fine grids), then ``steps``
    projection steps (``StanceModes.project``) from each of its ``starts`` least violating
    samples and from the nominal torso position at five heights. Returns a feasible
    posture or None."""
    from ..solver.stances.planted_surface import PostureSurface
    from ..solver.verdicts.stance_verdict import StanceVerdicts
    from ..solver.verdicts.stance_witness import Candidate

    verdicts = StanceVerdicts(modes.sm, modes.geometry)
    verdicts.sampler = sampler
    sampler.keep_nearest = starts
    found = verdicts.witness(ps)
    if found is not None:
        return found
    candidates = list(sampler.nearest)
    if ps.pitch == 0.0 and ps.yaw_targets[0] == ps.yaw_targets[1]:
        sampler.free(ps.roll, 0.0, ps.yaw_targets[0], 0.0, ps.ankles)  # the free-feet samples of verdicts.witness
        candidates += sampler.nearest
    yaw = 0.5 * (ps.yaw_targets[0] + ps.yaw_targets[1])
    nominal = modes.nominal_position(ps, yaw)
    for dz in (0.0, -0.02, -0.04, -0.06, 0.015):
        candidates.append(Candidate((nominal[0], nominal[1], nominal[2] + dz), yaw, 0.0, 0.0))
    surface = PostureSurface(ps)
    for c in candidates:
        ev = surface.at(c.p, guess=(c.psi, c.hyp))
        if ev.feasible:
            return ev
        if ev.violation != math.inf:
            found = modes.project(surface, ev, steps)
            if found is not None:
                return found
    return None


def thorough_free_search(paper, spec, rpy, sampler, starts: int = 16, steps: int = 40):
    """:func:`thorough_search` for a free-feet stance (``spec``, torso ``rpy``) of the
    paper's mode ``paper``: the dense sampler's free-feet samples (zoomed in on), then
    ``steps`` projection steps (``TorsoSpace.project``) from its ``starts`` least violating
    samples and from the nominal torso position at five heights."""
    from ..kinematics.rotations import rpy_entries
    from ..solver.verdicts.stance_witness import REFINE_LEVELS

    space = paper.space
    stance = space.stance((0.0, 0.0, 0.0), rpy_entries(*rpy), spec.ankles, paper.zero_pose_moment)
    sampler.keep_nearest = starts
    found = sampler.free(rpy[0], rpy[1], rpy[2], paper.hip_yaw_pitch, spec.ankles)
    candidates = [found] if found is not None else sampler.refine(REFINE_LEVELS) + list(sampler.nearest)
    starts_p = [c.p for c in candidates]
    nominal = paper.nominal_torso_position(stance.r, spec.ankles)
    starts_p += [(nominal[0], nominal[1], nominal[2] + dz) for dz in (0.0, -0.02, -0.04, -0.06, 0.015)]
    for p in starts_p:
        found = space.project(stance, p, steps)
        if found is not None:
            return found
    return None


def refusal_kind(message: str) -> str:
    """How a planted stance was refused, from its error message: "proved" (the geometry's necessary
    conditions, or the ankles beyond the legs' span), "sampled" (the sampler's nearest miss),
    "zoomed" (the same after zooming in), "projections" (undecided: the projections failed),
    "soles overlap" (the feet's placement alone)."""
    if "the soles overlap by" in message:
        return "soles overlap"
    if "(zoomed in)" in message:
        return "zoomed"
    if "no sample of the legs" in message:
        return "sampled"
    return "projections" if "(binding:" in message else "proved"


def random_request(rng: np.random.Generator, absurd: bool) -> tuple:
    """One stance-mode request: absurd (torso roll/pitch ±π, ankles 1 mm–1 m apart, other
    foot yaw ±π) or plausible (roll/pitch ~ N(0, 0.3), the other ankle near its usual place)."""
    feet = "planted" if rng.random() < 0.6 else "free"
    support = str(rng.choice(["double", "left", "right"]))
    sign = 1.0 if support == "right" else -1.0
    if absurd:
        rpy = rng.uniform(-np.pi, np.pi, 2).tolist()
        d, angle = float(np.exp(rng.uniform(np.log(1e-3), 0.0))), float(rng.normal(0.0, 0.5))
        z = float(rng.uniform(0.0, 0.2)) if support != "double" and rng.random() < 0.6 else 0.0
        yaw = float(rng.uniform(-np.pi, np.pi))
    else:
        rpy = rng.normal(0.0, 0.3, 2).tolist()
        d, angle = float(rng.uniform(0.03, 0.25)), float(rng.normal(0.0, 0.4))
        z = float(rng.uniform(0.0, 0.08)) if support != "double" else 0.0
        yaw = float(rng.normal(0.0, 0.3))
    other = (d * math.sin(angle) + (0.01 if support == "double" and feet == "free" else 0.0),
             sign * d * math.cos(angle), z)
    kw = {"feet": feet, "support": support, "other_ankle": other}
    if feet == "planted" and rng.random() < 0.5:
        kw["other_foot_yaw"] = yaw
    if feet == "free":
        rpy.append(float(rng.normal(0.0, 0.3)))
    return (0.0, sign * d / 2.0, 0.2), tuple(rpy), kw


def refusal_check(count: int = 2000, seed: int = 3, model: str = "v40") -> dict:
    """``count`` random requests (half absurd), each solved; every refusal is searched again
    by :func:`thorough_search`. Prints how many refusals it finds a posture for (false
    refusals), by the kind of refusal (proved from the geometry, the sampled check, the
    projections), and how often a stance was left to the projections."""
    from ..exceptions import InfeasibleStanceError
    from ..solver import ComIkSolver
    from ..solver.stances.stance_spec import stance_spec
    from ..solver.verdicts.stance_witness import PostureSampler

    solver = ComIkSolver(model=model)
    modes = solver.stance_modes
    dense = PostureSampler(modes.sm, (31, 25, 15), (17, 12, 8, 40))  # finer than any grid a solve uses
    rng = np.random.default_rng(seed)
    counts = {"requests": count, "postures": 0, "refused": 0, "false": 0}
    kinds: dict = {}
    false: list = []
    for i in range(count):
        com, rpy, kw = random_request(rng, i % 2 == 1)
        try:
            solver.solve(com, rpy, **kw)
            counts["postures"] += 1
            continue
        except InfeasibleStanceError as error:
            message = str(error)
        counts["refused"] += 1
        kind = refusal_kind(message)
        if kind == "soles overlap":  # refused whatever the legs could do: nothing to search for
            kinds.setdefault(kind, [0, 0])[0] += 1
            continue
        spec = stance_spec(kw["feet"], kw["support"], None, kw["other_ankle"], kw.get("other_foot_yaw"))
        if spec.feet == "free":  # the paper's mode's sampled check, whichever way it refused
            kind = "free feet"
            found = thorough_free_search(solver.paper, spec, rpy, dense) is not None
        else:
            ps = StancePostures(modes.sm, rpy[0], rpy[1], spec.ankles, spec.foot_yaw_targets,
                                modes.sm.fixed_moment(None), com)
            found = thorough_search(modes, ps, dense) is not None
        k = kinds.setdefault(kind, [0, 0])
        k[0] += 1
        k[1] += found
        counts["false"] += found
        if found:
            false.append((com, rpy, kw, kind))
    counts["by_kind"] = kinds
    counts["false_requests"] = false
    counts["verdicts"] = dict(modes.verdicts.counts)
    searched = counts["refused"] - kinds.get("soles overlap", [0])[0]
    counts["false_fraction"] = counts["false"] / max(searched, 1)
    print(f"  refusals against a thorough search ({count} random requests, half absurd): {counts['refused']} "
          f"refused, {searched} of them not for overlapping soles, a posture found for {counts['false']} "
          f"({counts['false_fraction'] * 100:.2f} %); by kind (refused, posture found): {kinds}; "
          f"verdicts without iterating (stances and their blame's variants): {counts['verdicts']}")
    return counts


if __name__ == "__main__":  # pragma: no cover
    refusal_check(*(int(a) for a in sys.argv[1:3]))
