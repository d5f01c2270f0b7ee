"""SIGINT / SIGTERM handling as ``rclpy.init`` sets it up (SignalHandlerOptions.ALL).

On either signal every running context is shut down, which wakes the executors: a
spinning ``rclpy.spin`` then raises ExternalShutdownException. SIGINT afterwards goes on
to the previous Python handler (KeyboardInterrupt by default), so node mains that catch
``(KeyboardInterrupt, ExternalShutdownException)`` see one of them either way. Installed
even when SIGINT was ignored (a node started in the background by a shell script), so
``kill -INT`` stops nodes as it does under rclpy.
"""

from __future__ import annotations

import os
import signal
import threading
from enum import IntEnum
from types import FrameType
from typing import Any, Callable, Dict, Optional


class SignalHandlerOptions(IntEnum):
    """rclpy.signals.SignalHandlerOptions."""

    NO = 0
    SIGINT = 1
    SIGTERM = 2
    ALL = 3


_installed: Dict[int, Any] = {}  # signal number -> previous handler
_install_lock = threading.Lock()


def _shutdown_running_contexts() -> bool:
    from .context import _live_contexts  # late: context imports nothing from here

    any_running = False
    for context in list(_live_contexts):
        if context.ok():
            any_running = True
            try:
                context._shutdown_from_signal_handler()
            except Exception:  # noqa: BLE001 - keep handling the signal
                pass
    return any_running


def _on_sigint(signum: int, frame: Optional[FrameType]) -> None:
    _shutdown_running_contexts()
    previous = _installed.get(signal.SIGINT)
    if callable(previous):
        previous(signum, frame)
    elif previous == signal.SIG_DFL:
        raise KeyboardInterrupt


def _on_sigterm(signum: int, frame: Optional[FrameType]) -> None:
    if _shutdown_running_contexts():
        return  # the executors wake up and the node's main returns normally
    previous = _installed.get(signal.SIGTERM)
    if callable(previous):
        previous(signum, frame)
        return
    # Nothing of ours to stop: behave as if we never handled SIGTERM.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.kill(os.getpid(), signal.SIGTERM)


def install_signal_handlers(options: Any = None) -> None:
    """Install the handlers once per process (only possible from the main thread)."""
    chosen = SignalHandlerOptions.ALL if options is None else SignalHandlerOptions(int(options))
    if chosen == SignalHandlerOptions.NO or threading.current_thread() is not threading.main_thread():
        return
    wanted: Dict[int, Callable[[int, Optional[FrameType]], None]] = {}
    if chosen in (SignalHandlerOptions.SIGINT, SignalHandlerOptions.ALL):
        wanted[signal.SIGINT] = _on_sigint
    if chosen in (SignalHandlerOptions.SIGTERM, SignalHandlerOptions.ALL):
        wanted[signal.SIGTERM] = _on_sigterm
    with _install_lock:
        for signum, handler in wanted.items():
            if signum in _installed:
                continue
            previous = signal.signal(signum, handler)
            _installed[signum] = previous
