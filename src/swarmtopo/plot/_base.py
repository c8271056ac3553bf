"""Shared plumbing of the figures: pyplot on a non-interactive backend, new axes, atomic saving."""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .._io import atomic_path
from ..errors import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    from types import ModuleType

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["MAX_DISPLAY_PIXELS", "OBSTACLE_COLOUR", "display_raster", "figure_format", "new_axes", "pyplot",
           "save_figure"]

#: Fill colour of obstacles in every map figure.
OBSTACLE_COLOUR = "#4a7bd0"
#: Rasters longer than this are reduced before drawing: a map panel is about 800 pixels wide, and
#: matplotlib would otherwise resample (and copy to RGBA floats) every cell of a 4000^2 map.
MAX_DISPLAY_PIXELS = 1000


def display_raster(a: np.ndarray, how: str = "pick", *, max_pixels: int = MAX_DISPLAY_PIXELS) -> np.ndarray:
    """`a` (ny, nx) reduced by an integer factor k so that no side exceeds `max_pixels` (unchanged if it fits).

    ``how``: ``"pick"`` keeps one cell per k x k block (labels), ``"any"`` keeps a block's
    maximum (thin masks such as the AGVD stay visible), ``"mean"`` averages it (probabilities;
    NaN-aware). The drawn extent stays the grid's: blocks at the far edges may be partial.

    Examples
    --------
    >>> a = np.zeros((5, 7), bool); a[4, 6] = True
    >>> display_raster(a, "any", max_pixels=4).astype(int).tolist()
    [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]
    >>> display_raster(np.arange(6.0).reshape(2, 3), "mean", max_pixels=2).tolist()
    [[2.0, 3.5]]
    """
    ny, nx = a.shape
    k = -(-max(ny, nx) // max_pixels)
    if k <= 1:
        return a
    if how == "pick":
        return a[::k, ::k]  # the same ceil(n / k) blocks as "any" and "mean"
    my, mx = -(-ny // k), -(-nx // k)
    if how == "any":
        pad = np.zeros((my * k, mx * k), dtype=a.dtype)
        pad[:ny, :nx] = a
        return pad.reshape(my, k, mx, k).max(axis=(1, 3))  # type: ignore[no-any-return]
    pad_f = np.full((my * k, mx * k), np.nan)
    pad_f[:ny, :nx] = a
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN block stays NaN
        return np.nanmean(pad_f.reshape(my, k, mx, k), axis=(1, 3))  # type: ignore[no-any-return]


def pyplot() -> ModuleType:
    """``matplotlib.pyplot``, on the non-interactive Agg backend when no backend has been chosen."""
    import matplotlib  # lazy: heavy, and optional for the library (figures only)

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo") and not matplotlib.is_interactive():
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt  # lazy: heavy, and optional for the library (figures only)

    return plt


def new_axes(ax: Axes | None = None, *, figsize: tuple[float, float] = (6, 6)) -> Axes:
    """Return `ax`, or the Axes of a new figure."""
    if ax is not None:
        return ax
    _, new = pyplot().subplots(figsize=figsize, constrained_layout=True)
    return cast("Axes", new)


def figure_format(path: str | Path) -> str:
    """The image format that `path`'s suffix names (``"png"`` without a suffix).

    Raises
    ------
    ParameterError
        Naming the path, when matplotlib cannot write that format.
    """
    pyplot()
    from matplotlib.backend_bases import FigureCanvasBase  # lazy: heavy, optional for the library

    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    supported = FigureCanvasBase.get_supported_filetypes()
    if fmt not in supported:
        raise ParameterError(f"{path}: unsupported figure format {fmt!r}; expected a suffix among "
                             f"{', '.join('.' + k for k in sorted(supported))}")
    return fmt


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 130) -> Path:
    """Save `fig` atomically (temporary file, then rename) and close it.

    Raises
    ------
    ParameterError
        When the suffix of `path` names a format matplotlib cannot write (nothing is written).
    """
    plt = pyplot()
    path = Path(path)
    fmt = figure_format(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)
    plt.close(fig)
    return path


def finish_axes(ax: Axes, grid_or_domain: Any, title: str | None) -> None:
    """Limits to the grid's extent (or the domain's bounds), equal aspect, axis labels in metres."""
    if hasattr(grid_or_domain, "bounds"):
        xmin, ymin, xmax, ymax = grid_or_domain.bounds
    else:
        xmin, xmax, ymin, ymax = grid_or_domain.extent
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
