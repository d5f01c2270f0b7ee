"""The closed loop over time: target and measured COM per axis, the error, the solver status.

:func:`plot_closed_loop` draws a :class:`~.recording.ClosedLoopRecording`.
"""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator

from ._figure import STATUS_COLOURS, PathLike, new_figure, save
from .recording import STATUS_ROWS, status_intervals

STATUS_LABELS = {"converged": "converged", "max_iterations": "iterating",
                 "unreachable": "unreachable", "error": "error / none"}
WIDTH_IN, HEIGHT_IN = 10.0, 9.6  #: 1000 × 960 px


def plot_closed_loop(recording, path: Optional[PathLike] = None, *, model: Optional[str] = None,
                     title: Optional[str] = None, source: Optional[str] = None,
                     reached_mm: float = 0.5) -> Figure:
    """Target and measured COM (x, y, z in mm) over time, the COM error (mm, log scale)
    and the solver status; save to ``path``.

    ``recording`` is a :class:`ClosedLoopRecording`.
    ``model`` (e.g. "v50") names the robot in the title, ``source`` (how the run was
    made) is the subtitle; both default to the recording's attributes of those names.
    ``reached_mm`` is drawn on the error panel. Returns the figure: the lines with gid
    ``"target:x"``/``"measured:x"`` (y, z likewise) hold (t s, mm) and ``"error"`` holds
    (t s, |measured − target| mm).
    """
    t = np.asarray(recording.t, dtype=float)
    target = np.asarray(recording.target, dtype=float).reshape(-1, 3) * 1000.0
    measured = np.asarray(recording.measured, dtype=float).reshape(-1, 3) * 1000.0
    if not (len(t) == len(target) == len(measured)):
        raise ValueError(f"recording: {len(t)} times, {len(target)} targets, {len(measured)} "
                         "measured samples; they must be equal")
    model = model or getattr(recording, "model", "") or ""
    source = source or getattr(recording, "source", "") or "com_ik + simulated NAO (nao_sim)"
    end = float(t[-1]) if len(t) else 0.0
    intervals = status_intervals(recording, end)
    if intervals:
        end = max(end, intervals[-1][1])

    figure = new_figure(WIDTH_IN, HEIGHT_IN)
    left, width = 0.135, 0.835
    heights = (0.17, 0.17, 0.17, 0.16, 0.075)
    gap = 0.012
    top = 0.875
    axes = []
    for h in heights:
        bottom = top - h
        ax = figure.add_axes([left, bottom, width, h], sharex=axes[0] if axes else None)
        axes.append(ax)
        top = bottom - gap
    ax_x, ax_y, ax_z, ax_err, ax_status = axes

    unreachable = [(a, b) for a, b, row in intervals if row == "unreachable"]
    for ax in axes[:4]:
        for a, b in unreachable:
            ax.axvspan(a, b, color=STATUS_COLOURS["unreachable"], alpha=0.07, zorder=0, linewidth=0)
        for start, _name in recording.steps:
            ax.axvline(start, color="0.6", linewidth=0.8, linestyle="-", zorder=1)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=10, labelbottom=False)

    colours = ("#1f77b4", "#ff7f0e", "#2ca02c")
    for i, (ax, axis) in enumerate(zip((ax_x, ax_y, ax_z), "xyz")):
        (tl,) = ax.plot(t, target[:, i], color="black", linestyle="--", linewidth=1.5,
                        drawstyle="steps-post", label="target", zorder=3)
        tl.set_gid(f"target:{axis}")
        (ml,) = ax.plot(t, measured[:, i], color=colours[i], linewidth=2.0,
                        label="measured (nao_sim/com)", zorder=4)
        ml.set_gid(f"measured:{axis}")
        ax.set_ylabel(f"COM {axis} [mm]", fontsize=11)
        _pad_limits(ax, np.concatenate([target[:, i], measured[:, i]]))

    error = np.linalg.norm(measured - target, axis=1) if len(t) else np.zeros(0)
    (el,) = ax_err.plot(t, error, color="#6a3d9a", linewidth=1.8, zorder=4)
    el.set_gid("error")
    ax_err.set_yscale("log")
    positive = error[error > 0]
    low = max(min(float(positive.min()) if positive.size else reached_mm, reached_mm) / 3.0, 1e-3)
    high = max(float(error.max()) if error.size else 1.0, reached_mm) * 8.0
    ax_err.set_ylim(low, high)
    reached = ax_err.axhline(reached_mm, color="black", linestyle=":", linewidth=1.5, zorder=3)
    reached.set_gid("reached")
    ax_err.annotate(f"{reached_mm:g} mm", (1.0, reached_mm), xycoords=ax_err.get_yaxis_transform(),
                    xytext=(-4, 3), textcoords="offset points", ha="right", va="bottom", fontsize=9.5)
    ax_err.yaxis.set_major_locator(LogLocator(base=10.0, numticks=8))
    ax_err.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax_err.set_ylabel("COM error [mm]\n|measured − target|", fontsize=10.5)
    _label_held_errors(ax_err, t, error, recording.steps, intervals, end)

    for row_index, row in enumerate(STATUS_ROWS):
        spans = [(a, b - a) for a, b, r in intervals if r == row]
        y = len(STATUS_ROWS) - 1 - row_index
        if spans:
            bars = ax_status.broken_barh(spans, (y - 0.4, 0.8), facecolors=STATUS_COLOURS[row])
            bars.set_gid(f"status:{row}")
    ax_status.set_ylim(-0.6, len(STATUS_ROWS) - 0.4)
    ax_status.set_yticks(range(len(STATUS_ROWS)))
    ax_status.set_yticklabels([STATUS_LABELS[r] for r in reversed(STATUS_ROWS)], fontsize=9)
    ax_status.set_ylabel("solver", fontsize=10.5, labelpad=2)
    ax_status.grid(True, axis="x", alpha=0.3)
    ax_status.tick_params(labelsize=10)
    for start, _name in recording.steps:
        ax_status.axvline(start, color="0.6", linewidth=0.8)
    ax_status.set_xlabel("time [s]", fontsize=11)
    starts = [float(t[0])] if len(t) else []
    begin = min(starts + [float(s) for s, _ in recording.steps], default=0.0)
    ax_status.set_xlim(begin, end if end > begin else begin + 1.0)

    _label_steps(ax_x, recording.steps)
    handles = [Line2D([], [], color="black", linestyle="--", linewidth=1.5, label="target COM"),
               *(Line2D([], [], color=c, linewidth=2.0, label=f"measured COM {a}")
                 for c, a in zip(colours, "xyz")),
               Patch(color=STATUS_COLOURS["unreachable"], alpha=0.15,
                     label="unreachable: closest posture held")]
    figure.legend(handles=handles, loc="lower center", ncol=5, fontsize=9.5, frameon=False,
                  bbox_to_anchor=(0.5, 0.0))
    model_text = f"NAO {model}" if model else "NAO"
    figure.suptitle(title or f"Closed loop, {model_text}: target COM vs the simulated robot's "
                             "measured COM (frame W)", fontsize=13.5, y=0.985)
    figure.text(0.5, 0.952, source, ha="center", fontsize=10, color="0.3")
    save(figure, path)
    return figure


def _pad_limits(ax, values: np.ndarray) -> None:
    if not values.size:
        return
    lo, hi = float(np.min(values)), float(np.max(values))
    pad = max(0.08 * (hi - lo), 3.0)
    ax.set_ylim(lo - pad, hi + pad)


def _label_held_errors(ax, t: np.ndarray, error: np.ndarray, steps, intervals, end: float) -> None:
    """For each target the solver ends up calling unreachable, the COM error it holds."""
    starts = [s for s, _ in steps] + [end + 1e-9]
    for a, b in zip(starts[:-1], starts[1:]):
        inside = np.nonzero((t >= a) & (t < b))[0]
        if not inside.size:
            continue
        last = inside[-1]
        rows = [row for start, stop, row in intervals if start <= t[last]]
        if rows and rows[-1] == "unreachable":
            ax.annotate(f"{error[last]:.1f} mm", ((a + b) / 2.0 if b <= end else (a + end) / 2.0,
                                                  error[last]),
                        xytext=(0, 5), textcoords="offset points", ha="center", va="bottom",
                        fontsize=9.5, fontweight="bold", color=STATUS_COLOURS["unreachable"])


def _label_steps(ax, steps: Sequence[tuple[float, str]]) -> None:
    """Each target's name above the first panel, at its start time."""
    for start, name in steps:
        ax.annotate(name, (start, 1.0), xycoords=("data", "axes fraction"), xytext=(2, 3),
                    textcoords="offset points", rotation=30, ha="left", va="bottom", fontsize=9)


__all__ = ["plot_closed_loop"]
