"""Report figures with matplotlib (the Agg backend: no display is ever needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import math  # noqa: E402
from collections.abc import Sequence  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.colors import LogNorm, SymLogNorm  # noqa: E402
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


def contour_styles(levels: Sequence[float]) -> list[str]:
    """Line styles of error contours at ``levels`` (of either sign): the smallest |level|
    dashed, the others solid (1 % dashed, 10 % solid)."""
    smallest = min(abs(level) for level in levels)
    return ["--" if abs(level) == smallest else "-" for level in levels]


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


def error_mesh(axes, x, y, values: np.ndarray, *, signed: bool, floor: float) -> QuadMesh:
    """An error map on the colour scale of its kind; NaN cells show the axes' face colour.

    Signed: the values as they are, on a symmetric log scale over [-1, 1], linear within
    +-``floor``, with a diverging colour map. Unsigned: |values| on a log scale over [floor, 1]
    (below ``floor`` drawn at it), with a sequential one.
    """
    if signed:
        shown, norm, cmap = np.ma.masked_invalid(values), SymLogNorm(floor, vmin=-1.0, vmax=1.0, base=10), SIGNED_CMAP
    else:
        shown, norm, cmap = np.ma.masked_invalid(np.clip(np.abs(values), floor, 1.0)), LogNorm(floor, 1.0), UNSIGNED_CMAP
    return axes.pcolormesh(x, y, shown, norm=norm, cmap=cmap, shading="nearest")


def error_contours(axes, x, y, mesh: QuadMesh, levels: Sequence[float]) -> None:
    """Contours of ``mesh``'s values at ``levels`` (of both signs on a signed map: `signed_levels`),
    labelled in %; none where the map has too few defined cells to draw them."""
    shown = np.ma.masked_invalid(mesh.get_array()).reshape(len(y), len(x))
    if min(shown.shape) < 2 or np.count_nonzero(~np.ma.getmaskarray(shown)) < 4:
        return
    signed = isinstance(mesh.norm, SymLogNorm)
    drawn_levels = signed_levels(levels) if signed else tuple(levels)
    drawn = axes.contour(
        x, y, shown, levels=drawn_levels, colors="k" if signed else "white", linestyles=contour_styles(drawn_levels), linewidths=1.2
    )
    axes.clabel(drawn, fmt=lambda level: f"{100 * level:{'+' if signed else ''}g} %", fontsize="small")
