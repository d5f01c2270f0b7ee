"""Figures: COM error per pass, the solved posture, the closed loop over time, balance.

    from nao_com_ik_ros.visualization import plot_convergence, plot_posture, plot_closed_loop

matplotlib (headless: Agg canvases, no pyplot) is imported only when one of the plot
functions is first looked up, so the solver, the CLI and the nodes never pay for it;
:class:`ClosedLoopRecording` and :func:`record_closed_loop` need no matplotlib.
``python -m nao_com_ik_ros.visualization.make_figures OUTDIR`` regenerates the README's
figures.
"""
from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "plot_convergence": ".convergence_plot",
    "plot_posture": ".posture_figure",
    "posture_geometry": ".posture_figure",
    "PostureGeometry": ".posture_figure",
    "plot_closed_loop": ".closed_loop_plot",
    "plot_support": ".support_plot",
    "ClosedLoopRecording": ".recording",
    "record_closed_loop": ".offline_loop",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
