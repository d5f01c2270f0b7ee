"""What a closed-loop run records (no matplotlib): :class:`ClosedLoopRecording`.

The demo (``demo_commander``) and the in-process loop (``offline_loop``) both fill one.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

Vector = tuple[float, float, float]

#: Rows of the status strip, top to bottom.
STATUS_ROWS = ("converged", "max_iterations", "unreachable", "error")


@dataclass
class ClosedLoopRecording:
    """A closed-loop run, sampled: measured COM samples and solver status reports.

    ``t[i]``, ``target[i]``, ``measured[i]`` belong together (one sample of the simulated
    robot's measured COM, ``nao_sim/com``, and the target active then); ``status_t[k]``,
    ``status_level[k]`` (0 OK, 1 WARN, 2 ERROR) and ``status_text[k]`` (the solver status
    key of ``com_ik/status``: converged / max_iterations / unreachable / none) are one
    status report; ``steps`` lists (start time, name) of each target. Times in s from
    the start, positions in m in W.
    """

    t: list[float] = field(default_factory=list)
    target: list[Vector] = field(default_factory=list)
    measured: list[Vector] = field(default_factory=list)
    status_t: list[float] = field(default_factory=list)
    status_level: list[int] = field(default_factory=list)
    status_text: list[str] = field(default_factory=list)
    steps: list[tuple[float, str]] = field(default_factory=list)
    cop_t: list[float] = field(default_factory=list)
    cop: list[Vector] = field(default_factory=list)
    support: list[str] = field(default_factory=list)
    other_ankle: list[Vector] = field(default_factory=list)
    model: str = ""  #: NAO version, for the title
    source: str = ""  #: how it was recorded, for the title (e.g. "com_ik + nao_sim over DDS")


def status_row(level: int, text: str) -> str:
    """The strip row of one status report."""
    if level >= 2 or text not in STATUS_ROWS:
        return "error"
    return text


def status_intervals(recording, end: Optional[float] = None) -> list[tuple[float, float, str]]:
    """(start, stop, row) of each run of equal status, the last one lasting until ``end``."""
    times = list(recording.status_t)
    rows = [status_row(lvl, txt) for lvl, txt in zip(recording.status_level, recording.status_text)]
    if not times:
        return []
    stop_all = max(end if end is not None else times[-1], times[-1])
    out: list[tuple[float, float, str]] = []
    start, row = times[0], rows[0]
    for t, r in zip(times[1:], rows[1:]):
        if r != row:
            out.append((start, t, row))
            start, row = t, r
    out.append((start, stop_all, row))
    return out


__all__ = ["ClosedLoopRecording", "STATUS_ROWS", "status_intervals", "status_row"]
