"""Headless figure helpers shared by the plots.

Figures are plain :class:`matplotlib.figure.Figure` objects drawn by the Agg canvas: no
pyplot, no global backend switch, so the plots work without a display and never change
the backend of a user's own pyplot session. The pixel size of a saved PNG is exactly
``figsize × dpi`` (no tight bounding box), which the tests rely on.
"""
from __future__ import annotations

import math
import os
from typing import Mapping, Optional, Union

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Pixels per inch of the saved PNGs; with the figure widths below the images are
#: 1000 px wide, the width a README shows without scaling.
DPI = 100

PathLike = Union[str, "os.PathLike[str]"]

#: Colours per solver status (also used for the closed-loop status strip).
STATUS_COLOURS: Mapping[str, str] = {
    "converged": "#2ca02c",
    "max_iterations": "#ff9f1c",
    "unreachable": "#d62728",
    "error": "#7f7f7f",
}


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure with its own Agg canvas (headless)."""
    figure = Figure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(figure)
    return figure


def save(figure: Figure, path: Optional[PathLike]) -> None:
    """Write ``figure`` as PNG to ``path`` (nothing when ``path`` is None)."""
    if path is None:
        return
    directory = os.path.dirname(os.fspath(path))
    if directory:
        os.makedirs(directory, exist_ok=True)
    figure.savefig(path, dpi=DPI, format="png")


def status_name(status: object) -> str:
    """The plain string of a SolveStatus (str Enum) or of a status string."""
    return str(getattr(status, "value", status))


def case_letters(labels) -> str:
    """'case A', 'case B', ... -> 'cases A–E' when they are consecutive paper cases."""
    labels = list(labels)
    letters = [label[5:] for label in labels if label.startswith("case ") and len(label) == 6]
    if len(letters) == len(labels) and len(letters) > 1:
        codes = [ord(c) for c in letters]
        if codes == list(range(codes[0], codes[0] + len(codes))):
            return f"paper cases {letters[0]}–{letters[-1]}"
        return "paper cases " + ", ".join(letters)
    if len(labels) == 1 and labels[0].startswith("case "):
        return "paper " + labels[0]
    return ", ".join(labels)


def model_names(results) -> str:
    """'NAO v50' (or 'NAO v40, v50' when results mix models)."""
    versions = []
    for result in results:
        if result.model not in versions:
            versions.append(result.model)
    return "NAO " + ", ".join(versions)


def mm(value_m: float, digits: int = 2) -> str:
    """A length in m as a mm string."""
    if not math.isfinite(value_m):
        return "–"
    return f"{1000.0 * value_m:.{digits}f} mm"


def fixed(value: float, digits: int = 1) -> str:
    """``value`` with ``digits`` decimals, never "-0.0"."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text
