"""Loggers like rclpy's ``RcutilsLogger``: severities, per-call-site once / skip_first / throttle.

Output matches rcutils' default console format on stderr,
``[SEVERITY] [<unix seconds>.<9 digits>] [logger.name]: message``; the format honours
``RCUTILS_CONSOLE_OUTPUT_FORMAT`` ({severity} {name} {message} {time} {time_as_nanoseconds}
{file_name} {line_number} {function_name}) and ``RCUTILS_LOGGING_USE_STDOUT=1``.
"""

from __future__ import annotations

import inspect
import os
import sys
import threading
import time
from enum import IntEnum
from typing import Any, Dict, Optional, Tuple


class LoggingSeverity(IntEnum):
    """rcutils severities."""

    UNSET = 0
    DEBUG = 10
    INFO = 20
    WARN = 30
    ERROR = 40
    FATAL = 50


_LEVEL_NAMES = {"unset": LoggingSeverity.UNSET, "debug": LoggingSeverity.DEBUG,
                "info": LoggingSeverity.INFO, "warn": LoggingSeverity.WARN,
                "warning": LoggingSeverity.WARN, "error": LoggingSeverity.ERROR,
                "fatal": LoggingSeverity.FATAL}

_DEFAULT_FORMAT = "[{severity}] [{time}] [{name}]: {message}"
_lock = threading.Lock()
_default_level = LoggingSeverity.INFO
_logger_levels: Dict[str, LoggingSeverity] = {}


def _as_severity(level: Any) -> LoggingSeverity:
    if isinstance(level, str):
        try:
            return _LEVEL_NAMES[level.lower()]
        except KeyError:
            raise ValueError(f"unknown logging severity {level!r}") from None
    return LoggingSeverity(level)


def set_logger_level(name: str, level: Any) -> None:
    """Set the threshold of logger ``name`` (and, by inheritance, its children)."""
    with _lock:
        _logger_levels[name] = _as_severity(level)


def set_default_level(level: Any) -> None:
    """Threshold for loggers without a level of their own or of an ancestor."""
    global _default_level
    with _lock:
        _default_level = _as_severity(level)


def apply_log_levels(levels: Dict[Optional[str], str]) -> None:
    """Apply ``--log-level`` settings (key None = the default level)."""
    for name, level in levels.items():
        if name is None:
            set_default_level(level)
        else:
            set_logger_level(name, level)


def get_effective_level(name: str) -> LoggingSeverity:
    """The level of the nearest ancestor (``a.b`` -> ``a.b``, ``a``) that has one."""
    with _lock:
        candidate = name
        while candidate:
            level = _logger_levels.get(candidate)
            if level is not None and level != LoggingSeverity.UNSET:
                return level
            candidate = candidate.rpartition(".")[0]
        return _default_level


class _CallSiteState:
    __slots__ = ("calls", "last_logged_ns", "features")

    def __init__(self, features: Tuple[Any, ...]) -> None:
        self.calls = 0
        self.last_logged_ns: Optional[int] = None
        self.features = features


class RcutilsLogger:
    """A named logger. ``info(msg, once=..., skip_first=..., throttle_duration_sec=...)``."""

    def __init__(self, name: str = "") -> None:
        self.name = name
        self._call_sites: Dict[Tuple[str, int, str], _CallSiteState] = {}
        self._sites_lock = threading.Lock()

    def get_child(self, name: str) -> "RcutilsLogger":
        if not name:
            raise ValueError("Child logger name must not be empty.")
        return RcutilsLogger(f"{self.name}.{name}" if self.name else name)

    def set_level(self, level: Any) -> None:
        set_logger_level(self.name, level)

    def get_effective_level(self) -> LoggingSeverity:
        return get_effective_level(self.name)

    def is_enabled_for(self, severity: Any) -> bool:
        return _as_severity(severity) >= self.get_effective_level()

    def log(self, message: Any, severity: Any, **kwargs: Any) -> bool:
        """Log ``message``; True when it was emitted. See the class doc for the filters."""
        severity = _as_severity(severity)
        return self._log(str(message), severity, kwargs, stack_depth=2)

    def debug(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.DEBUG, kwargs, stack_depth=2)

    def info(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.INFO, kwargs, stack_depth=2)

    def warning(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.WARN, kwargs, stack_depth=2)

    def warn(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.WARN, kwargs, stack_depth=2)

    def error(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.ERROR, kwargs, stack_depth=2)

    def fatal(self, message: Any, **kwargs: Any) -> bool:
        return self._log(str(message), LoggingSeverity.FATAL, kwargs, stack_depth=2)

    def _log(self, message: str, severity: LoggingSeverity, kwargs: Dict[str, Any],
             stack_depth: int) -> bool:
        once = bool(kwargs.pop("once", False))
        skip_first = bool(kwargs.pop("skip_first", False))
        throttle_sec = kwargs.pop("throttle_duration_sec", None)
        kwargs.pop("throttle_time_source_type", None)  # always the steady clock here
        if kwargs:
            raise TypeError(f"unsupported logging arguments: {', '.join(sorted(kwargs))}")
        if throttle_sec is not None and float(throttle_sec) < 0:
            raise ValueError("throttle_duration_sec must be >= 0")

        frame = inspect.currentframe()
        for _ in range(stack_depth):
            frame = frame.f_back if frame is not None else None
        site = (frame.f_code.co_filename, frame.f_lineno, frame.f_code.co_name) if frame else ("", 0, "")
        del frame

        if not (once or skip_first or throttle_sec is not None):
            if severity < self.get_effective_level():
                return False
            _emit(self.name, severity, message, site)
            return True

        features = (once, skip_first, throttle_sec)
        with self._sites_lock:
            state = self._call_sites.get(site)
            if state is None or state.features != features:
                # A call site's filters keep their state for as long as its settings stay put.
                state = self._call_sites[site] = _CallSiteState(features)
            state.calls += 1
            # Filters apply in rclpy's order; each call counts, emitted or not.
            if once and state.calls > 1:
                return False
            if skip_first and state.calls == 1:
                return False
            now_ns = time.monotonic_ns()
            if throttle_sec is not None and state.last_logged_ns is not None:
                if now_ns - state.last_logged_ns < int(float(throttle_sec) * 1e9):
                    return False
            if severity < self.get_effective_level():
                return False
            state.last_logged_ns = now_ns
        _emit(self.name, severity, message, site)
        return True


def _emit(name: str, severity: LoggingSeverity, message: str, site: Tuple[str, int, str]) -> None:
    now_ns = time.time_ns()
    fields = {
        "severity": severity.name,
        "name": name,
        "message": message,
        "time": f"{now_ns // 1_000_000_000}.{now_ns % 1_000_000_000:09d}",
        "time_as_nanoseconds": str(now_ns),
        "file_name": site[0],
        "line_number": str(site[1]),
        "function_name": site[2],
    }
    line = os.environ.get("RCUTILS_CONSOLE_OUTPUT_FORMAT") or _DEFAULT_FORMAT
    for key, value in fields.items():
        line = line.replace("{" + key + "}", value)
    stream = sys.stdout if os.environ.get("RCUTILS_LOGGING_USE_STDOUT") == "1" else sys.stderr
    try:
        stream.write(line + "\n")
        stream.flush()
    except (ValueError, OSError):
        pass  # a closed stream (interpreter shutdown, pipe gone) must not break a node


_loggers: Dict[str, RcutilsLogger] = {}


def get_logger(name: str) -> RcutilsLogger:
    """The logger called ``name`` (shared, so call-site filters persist)."""
    with _lock:
        logger = _loggers.get(name)
        if logger is None:
            logger = _loggers[name] = RcutilsLogger(name)
        return logger
