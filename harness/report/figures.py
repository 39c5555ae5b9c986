"""Report figures with matplotlib (the Agg backend: no display is ever needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure as MplFigure  # noqa: E402

from harness.report.section import Context, Figure  # noqa: E402

#: Resolution of every PNG: readable in a Markdown viewer, about 100 kB each.
DPI = 110


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 6.4, height: float = 4.0, **subplots):
    """(figure, axes) with a grid of subplots; sizes in inches per subplot."""
    return plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False, layout="constrained", **subplots)


def save_figure(figure: MplFigure, context: Context, file: str, caption: str) -> Figure:
    """Write ``figure`` as ``context.out / file`` (PNG) and close it."""
    path = Path(context.out) / file
    figure.savefig(path, dpi=DPI)
    plt.close(figure)
    return Figure(file=file, caption=caption)
