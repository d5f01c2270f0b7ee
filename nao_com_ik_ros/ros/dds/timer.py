"""Periodic timers on the monotonic clock, with rcl's timing rules.

A timer is due every ``period`` from its creation (or last reset). When a callback ran
late by more than a whole period, the missed calls are skipped, not bunched up (as
``rcl_timer_call`` does), so a slow tick never causes a burst.
"""

from __future__ import annotations

import threading
import time
from typing import Callable, Optional

from .clock import S_TO_NS


class Timer:
    """Like ``rclpy.timer.Timer``: ``cancel()``, ``reset()``, ``is_ready()``, ``timer_period_ns``."""

    def __init__(self, callback: Callable[[], None], timer_period_ns: int, *,
                 autostart: bool = True, on_change: Optional[Callable[[], None]] = None) -> None:
        if timer_period_ns < 0:
            raise ValueError("timer period must not be negative")
        self.callback = callback
        self._period_ns = int(timer_period_ns)
        self._lock = threading.Lock()
        self._canceled = not autostart
        self._destroyed = False
        now = time.monotonic_ns()
        self._last_call_ns = now
        self._next_call_ns = now + self._period_ns
        self._on_change = on_change  # wakes the executor when the schedule changes

    @property
    def timer_period_ns(self) -> int:
        """Period [ns]."""
        return self._period_ns

    @timer_period_ns.setter
    def timer_period_ns(self, value: int) -> None:
        with self._lock:
            self._period_ns = int(value)
            self._next_call_ns = self._last_call_ns + self._period_ns
        self._notify()

    def is_canceled(self) -> bool:
        return self._canceled

    def cancel(self) -> None:
        self._canceled = True

    def reset(self) -> None:
        """Restart the period from now (and un-cancel)."""
        with self._lock:
            now = time.monotonic_ns()
            self._canceled = False
            self._last_call_ns = now
            self._next_call_ns = now + self._period_ns
        self._notify()

    def is_ready(self, now_ns: Optional[int] = None) -> bool:
        if self._canceled or self._destroyed:
            return False
        return (time.monotonic_ns() if now_ns is None else now_ns) >= self._next_call_ns

    def time_until_next_call(self) -> Optional[int]:
        """[ns] until due (<= 0 when due), None when canceled."""
        if self._canceled or self._destroyed:
            return None
        return self._next_call_ns - time.monotonic_ns()

    def time_since_last_call(self) -> int:
        """[ns] since the last call (or creation / reset)."""
        return time.monotonic_ns() - self._last_call_ns

    @property
    def next_call_ns(self) -> Optional[int]:
        """Monotonic time [ns] of the next call; None when it will not fire."""
        if self._canceled or self._destroyed:
            return None
        return self._next_call_ns

    def _take_call(self) -> bool:
        """Advance the schedule for one call; False when the timer is not (any more) due."""
        with self._lock:
            if self._canceled or self._destroyed:
                return False
            now = time.monotonic_ns()
            if now < self._next_call_ns:
                return False
            self._last_call_ns = now
            if self._period_ns == 0:
                self._next_call_ns = now
            else:
                missed = (now - self._next_call_ns) // self._period_ns
                self._next_call_ns += (missed + 1) * self._period_ns
            return True

    def _execute(self) -> None:
        if self._take_call():
            self.callback()

    def destroy(self) -> None:
        self._destroyed = True
        self._notify()

    def _notify(self) -> None:
        if self._on_change is not None:
            self._on_change()

    def __repr__(self) -> str:
        return f"Timer(period={self._period_ns / S_TO_NS:g} s, canceled={self._canceled})"
