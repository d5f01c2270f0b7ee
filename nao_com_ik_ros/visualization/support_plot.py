"""Balance in a physics run: the measured CoP and COM projection against the support polygon.

:func:`plot_support` draws a :class:`~.recording.ClosedLoopRecording` made against the
MuJoCo simulator (``nao_sim/cop`` recorded): a top view of both soles with the CoP and the
COM's ground projection, and over time their x and y against the polygon's extent and
their signed distance to its edge (the static stability margin; positive inside).
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from matplotlib.figure import Figure

from ..model import load_model
from ..sim.mujoco_model import sole_corners
from ..sim.physics_nao import convex_hull, polygon_margin
from ._figure import PathLike, new_figure, save

WIDTH_IN, HEIGHT_IN = 12.0, 7.2  #: 1200 × 720 px
COM_COLOUR, COP_COLOUR = "#1f77b4", "#d62728"


def double_support_polygon(model: str, ankle_distance: float) -> np.ndarray:
    """Convex hull (k×2, m) in W of both soles, feet parallel, right ankle at (0, −d)."""
    nao = load_model(model or "v50")
    points = [c[:2] for c in sole_corners(nao, "L")]
    points += [c[:2] + (0.0, -ankle_distance) for c in sole_corners(nao, "R")]
    return convex_hull(np.array(points))


def plot_support(recording, path: Optional[PathLike] = None, *, model: Optional[str] = None) -> Figure:
    """Top view and time series of CoP and COM projection (mm) against the support polygon.

    Returns the figure; lines with gid ``"com_margin"`` / ``"cop_margin"`` hold (t s, mm).
    """
    model = model or getattr(recording, "model", "") or "v50"
    t = np.asarray(recording.t, dtype=float)
    com = np.asarray(recording.measured, dtype=float).reshape(-1, 3)
    distances = np.asarray(recording.ankle_distance or [0.1] * len(t), dtype=float)
    cop_t = np.asarray(recording.cop_t, dtype=float)
    cop = np.asarray(recording.cop, dtype=float).reshape(-1, 3)
    if len(cop_t) != len(cop) or len(t) != len(com) or len(distances) != len(t):
        raise ValueError("recording: times and samples differ in length")
    polygons = {round(float(d), 4): double_support_polygon(model, float(d)) for d in np.unique(distances)}
    cop_d = np.interp(cop_t, t, distances) if len(t) else np.full(len(cop_t), 0.1)

    def margins(times_d, xy):
        return np.array([polygon_margin(polygons[min(polygons, key=lambda k: abs(k - d))], p)
                         for d, p in zip(times_d, xy)]) * 1000.0

    figure = new_figure(WIDTH_IN, HEIGHT_IN)
    top = figure.add_axes([0.06, 0.12, 0.34, 0.76])
    for d, poly in sorted(polygons.items()):
        closed = np.vstack([poly, poly[:1]]) * 1000.0
        top.plot(closed[:, 1], closed[:, 0], color="0.35", linewidth=1.3)
        top.annotate(f"d = {1000 * d:.0f} mm", (closed[:, 1].min(), closed[:, 0].max()),
                     xytext=(2, 4), textcoords="offset points", fontsize=9, color="0.3")
    top.plot(com[:, 1] * 1000.0, com[:, 0] * 1000.0, color=COM_COLOUR, linewidth=1.4,
             label="COM projection (nao_sim/com)")
    if len(cop):
        top.plot(cop[:, 1] * 1000.0, cop[:, 0] * 1000.0, color=COP_COLOUR, linewidth=1.0, alpha=0.8,
                 label="centre of pressure (nao_sim/cop)")
    top.invert_xaxis()  # y to the left, as seen from above with x up
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("y [mm] (left)", fontsize=10.5)
    top.set_ylabel("x [mm] (forward)", fontsize=10.5)
    top.set_title("top view, frame W: soles and support polygon", fontsize=11)
    top.grid(True, alpha=0.3)
    top.legend(fontsize=9, loc="lower center", bbox_to_anchor=(0.5, -0.2), frameon=False)

    panels = [figure.add_axes([0.48, 0.66, 0.50, 0.24]), figure.add_axes([0.48, 0.39, 0.50, 0.24]),
              figure.add_axes([0.48, 0.12, 0.50, 0.24])]
    for axis_index, (ax, axis) in enumerate(zip(panels[:2], "xy")):
        lows = np.array([polygons[round(float(d), 4)][:, axis_index].min() for d in distances])
        highs = np.array([polygons[round(float(d), 4)][:, axis_index].max() for d in distances])
        ax.fill_between(t, lows * 1000.0, highs * 1000.0, color="0.85", step="post",
                        label="support polygon's extent")
        ax.plot(t, com[:, axis_index] * 1000.0, color=COM_COLOUR, linewidth=1.6, label="COM projection")
        if len(cop):
            ax.plot(cop_t, cop[:, axis_index] * 1000.0, color=COP_COLOUR, linewidth=1.0, alpha=0.8,
                    label="CoP")
        ax.set_ylabel(f"{axis} [mm]", fontsize=10.5)
        ax.tick_params(labelbottom=False)
        ax.grid(True, alpha=0.3)
    panels[0].legend(fontsize=9, ncol=3, loc="upper right", frameon=False)
    margin_ax = panels[2]
    (cm,) = margin_ax.plot(t, margins(distances, com[:, :2]), color=COM_COLOUR, linewidth=1.6,
                           label="COM projection")
    cm.set_gid("com_margin")
    if len(cop):
        (cp,) = margin_ax.plot(cop_t, margins(cop_d, cop[:, :2]), color=COP_COLOUR, linewidth=1.0,
                               alpha=0.8, label="CoP")
        cp.set_gid("cop_margin")
    margin_ax.axhline(0.0, color="black", linewidth=1.0, linestyle=":")
    margin_ax.set_ylabel("margin [mm]\n(+ inside)", fontsize=10.5)
    margin_ax.set_xlabel("time [s]", fontsize=10.5)
    margin_ax.grid(True, alpha=0.3)
    for ax in panels:
        for start, _name in recording.steps:
            ax.axvline(start, color="0.6", linewidth=0.7)
        if len(t):
            ax.set_xlim(float(t[0]), float(t[-1]))
    for start, name in recording.steps:
        panels[0].annotate(name, (start, 1.0), xycoords=("data", "axes fraction"), xytext=(2, 3),
                           textcoords="offset points", rotation=30, fontsize=8.5)
    figure.suptitle(f"Closed loop through MuJoCo, NAO {model}: centre of pressure and COM "
                    "projection against the support polygon", fontsize=13, y=0.985)
    save(figure, path)
    return figure


__all__ = ["double_support_polygon", "plot_support"]
