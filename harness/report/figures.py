"""Report figures with matplotlib (the Agg backend: no display is ever needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import math  # noqa: E402
from collections.abc import Sequence  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.figure import Figure as MplFigure  # noqa: E402

from harness.report.section import Context, Figure  # noqa: E402

#: Resolution of every PNG: readable in a Markdown viewer, about 100 kB each.
DPI = 110
#: Colour maps of the error maps: signed errors diverge from white at 0 (red: the period long,
#: blue: short); unsigned ones are sequential.
SIGNED_CMAP = "RdBu_r"
UNSIGNED_CMAP = "viridis"


def new_figure(ncols: int = 1, nrows: int = 1, *, width: float = 6.4, height: float = 4.0, **subplots):
    """(figure, axes) with a grid of subplots; sizes in inches per subplot."""
    return plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False, layout="constrained", **subplots)


def save_figure(figure: MplFigure, context: Context, file: str, caption: str) -> Figure:
    """Write ``figure`` as ``context.out / file`` (PNG) and close it."""
    path = Path(context.out) / file
    figure.savefig(path, dpi=DPI)
    plt.close(figure)
    return Figure(file=file, caption=caption)


def signed_levels(levels: Sequence[float]) -> tuple[float, ...]:
    """``levels`` of both signs, ascending: the contours of a signed map."""
    return tuple(sorted(sign * level for level in levels for sign in (-1.0, 1.0)))


def signed_colorbar(figure: MplFigure, mesh: QuadMesh, axes, label: str) -> None:
    """The colour bar of a signed map (a `SymLogNorm` from -vmax to vmax), ticked at 0 and at
    about five decades of either sign."""
    norm = mesh.norm
    decades = round(math.log10(norm.vmax / norm.linthresh))
    step = max(1, decades // 5)
    ticks = [norm.vmax * 10.0 ** -k for k in range(0, decades + 1, step)]
    bar = figure.colorbar(mesh, ax=axes, label=label, extend="both")
    bar.set_ticks(sorted([0.0, *ticks, *(-tick for tick in ticks)]))


def indicative(shape: str) -> str:
    """How a map on a quick grid is labelled: a picture, not a measurement of areas."""
    return f"indicative (quick grid {shape})"
