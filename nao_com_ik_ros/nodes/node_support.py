"""Keeping the nodes' callbacks quiet and alive: per-reason log throttling, guarded calls.

rclpy's own ``throttle_duration_sec`` throttles per call site, so one frequent reason would
hide every other reason logged from the same line; :class:`LogThrottle` keys on the reason.
:func:`call_guarded` runs a callback's work so an unexpected error is logged, not raised
(an exception escaping a callback would stop the executor, and the node with it).
"""
from __future__ import annotations

import time
from typing import Callable


class LogThrottle:
    """At most one log line per ``key`` every ``period`` seconds."""

    def __init__(self, period: float = 1.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.period = period
        self._clock = clock
        self._last: dict[str, float] = {}
        self.suppressed: dict[str, int] = {}

    def ready(self, key: str) -> bool:
        """True when a line for ``key`` may be logged now (and then counts it as logged)."""
        now = self._clock()
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self.suppressed[key] = self.suppressed.get(key, 0) + 1
            return False
        self._last[key] = now
        return True

    def take_suppressed(self, key: str) -> int:
        """How many lines for ``key`` were dropped since the last one logged."""
        return self.suppressed.pop(key, 0)


def call_guarded(logger, throttle: LogThrottle, what: str, function, *args) -> None:
    """``function(*args)``; an unexpected error goes to ``logger.error`` (throttled per ``what``)."""
    try:
        function(*args)
    except Exception as exc:  # noqa: BLE001
        if throttle.ready(f"internal:{what}"):
            logger.error(f"{what}: unexpected {type(exc).__name__}: {exc}")
