"""Calls that may take longer than a tick allows, run a slice of time at a time (no ROS).

The com_ik node's tick may spend only ``time_budget_per_tick`` solving, but a cold solve (an
unreachable verdict) can take several times that. A call here is ``function(checkpoint)``,
and it invokes ``checkpoint()`` between its steps (``ComIkSolver.solve(checkpoint=...)``
does, between passes).

* :func:`call_within` runs a call on the calling thread and abandons it at the first
  checkpoint past the slice. Most calls end well within it, and this costs nothing.
* :class:`SlicedRunner` runs a call on a daemon worker thread: :meth:`SlicedRunner.run`
  lets it run for a slice and returns when it has ended or when a checkpoint finds too
  little of the slice left for another step as long as the recent ones (so a slice is
  overrun by a fraction of a step, not by one); that checkpoint then blocks until the next
  slice. Control is handed over under a condition variable, so exactly one of the two
  threads runs at any time: the call competes with nothing for the GIL, and while it is
  paused the caller may do anything that shares no mutable state with it.
  :meth:`SlicedRunner.cancel` makes the paused checkpoint raise a private exception, so the
  call unwinds and its result is dropped.

Each handover wakes the other thread (some 10–50 µs), so calls that mostly end within a
slice are better run by :func:`call_within`, and only those that need more handed on.
"""
from __future__ import annotations

import math
import threading
import time
import weakref
from typing import Any, Callable, Optional

Checkpoint = Callable[[], None]

_CALLER, _WORKER = "caller", "worker"
#: how fast a long step between checkpoints is forgotten (per checkpoint) when the
#: runner judges whether another step fits in the slice
STEP_DECAY = 0.7
_JOIN_TIMEOUT = 5.0  #: s to wait for the worker to end on close (it ends at once unless hung)


class _Stop(BaseException):
    """Raised at a checkpoint to end a call: abandoned or cancelled. A BaseException, so
    that no ``except Exception`` in the call can swallow it."""


def call_within(function: Callable[[Checkpoint], Any], seconds: float,
                clock: Callable[[], float] = time.perf_counter) -> tuple[bool, Any]:
    """Call ``function(checkpoint)`` here for a slice of ``seconds`` (``clock`` units):
    (True, its return value), or (False, None) if a checkpoint found the slice used up (the
    call is abandoned there). Its own exceptions propagate."""
    end = clock() + seconds

    def checkpoint() -> None:
        if clock() >= end:
            raise _Stop

    try:
        return True, function(checkpoint)
    except _Stop:
        return False, None


class _Shared:
    """What the worker thread and its runner share. The thread holds no reference to the
    runner, so a runner nobody uses any more is collected and its thread stopped."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self.condition = threading.Condition()
        self.turn = _CALLER
        self.clock = clock
        self.function: Optional[Callable[[Checkpoint], Any]] = None  #: to start at the next slice
        self.running = False  #: a call has started and not ended
        self.seconds = 0.0  #: the slice granted (clock units)
        self.slice_end = -math.inf
        self.mark = -math.inf  #: clock at the last checkpoint (or the slice's start)
        self.step = 0.0  #: the recent steps' length between checkpoints, a decaying maximum
        self.cancelled = False
        self.closed = False
        self.outcome: Optional[tuple[bool, Any]] = None  #: (returned, value or exception)
        self.thread: Optional[threading.Thread] = None

    def pass_turn(self, to: str, mine: str) -> None:
        """Give the other thread its turn and wait until it gives this one back."""
        with self.condition:
            self.turn = to
            self.condition.notify_all()
            while self.turn != mine:
                self.condition.wait()

    def begin_slice(self) -> None:
        # counted from when the worker runs: the handover is not the call's time
        self.mark = self.clock()
        self.slice_end = self.mark + self.seconds

    def checkpoint(self) -> None:
        """The call's checkpoint: returns at once while the slice has room for a step as
        long as the recent ones; else pauses until the next slice, or raises
        :class:`_Stop` if the call was cancelled meanwhile."""
        if not self.cancelled:
            now = self.clock()
            self.step = max(now - self.mark, STEP_DECAY * self.step)
            self.mark = now
            if now + self.step < self.slice_end:
                return
            self.pass_turn(_CALLER, _WORKER)
            if not self.cancelled:
                self.begin_slice()
                return
        raise _Stop


def _serve(shared: _Shared) -> None:
    """The worker thread: run each call it is handed, hand back at its end."""
    with shared.condition:
        while shared.turn != _WORKER:
            shared.condition.wait()
    while not shared.closed:
        function, shared.function = shared.function, None
        shared.begin_slice()
        outcome: Optional[tuple[bool, Any]]
        try:
            outcome = (True, function(shared.checkpoint)) if function is not None else None
        except _Stop:
            outcome = None
        except BaseException as exc:  # noqa: BLE001  the caller gets it from result()
            outcome = (False, exc)
        function = None  # the call's references go now, not at the next call
        shared.outcome, shared.running = outcome, False
        shared.pass_turn(_CALLER, _WORKER)


def _stop(shared: _Shared) -> None:
    """End a call in progress and the worker thread (from the caller's side)."""
    thread = shared.thread
    if thread is threading.current_thread():
        shared.cancelled = shared.closed = True  # collected on the worker: it ends by itself
        return
    if shared.running:
        shared.cancelled = True
        shared.pass_turn(_WORKER, _CALLER)
    shared.function, shared.cancelled, shared.closed = None, False, True
    if thread is not None and thread.is_alive():
        with shared.condition:
            shared.turn = _WORKER
            shared.condition.notify_all()
        thread.join(_JOIN_TIMEOUT)


class SlicedRunner:
    """Runs one call at a time, ``function(checkpoint)``, on a worker thread, a slice at a time.

    ``clock`` (s, default ``time.perf_counter``) measures the slices; tests inject a fake
    one. The worker thread starts here (starting one takes up to a millisecond, which no
    tick should pay) and waits for calls; it ends with :meth:`close`, or when the runner is
    collected.
    """

    def __init__(self, clock: Callable[[], float] = time.perf_counter, name: str = "sliced-solve") -> None:
        shared = self._shared = _Shared(clock)
        shared.thread = threading.Thread(target=_serve, args=(shared,), name=name, daemon=True)
        shared.thread.start()
        self.slices = 0  #: slices the current (or last) call has been given
        self._finalizer = weakref.finalize(self, _stop, shared)

    @property
    def busy(self) -> bool:
        """A call is started (or waiting for its first slice) and has not ended."""
        return self._shared.function is not None or self._shared.running

    def start(self, function: Callable[[Checkpoint], Any]) -> None:
        """Take ``function`` as the call to run from the next slice on (cancelling any
        call in progress)."""
        self.cancel()
        shared = self._shared
        if shared.closed:
            raise RuntimeError("the runner is closed")
        shared.function, shared.outcome = function, None
        self.slices = 0

    def run(self, seconds: float) -> bool:
        """Let the call run for a slice of ``seconds`` (clock units; at least up to its next
        checkpoint); returns whether it has ended (then :meth:`result` has its outcome)."""
        shared = self._shared
        if not self.busy:
            return True
        shared.seconds, shared.running = float(seconds), True
        self.slices += 1
        shared.pass_turn(_WORKER, _CALLER)
        return not shared.running

    def result(self) -> Any:
        """The ended call's return value; raises the exception it raised."""
        outcome = self._shared.outcome
        if outcome is None:
            raise RuntimeError("no call has ended")
        returned, value = outcome
        if returned:
            return value
        raise value

    def cancel(self) -> None:
        """Drop the call in progress: a paused call unwinds from its checkpoint (before this
        returns); one not yet started never starts."""
        shared = self._shared
        shared.function = None
        if shared.running:
            shared.cancelled = True
            shared.pass_turn(_WORKER, _CALLER)
            shared.cancelled = False
        shared.outcome = None

    def close(self) -> None:
        """Cancel any call and end the worker thread; the runner cannot be used after."""
        self._finalizer()
