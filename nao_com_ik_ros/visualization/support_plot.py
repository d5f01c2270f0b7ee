"""Balance in a physics run: the measured CoP and COM projection against the support polygon.

:func:`plot_support` draws a :class:`~.recording.ClosedLoopRecording` made against the
MuJoCo simulator (``nao_sim/cop`` recorded): a top view of the support polygons with the
CoP and the COM's ground projection, and over time their x and y against the polygon's
extent and their signed distance to its edge (the static stability margin; positive
inside), single-support phases shaded.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from matplotlib.figure import Figure

from ..solver.support_polygon import planted_stance_polygon, signed_distance
from ._figure import PathLike, new_figure, save

WIDTH_IN, HEIGHT_IN = 12.0, 7.2  #: 1200 × 720 px
COM_COLOUR, COP_COLOUR = "#1f77b4", "#d62728"


def plot_support(recording, path: Optional[PathLike] = None, *, model: Optional[str] = None) -> Figure:
    """Top view and time series of CoP and COM projection (mm) against the support polygon.

    Returns the figure; lines with gid ``"com_margin"`` / ``"cop_margin"`` hold (t s, mm).
    """
    model = model or getattr(recording, "model", "") or "v50"
    t = np.asarray(recording.t, dtype=float)
    com = np.asarray(recording.measured, dtype=float).reshape(-1, 3)
    stances = list(zip(recording.support or ["double"] * len(t),
                       recording.other_ankle or [(0.0, -0.1, 0.0)] * len(t)))
    cop_t = np.asarray(recording.cop_t, dtype=float)
    cop = np.asarray(recording.cop, dtype=float).reshape(-1, 3)
    if len(cop_t) != len(cop) or len(t) != len(com) or len(stances) != len(t):
        raise ValueError("recording: times and samples differ in length")
    keys = [(s, tuple(round(float(v), 4) for v in o)) for s, o in stances]
    # the commanded stance, feet parallel as planted feet stand
    polygons = {k: planted_stance_polygon(k[0], k[1], 0.0, model or "v50") for k in dict.fromkeys(keys)}
    # the stance in force at each CoP sample: that of the latest COM sample
    cop_keys = [keys[max(0, int(np.searchsorted(t, tc, side="right")) - 1)] if len(t) else keys[0]
                for tc in cop_t]

    def margins(sample_keys, xy):
        return np.array([signed_distance(p, polygons[k]) for k, p in zip(sample_keys, xy)]) * 1000.0

    figure = new_figure(WIDTH_IN, HEIGHT_IN)
    top = figure.add_axes([0.06, 0.12, 0.34, 0.76])
    for (support, _other), poly in polygons.items():
        closed = np.vstack([poly, poly[:1]]) * 1000.0
        top.plot(closed[:, 1], closed[:, 0], color="0.35" if support == "double" else "#2ca02c",
                 linewidth=1.1, alpha=0.8)
    top.plot(com[:, 1] * 1000.0, com[:, 0] * 1000.0, color=COM_COLOUR, linewidth=1.4,
             label="COM projection (nao_sim/com)")
    if len(cop):
        top.plot(cop[:, 1] * 1000.0, cop[:, 0] * 1000.0, color=COP_COLOUR, linewidth=1.0, alpha=0.8,
                 label="centre of pressure (nao_sim/cop)")
    top.invert_xaxis()  # y to the left, as seen from above with x up
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("y [mm] (left)", fontsize=10.5)
    top.set_ylabel("x [mm] (forward)", fontsize=10.5)
    top.set_title("top view, frame W: support polygons (grey: double, green: single)", fontsize=11)
    top.grid(True, alpha=0.3)
    top.legend(fontsize=9, loc="lower center", bbox_to_anchor=(0.5, -0.2), frameon=False)

    panels = [figure.add_axes([0.48, 0.66, 0.50, 0.24]), figure.add_axes([0.48, 0.39, 0.50, 0.24]),
              figure.add_axes([0.48, 0.12, 0.50, 0.24])]
    for axis_index, (ax, axis) in enumerate(zip(panels[:2], "xy")):
        lows = np.array([polygons[k][:, axis_index].min() for k in keys])
        highs = np.array([polygons[k][:, axis_index].max() for k in keys])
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
    (cm,) = margin_ax.plot(t, margins(keys, com[:, :2]), color=COM_COLOUR, linewidth=1.6,
                           label="COM projection")
    cm.set_gid("com_margin")
    if len(cop):
        (cp,) = margin_ax.plot(cop_t, margins(cop_keys, cop[:, :2]), color=COP_COLOUR, linewidth=1.0,
                               alpha=0.8, label="CoP")
        cp.set_gid("cop_margin")
    margin_ax.axhline(0.0, color="black", linewidth=1.0, linestyle=":")
    single = np.array([k[0] != "double" for k in keys])
    for ax in panels:
        ax.fill_between(t, 0, 1, where=single, transform=ax.get_xaxis_transform(), color="#2ca02c",
                        alpha=0.08, linewidth=0, label="single support" if ax is margin_ax else None)
    margin_ax.legend(fontsize=9, loc="lower right", frameon=False)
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


__all__ = ["plot_support"]
