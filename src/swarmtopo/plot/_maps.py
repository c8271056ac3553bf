"""Map figures: the domain, robot trajectories, ``p_free``, the filtration, the segmentation, the
wave propagation and the AGVD (the paper's Figs. 2-5 and 7)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError
from ._base import OBSTACLE_COLOUR, display_raster, finish_axes, new_axes, pyplot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..domain import Domain
    from ..domain._model import RasterMap
    from ..grid import Grid
    from ..logs import RobotLog

__all__ = ["TRUTH_COLOUR", "draw_occupancy", "plot_agvd", "plot_domain", "plot_filtration", "plot_log", "plot_probability",
           "plot_segmentation", "plot_wave_stage"]


def plot_domain(domain: Domain, ax: Axes | None = None, *, colour: str = OBSTACLE_COLOUR,
                alpha: float = 1.0, title: str | None = None, outline_only: bool = False) -> Axes:
    """Draw the domain box and its obstacles (filled, or outlined with `outline_only`).

    A map_server domain's pixels are drawn as an image (:func:`draw_occupancy`), not as polygons.
    """
    from matplotlib.patches import PathPatch  # lazy: heavy, optional for the library
    from matplotlib.path import Path as MplPath  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    xmin, ymin, xmax, ymax = domain.bounds
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], color="k", lw=1.5)
    if domain.raster is not None:
        _draw_raster(ax, domain.raster, colour=colour, alpha=alpha, outline_only=outline_only)
        finish_axes(ax, domain, title if title is not None else domain.name)
        return ax
    geom = domain.obstacle_geometry()
    polys = list(getattr(geom, "geoms", [geom])) if not geom.is_empty else []
    for poly in polys:
        if poly.geom_type != "Polygon":
            continue
        rings = [poly.exterior, *poly.interiors]
        verts = np.concatenate([np.asarray(r.coords) for r in rings])
        codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r.coords) - 2) + [MplPath.CLOSEPOLY] for r in rings])
        patch = PathPatch(MplPath(verts, codes), facecolor="none" if outline_only else colour,
                          edgecolor=colour if outline_only else "none", lw=1.2, alpha=alpha)
        ax.add_patch(patch)
    finish_axes(ax, domain, title if title is not None else domain.name)
    return ax


def draw_occupancy(ax: Axes, occupied: np.ndarray, extent: tuple[float, float, float, float], *,
                   colour: str = OBSTACLE_COLOUR, alpha: float = 1.0, outline_only: bool = False,
                   label: str | None = None) -> None:
    """Occupied cells (ny, nx bool, row 0 the lowest y) as an image, or their outline (a contour)."""
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library

    occ = display_raster(np.asarray(occupied, dtype=bool), "any")
    if outline_only:
        ny, nx = occ.shape
        xs = np.linspace(extent[0], extent[1], nx + 1)
        ys = np.linspace(extent[2], extent[3], ny + 1)
        if occ.any() and not occ.all():
            ax.contour(0.5 * (xs[1:] + xs[:-1]), 0.5 * (ys[1:] + ys[:-1]), occ.astype(np.float32), levels=[0.5],
                       colors=[colour], linewidths=1.0, alpha=alpha)
        if label:
            ax.plot([], [], color=colour, lw=1.0, label=label)
        return
    img = np.ma.masked_where(~occ, np.ones(occ.shape, dtype=np.float32))
    ax.imshow(img, origin="lower", extent=extent, cmap=ListedColormap([colour]), alpha=alpha,
              interpolation="nearest", vmin=0, vmax=1)


def _draw_raster(ax: Axes, raster: RasterMap, *, colour: str, alpha: float, outline_only: bool) -> None:
    h = raster.resolution
    ox, oy = raster.origin
    ny, nx = raster.free.shape
    draw_occupancy(ax, ~raster.free, (ox, ox + nx * h, oy, oy + ny * h), colour=colour, alpha=alpha,
                   outline_only=outline_only)


def _ellipse(mean: np.ndarray, cov: np.ndarray, n_sigma: float = 2.0, n: int = 60) -> np.ndarray:
    """(n, 2) points of the `n_sigma` covariance ellipse of a 2-D Gaussian."""
    vals, vecs = np.linalg.eigh(cov)
    vals = np.clip(vals, 0.0, None)
    angle = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(angle), np.sin(angle)])
    return (mean[:, None] + vecs @ (n_sigma * np.sqrt(vals)[:, None] * circle)).T  # type: ignore[no-any-return]


def plot_log(log: RobotLog, domain: Domain | None = None, ax: Axes | None = None, *,
             n_robots: int = 4, n_ellipses: int = 6, title: str | None = None) -> Axes:
    """True and estimated trajectories of a sample of robots, with 2-sigma covariance ellipses.

    `n_robots` robots spread evenly over the log's robot ids are drawn. Solid lines are the
    estimates (means), dashed lines the true paths (when the log has them); the ellipses, drawn
    at evenly spaced records, show how the odometry uncertainty grows. The legend sits beside
    the map, not over it.

    Raises
    ------
    ParameterError
        When `n_robots` or `n_ellipses` is not a positive integer.
    """
    for name, v in (("n_robots", n_robots), ("n_ellipses", n_ellipses)):
        # not check_int: the message says "a positive integer", which the command line shows
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ParameterError(f"{name}: expected a positive integer, got {v!r}")
    ax = new_axes(ax, figsize=(7.6, 6))  # room for the legend beside the map
    if domain is not None:
        plot_domain(domain, ax, alpha=0.35, title="")
    ids = np.unique(log.robot)
    robots = ids[np.unique(np.linspace(0, len(ids) - 1, min(n_robots, len(ids))).round().astype(int))]
    colours = pyplot().get_cmap("tab10")
    for k, r in enumerate(robots):
        sel = np.nonzero(log.robot == r)[0]
        c = colours(k % 10)
        ax.plot(log.mean[sel, 0], log.mean[sel, 1], "-", color=c, lw=1.0, label=f"robot {r}")
        if log.true_pos is not None:
            ax.plot(log.true_pos[sel, 0], log.true_pos[sel, 1], "--", color=c, lw=0.8, alpha=0.8)
        for i in sel[np.linspace(0, len(sel) - 1, n_ellipses).astype(int)[1:]]:
            e = _ellipse(log.mean[i], log.cov[i])
            ax.plot(e[:, 0], e[:, 1], "-", color=c, lw=0.7, alpha=0.9)
    ax.plot([], [], "-", color="0.3", lw=1.0, label="estimate (mean)")
    if log.true_pos is not None:
        ax.plot([], [], "--", color="0.3", lw=0.8, label="true path")
    ax.plot([], [], "o", mfc="none", mec="0.3", label="2-sigma ellipse")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7, framealpha=0.9)
    if domain is not None:
        finish_axes(ax, domain, None)
    else:
        ax.set_aspect("equal")
    ax.set_title(title if title is not None else f"{len(robots)} of {len(ids)} robots: estimates, true paths, "
                 "2-sigma ellipses", fontsize=9)
    return ax


def plot_probability(p_free: np.ndarray, grid: Grid, ax: Axes | None = None, *,
                     levels: int = 10, title: str | None = None, colorbar: bool = True) -> Axes:
    """``p_free`` (ny, nx) in `levels` bands from 0 to 0.9 (the paper's Fig. 5), drawn as an image.

    The bands are those of filled contours; the raster is drawn cell by cell (reduced to
    :data:`~swarmtopo.plot._base.MAX_DISPLAY_PIXELS` on big maps), so a 4000^2 map costs about
    what a small one does.
    """
    from matplotlib.colors import BoundaryNorm  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    top = max(0.9, float(np.nanmax(p_free)) if p_free.size else 0.9)
    bounds = np.linspace(0.0, top, levels + 1)
    cmap = pyplot().get_cmap("viridis")
    im = ax.imshow(display_raster(np.asarray(p_free, dtype=np.float64), "mean"), origin="lower", extent=grid.extent,
                   cmap=cmap, norm=BoundaryNorm(bounds, cmap.N), interpolation="nearest")
    if colorbar:
        ax.figure.colorbar(im, ax=ax, label="$p^f$ (probability the cell is free)", shrink=0.8)
    finish_axes(ax, grid, title if title is not None else "probability that each cell is free")
    return ax


#: Colour of the true obstacles' outlines over a built map.
TRUTH_COLOUR = "#d62728"
#: At most this many obstacles get their own legend entry.
_LEGEND_OBSTACLES = 8


def _truth_outline(ax: Axes, truth: Domain | np.ndarray, grid: Grid) -> None:
    """The true obstacles' outlines: a shapes domain's polygons, or an occupancy raster's contour."""
    label = "true obstacles (outline)"
    if isinstance(truth, np.ndarray):
        draw_occupancy(ax, truth, grid.extent, colour=TRUTH_COLOUR, outline_only=True, label=label)
    elif truth.raster is not None:
        _draw_raster(ax, truth.raster, colour=TRUTH_COLOUR, alpha=1.0, outline_only=True)
        ax.plot([], [], color=TRUTH_COLOUR, lw=1.0, label=label)
    else:
        plot_domain(truth, ax, colour=TRUTH_COLOUR, outline_only=True, title="")
        ax.plot([], [], color=TRUTH_COLOUR, lw=1.0, label=label)


def plot_segmentation(labels: np.ndarray, grid: Grid, ax: Axes | None = None, *,
                      boundary: np.ndarray | None = None, truth: Domain | np.ndarray | None = None,
                      title: str | None = None, legend: bool = True, estimate: np.ndarray | None = None) -> Axes:
    """Segmented obstacles (the paper's Fig. 7): one colour per obstacle, boundaries in black.

    Wall-attached low-probability cells (label -1) are grey. With `truth` (the true domain, or
    the true occupancy (ny, nx) bool on `grid`) the true obstacles are outlined in red. With
    `estimate` (``maps.npz["estimate"]``, (ny, nx) int: the best-estimate shapes inside the
    keep-out shapes `labels`) the cells of `labels` outside it, the keep-out margin, are pale.
    The legend names the colours (the first obstacles, then a count) and sits beside the map.
    """
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library
    from matplotlib.patches import Patch  # lazy: heavy, optional for the library

    ax = new_axes(ax, figsize=(7.6, 6) if legend else (6, 6))  # room for the legend beside the map
    n = int(labels.max()) if labels.size else 0
    base = pyplot().get_cmap("tab20")
    colours = [(0.8, 0.8, 0.8, 1.0), (1, 1, 1, 1)] + [base(i % 20) for i in range(n)]
    img = display_raster(np.where(labels < 0, 0, labels + 1), "pick")
    ax.imshow(img, origin="lower", extent=grid.extent, cmap=ListedColormap(colours), vmin=-0.5,
              vmax=n + 1.5, interpolation="nearest")
    margin = None if estimate is None else (labels > 0) & (np.asarray(estimate) == 0)
    if margin is not None and margin.any():
        pale = display_raster(margin, "any")
        ax.imshow(np.ma.masked_where(~pale, np.ones(pale.shape, dtype=np.float32)), origin="lower",
                  extent=grid.extent, cmap=ListedColormap(["white"]), alpha=_MARGIN_ALPHA, interpolation="nearest")
    if boundary is not None:
        bnd = display_raster(boundary != 0, "any")
        b = np.ma.masked_where(~bnd, np.ones(bnd.shape, dtype=np.float32))
        ax.imshow(b, origin="lower", extent=grid.extent, cmap=ListedColormap(["black"]), interpolation="nearest")
    if truth is not None:
        _truth_outline(ax, truth, grid)
    if legend:
        handles: list[Any] = [Patch(color=colours[k + 1], label=f"obstacle {k}")
                              for k in range(1, min(n, _LEGEND_OBSTACLES) + 1)]
        if n > _LEGEND_OBSTACLES:
            handles.append(Patch(color="white", label=f"... {n - _LEGEND_OBSTACLES} more"))
        if (labels < 0).any():
            handles.append(Patch(color=colours[0], label="attached to the wall"))
        if margin is not None and margin.any():
            handles.append(Patch(facecolor=(1.0, 1.0, 1.0), edgecolor="grey", label="keep-out margin (pale)"))
        if boundary is not None:
            handles.append(Patch(color="black", label="obstacle boundary"))
        handles += ax.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7)
    finish_axes(ax, grid, title if title is not None else f"segmented obstacles ({n})")
    return ax


#: Opacity of the white wash over the keep-out margin of :func:`plot_segmentation`.
_MARGIN_ALPHA = 0.6


def _draw_obstacles(ax: Axes, obstacles: np.ndarray, grid: Grid) -> None:
    """The cells with a non-zero obstacle label, in the obstacle colour."""
    draw_occupancy(ax, obstacles != 0, grid.extent)


def plot_agvd(agvd: np.ndarray, grid: Grid, ax: Axes | None = None, *, obstacles: np.ndarray | None = None,
              domain: Domain | None = None, truth: np.ndarray | None = None, title: str | None = None,
              colour: str = "black") -> Axes:
    """The AGVD cells (ny, nx) bool as black marks over the map (the paper's Fig. 4).

    Under it: the true occupancy `truth` (ny, nx) bool on `grid` when given, else the true
    obstacles of `domain`, else the segmented `obstacles` (labels). Rasters are drawn as
    images (reduced on big maps, the AGVD's thin lines kept).
    """
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    if truth is not None:
        draw_occupancy(ax, truth, grid.extent)
    elif domain is not None:
        plot_domain(domain, ax, title="")
    elif obstacles is not None:
        _draw_obstacles(ax, obstacles, grid)
    shown = display_raster(np.asarray(agvd, dtype=bool), "any")
    mask = np.ma.masked_where(~shown, np.ones(shown.shape, dtype=np.float32))
    ax.imshow(mask, origin="lower", extent=grid.extent, cmap=ListedColormap([colour]), interpolation="nearest")
    finish_axes(ax, grid, title if title is not None else "topological map (AGVD)")
    return ax


def plot_filtration(p_free: np.ndarray, grid: Grid, delta: float, ax: Axes | None = None, *,
                    title: str | None = None) -> Axes:
    """The complex at filtration value `delta`: cells with ``p_free >= 1 - delta`` (Fig. 2)."""
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    inside = (1.0 - p_free) <= delta
    ax.imshow(inside, origin="lower", extent=grid.extent, cmap=ListedColormap(["white", "#d04a4a"]),
              vmin=0, vmax=1, interpolation="nearest")
    finish_axes(ax, grid, title if title is not None else rf"$\delta$ = {delta:.2f}")
    return ax


def plot_wave_stage(distance: np.ndarray, sites: np.ndarray, grid: Grid, level: float, ax: Axes | None = None, *,
                    obstacles: np.ndarray, agvd: np.ndarray) -> Axes:
    """The wave propagation (the paper's Fig. 3) when it has reached the distance `level` (metres).

    Parameters
    ----------
    distance : (ny, nx) ndarray of float64
        Wave distance of each cell, metres (``maps.npz["distance"]``; inf where never reached).
    sites : (ny, nx) ndarray of int
        Nearest site of each cell (``maps.npz["sites"]``); cells reached so far are coloured by
        their site.
    grid : Grid
    level : float
        Metres.
    ax : matplotlib Axes, optional
    obstacles : (ny, nx) ndarray of int
        Segmentation labels, drawn in the obstacle colour.
    agvd : (ny, nx) ndarray of bool
        AGVD cells; those reached so far are drawn in black.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    reached = np.isfinite(distance) & (distance <= level) & (obstacles == 0)
    base = pyplot().get_cmap("tab20")
    n = max(int(sites.max()) if sites.size else 0, 1)
    colours = [(1, 1, 1, 1)] + [tuple(0.55 + 0.45 * np.asarray(base((k - 1) % 20))[:3]) + (1.0,)
                                 for k in range(1, n + 1)]
    img = np.where(reached & (sites > 0), sites, 0)
    ax.imshow(img, origin="lower", extent=grid.extent, cmap=ListedColormap(colours), vmin=-0.5, vmax=n + 0.5,
              interpolation="nearest")
    _draw_obstacles(ax, obstacles, grid)
    front = agvd & reached
    mask = np.ma.masked_where(~front, np.ones(agvd.shape))
    ax.imshow(mask, origin="lower", extent=grid.extent, cmap=ListedColormap(["black"]), interpolation="nearest")
    finish_axes(ax, grid, f"wave distance ≤ {level:.3g} m")
    return ax
