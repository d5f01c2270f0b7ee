"""The sliced runner (``nodes/sliced_solve``) and the solver's checkpoint hook, without ROS:
a call runs to its end, or over several slices with the same result as a direct call; a
cancelled call unwinds; a call's exception surfaces; no thread is left behind. Slices are
counted on an injected clock, never timed."""
from __future__ import annotations

import gc
import threading

import numpy as np
import pytest

from nao_com_ik_ros import ComIkSolver
from nao_com_ik_ros.bench import solver_benchmark as bench
from nao_com_ik_ros.model import LEG_JOINT_NAMES
from nao_com_ik_ros.nodes.sliced_solve import SlicedRunner, call_within


class StepClock:
    """A clock that moves on by ``step`` every time it is read: a slice of ``k`` steps lets
    a call pass about ``k`` checkpoints, whatever the machine."""

    def __init__(self, step: float = 1.0) -> None:
        self.t, self.step, self.reads = 0.0, step, 0

    def __call__(self) -> float:
        self.t += self.step
        self.reads += 1
        return self.t


def counting(steps: int, log: list):
    """A call of ``steps`` steps, a checkpoint after each; it logs what it did."""
    def call(checkpoint):
        try:
            for i in range(steps):
                log.append(i)
                checkpoint()
            return sum(log)
        finally:
            log.append("unwound")
    return call


def _workers(name: str) -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == name]


def test_a_short_call_ends_in_one_slice():
    runner = SlicedRunner(StepClock(), name="t-short")
    try:
        log: list = []
        runner.start(counting(3, log))
        assert runner.busy
        assert runner.run(100.0)
        assert runner.result() == 3 and runner.slices == 1 and not runner.busy
    finally:
        runner.close()


def test_a_long_call_resumes_over_slices_to_the_same_result():
    runner = SlicedRunner(StepClock(), name="t-long")
    try:
        log: list = []
        runner.start(counting(20, log))
        ended = [runner.run(4.0) for _ in range(30) if runner.busy]
        assert ended[-1] and not any(ended[:-1])
        assert runner.slices == len(ended) > 4
        assert runner.result() == sum(range(20))
        assert log == list(range(20)) + ["unwound"]
    finally:
        runner.close()


def test_a_slice_pauses_before_a_step_as_long_as_the_last_would_overrun_it():
    """Steps of 4 clock units in slices of 10: a step at 8 would end at 12, past the slice, so
    each slice runs two steps and ends within its time (pausing only past the end would run
    three and overrun by 2)."""
    clock = StepClock()
    runner = SlicedRunner(clock, name="t-room")
    try:
        log: list = []

        def call(checkpoint):
            for i in range(12):
                for _ in range(3):  # the step's work: three reads, and the checkpoint's own
                    clock()
                log.append(i)
                checkpoint()
            return len(log)

        runner.start(call)
        per_slice = []
        while runner.busy:
            before = len(log)
            runner.run(10.0)
            per_slice.append(len(log) - before)
        assert runner.result() == 12
        assert per_slice == [2] * 6 + [0]  # the last slice only returns from the last checkpoint
    finally:
        runner.close()


def test_cancel_unwinds_the_paused_call_and_the_worker_serves_the_next():
    runner = SlicedRunner(StepClock(), name="t-cancel")
    try:
        log: list = []
        runner.start(counting(50, log))
        assert not runner.run(3.0)
        assert log[-1] != "unwound"
        runner.cancel()  # returns once the call has unwound
        assert log[-1] == "unwound" and not runner.busy
        with pytest.raises(RuntimeError):
            runner.result()
        again: list = []
        runner.start(counting(2, again))
        assert runner.run(100.0) and runner.result() == 1
        # starting a new call cancels the one in progress
        first: list = []
        runner.start(counting(50, first))
        assert not runner.run(2.0)
        runner.start(counting(1, []))
        assert first[-1] == "unwound"
    finally:
        runner.close()


def test_the_calls_exception_surfaces():
    def failing(checkpoint):
        checkpoint()
        raise ValueError("bad request")

    runner = SlicedRunner(StepClock(), name="t-error")
    try:
        runner.start(failing)
        assert runner.run(100.0)
        with pytest.raises(ValueError, match="bad request"):
            runner.result()
    finally:
        runner.close()


def test_close_and_collection_end_the_worker_thread():
    runner = SlicedRunner(StepClock(), name="t-close")
    runner.start(counting(50, []))
    assert not runner.run(2.0)
    runner.close()  # with a call paused
    assert not _workers("t-close")
    with pytest.raises(RuntimeError):
        runner.start(counting(1, []))
    dropped = SlicedRunner(StepClock(), name="t-dropped")
    dropped.start(counting(50, []))
    assert not dropped.run(2.0)
    del dropped
    gc.collect()
    assert not _workers("t-dropped")


def test_call_within_ends_or_abandons_at_the_first_checkpoint_past_the_slice():
    log: list = []
    assert call_within(counting(3, log), 100.0, StepClock()) == (True, 3)
    log = []
    assert call_within(counting(10, log), 3.0, StepClock()) == (False, None)
    assert 1 <= len([v for v in log if v != "unwound"]) <= 3 and log[-1] == "unwound"
    with pytest.raises(ZeroDivisionError):
        call_within(lambda checkpoint: 1 / 0, 1.0, StepClock())


def _far_requests(feet: str, count: int):
    solver = ComIkSolver("v50")
    targets = bench.random_unreachable_targets(solver, count, 7)
    for com, rpy, d in zip(targets.coms, targets.torso_rpys, targets.ankle_distances):
        if feet == "free":
            yield dict(com=com, torso_rpy=rpy, ankle_distance=float(d))
        else:
            yield dict(com=com, torso_rpy=rpy[:2], feet="planted", other_ankle=(0.0, -float(d), 0.0))


def _same(a, b) -> bool:
    return (str(a.status) == str(b.status) and a.iterations == b.iterations
            and all(a.joint_positions[n] == b.joint_positions[n] for n in LEG_JOINT_NAMES))


@pytest.mark.parametrize("feet", ["free", "planted"])
def test_solve_paused_at_every_checkpoint_gives_solves_answer(feet):
    """A cold solve of a far target run a checkpoint or two per slice takes many slices and
    gives solve()'s answer to the bit; a no-op checkpoint changes nothing either."""
    solver = ComIkSolver("v50")
    runner = SlicedRunner(StepClock(), name="t-solve")
    try:
        for request in _far_requests(feet, 4):
            direct = solver.solve(**request)
            assert _same(solver.solve(**request, checkpoint=lambda: None), direct)
            runner.start(lambda checkpoint: solver.solve(**request, checkpoint=checkpoint))
            while not runner.run(2.0):
                pass
            assert runner.slices > 1
            assert _same(runner.result(), direct)
            np.testing.assert_array_equal(runner.result().com, direct.com)
    finally:
        runner.close()


@pytest.mark.parametrize("feet", ["free", "planted"])
def test_checkpoint_only_in_the_parts_without_a_deadline(feet):
    """A warm-started solve with a time budget calls the checkpoint only in the cold
    re-solve after a stall (the answer then is the cold solve's with the same pass
    budget); its answer is the same with or without one."""
    solver = ComIkSolver("v50")
    for request in _far_requests(feet, 3):
        cold = solver.solve(**request)
        calls = []
        warm = solver.solve(**request, initial=cold, max_iterations=3, time_budget=1.0,
                            checkpoint=lambda: calls.append(1))
        assert _same(warm, solver.solve(**request, initial=cold, max_iterations=3, time_budget=1.0))
        if calls:
            assert _same(warm, solver.solve(**request, max_iterations=3))
        else:
            assert str(warm.status) != "unreachable"
        reachable = dict(request, com=cold.com)  # a COM the solver itself reached
        calls.clear()
        solver.solve(**reachable, max_iterations=50, time_budget=1.0, checkpoint=lambda: calls.append(1))
        assert not calls
