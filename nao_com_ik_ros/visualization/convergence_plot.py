"""COM error against pass number (log scale), like the paper's Fig. 4.

One curve per result: the COM error after each pass (``result.error_history``, in mm),
the tolerance as a horizontal line, and for every result that did not converge its
final error written beside the last point (the paper's cases D and E level off there).
"""
from __future__ import annotations

import math
from typing import Mapping, Optional, Union

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator

from ..solver import ComIkResult
from ._figure import PathLike, case_letters, model_names, new_figure, save, status_name

WIDTH_IN, HEIGHT_IN = 10.0, 6.0  #: 1000 × 600 px

Results = Union[ComIkResult, Mapping[str, ComIkResult]]


def _as_dict(results: Results) -> dict[str, ComIkResult]:
    if isinstance(results, ComIkResult):
        return {"target": results}
    results = dict(results)
    if not results:
        raise ValueError("plot_convergence needs at least one result")
    return results


def _mm_label(value: float, _pos=None) -> str:
    if value >= 1:
        return f"{value:g}"
    return f"{value:.3g}"


def _short(label: str) -> str:
    return label[5:] if label.startswith("case ") else label


def binding_text(name: str) -> str:
    """'LAnkleRoll at its limit', 'left leg fully stretched'."""
    if name in ("LLeg", "RLeg"):
        return f"{'left' if name[0] == 'L' else 'right'} leg fully stretched"
    return f"{name} at its limit"


def _legend_label(label: str, result: ComIkResult) -> str:
    status = status_name(result.status)
    error = f"{1000.0 * result.com_error:.3g} mm"
    passes = f"{result.iterations} pass{'es' if result.iterations != 1 else ''}"
    if status == "converged":
        return f"{label}: converged, {error} after {passes}"
    if status == "unreachable":
        binding = f", {binding_text(result.binding_joint)}" if result.binding_joint else ""
        return f"{label}: unreachable{binding}, levels off at {error}"
    return f"{label}: {status} after {passes}, {error}"


def plot_convergence(results: Results, path: Optional[PathLike] = None, *,
                     tolerance: float = 5e-4, title: Optional[str] = None) -> Figure:
    """Plot the COM error (mm, log y) after each pass of each result; save to ``path``.

    ``results`` maps a label (e.g. ``"case A"``) to a :class:`ComIkResult`, or is one
    result. ``tolerance`` (m) is drawn as a horizontal line. Returns the figure: the
    curve of label ``L`` is the line with gid ``"error:L"`` (x = pass 1..n, y =
    ``error_history`` in mm), the tolerance line has gid ``"tolerance"``.
    """
    results = _as_dict(results)
    tol_mm = 1000.0 * float(tolerance)
    figure = new_figure(WIDTH_IN, HEIGHT_IN)
    ax = figure.add_axes([0.085, 0.27, 0.80, 0.63])
    ax.set_yscale("log")

    finals = []  # (label, last pass, last error mm, colour) of results that did not converge
    max_pass, lowest, highest = 1, tol_mm, tol_mm
    for i, (label, result) in enumerate(results.items()):
        errors = np.asarray(result.error_history, dtype=float) * 1000.0
        passes = np.arange(1, len(errors) + 1)
        colour = f"C{i % 10}"
        converged = status_name(result.status) == "converged"
        (line,) = ax.plot(passes, errors, marker="o", markersize=6, linewidth=2.2, color=colour,
                          linestyle="-" if converged else "--", label=_legend_label(label, result))
        line.set_gid(f"error:{label}")
        if len(errors):
            max_pass = max(max_pass, len(errors))
            positive = errors[errors > 0]
            if positive.size:
                lowest = min(lowest, float(positive.min()))
                highest = max(highest, float(positive.max()))
            if not converged:
                finals.append((label, int(passes[-1]), float(errors[-1]), colour))

    tol_line = ax.axhline(tol_mm, color="black", linestyle=":", linewidth=1.8,
                          label="_tolerance")
    tol_line.set_gid("tolerance")
    ax.axhspan(lowest / 100.0, tol_mm, color="#2ca02c", alpha=0.07, zorder=0)
    ax.annotate(f"tolerance {tol_mm:g} mm (converged below)", (1.0, tol_mm),
                xycoords=ax.get_yaxis_transform(), xytext=(-6, -4), textcoords="offset points",
                va="top", ha="right", fontsize=10.5, zorder=5,
                bbox=dict(boxstyle="square,pad=0.1", facecolor="white", edgecolor="none", alpha=0.8))

    y_low = 10.0 ** math.floor(math.log10(lowest) - 0.15)
    y_high = highest * 2.5
    ax.set_ylim(y_low, y_high)
    label_room = max(0.9, 0.22 * max_pass) if finals else 0.4
    ax.set_xlim(0.6, max_pass + label_room)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
    ax.yaxis.set_major_locator(LogLocator(base=10.0))
    ax.yaxis.set_major_formatter(FuncFormatter(_mm_label))
    ax.grid(True, which="major", alpha=0.45)
    ax.grid(True, which="minor", axis="y", alpha=0.15)
    ax.tick_params(labelsize=11)
    ax.set_xlabel("pass  (torso shift by the COM error, eq. 8, then both legs analytically)",
                  fontsize=11)
    ax.set_ylabel("COM error [mm]  (log scale)", fontsize=12)

    _label_finals(ax, finals)

    names = case_letters(results)
    ax.set_title(title or f"COM error per pass — {names}, {model_names(results.values())}",
                 fontsize=14, pad=10)
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
              fontsize=10, frameon=False, handlelength=3)
    save(figure, path)
    return figure


def _label_finals(ax, finals) -> None:
    """Write each non-converged result's final error beside its last point, spread so
    that no two labels overlap (at least 16 px apart)."""
    if not finals:
        return
    to_px = ax.transData
    points = sorted(((to_px.transform((p, e))[1], label, p, e, colour)
                     for label, p, e, colour in finals), key=lambda item: item[0])
    placed: list[float] = []
    for y_px, label, p, e, colour in points:
        y = y_px if not placed else max(y_px, placed[-1] + 16.0)
        placed.append(y)
        dy_pt = (y - y_px) * 72.0 / ax.figure.dpi
        ax.annotate(f"{_short(label)}: {e:.2f} mm", (p, e), xytext=(8, dy_pt),
                    textcoords="offset points", va="center", ha="left", fontsize=11,
                    fontweight="bold", color=colour)
