"""The measurement tools run against the solver as it is: ``make bench``'s pass timing and
the refusal check (its thorough searches of planted and free-feet stances), at tiny sizes."""
from __future__ import annotations

import math

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.bench import solver_benchmark
from nao_com_ik_ros.bench.stance_refusal_check import refusal_check


def test_pass_timing_runs_on_reachable_targets() -> None:
    solver = ComIkSolver(model="v40")
    targets = solver_benchmark.random_reachable_targets(solver, 3, 1)
    times = solver_benchmark._pass_time(solver, targets, 4)
    assert len(times) == 3 and all(math.isfinite(t) and t > 0.0 for t in times)


def test_refusal_check_searches_every_refusal_of_both_kinds() -> None:
    counts = refusal_check(40, 79)
    assert counts["postures"] + counts["refused"] == 40
    kinds = counts["by_kind"]
    assert sum(refused for refused, _ in kinds.values()) == counts["refused"]
    assert "free feet" in kinds and set(kinds) - {"free feet", "soles overlap"}  # both kinds searched
    assert counts["false"] == sum(found for _, found in kinds.values()) <= counts["refused"]
