"""The roadmap of a :class:`~swarmtopo.topomap.TopoMap` and planned paths."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ._base import OBSTACLE_COLOUR, display_raster, finish_axes, new_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..topomap import PlannedPath, TopoMap

__all__ = ["plot_topomap"]

_PATH_COLOURS = ("#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")


def plot_topomap(topomap: TopoMap, *, paths: Sequence[PlannedPath] = (), ax: Axes | None = None,
                 nodes: bool = True, title: str | None = None) -> Axes:
    """Draw the map (obstacles), the roadmap under planned paths, and their start and goal.

    Parameters
    ----------
    topomap : TopoMap
        The roadmap (its graph's edge polylines and node positions, metres) and the map's
        obstacle labels.
    paths : sequence of PlannedPath, optional
        Paths to draw over the roadmap, e.g. ``topomap.plan(start, goal, k=3).paths``; each
        gets its own colour and a legend entry with its length and clearance; the first path's
        ends are marked "start" (circle) and "goal" (star). The legend sits below the map.
    ax : matplotlib Axes, optional
        Drawn into; a new figure when None.
    nodes : bool, optional
        Mark the nodes (junctions and endpoints), default True.
    title : str, optional
        Default: the number of nodes, edges and obstacles.

    Returns
    -------
    matplotlib.axes.Axes
    """
    from matplotlib.colors import ListedColormap  # lazy: heavy, optional for the library

    ax = new_axes(ax)
    grid, graph = topomap.grid, topomap.graph
    ax.imshow(display_raster(topomap.obstacles != 0, "any").astype(np.uint8), origin="lower", extent=grid.extent,
              cmap=ListedColormap(["white", OBSTACLE_COLOUR]), vmin=0, vmax=1, interpolation="nearest")
    paths = list(paths or ())
    road = "0.45" if paths else "k"  # under paths, the roadmap steps back
    for i, (_, _, d) in enumerate(graph.edges(data=True)):
        p = np.asarray(d["polyline"])
        ax.plot(p[:, 0], p[:, 1], color=road, lw=1.0, zorder=2, label="roadmap" if i == 0 else None)
    if nodes and graph.number_of_nodes():
        xy = np.array([[d["x"], d["y"]] for _, d in graph.nodes(data=True)])
        ax.scatter(xy[:, 0], xy[:, 1], s=14, color=road, zorder=3, label="roadmap node")
    for i, path in enumerate(paths):
        p = path.polyline
        colour = _PATH_COLOURS[i % len(_PATH_COLOURS)]
        # later paths wider and below, so that shared stretches show every path
        ax.plot(p[:, 0], p[:, 1], color=colour, lw=1.6 + 1.6 * i, zorder=4 + len(paths) - i,
                solid_capstyle="round",
                label=f"path {i + 1}: {path.length:.2f} m, clearance {path.min_clearance:.3f} m")
    if paths:
        first = paths[0].polyline
        z = 6 + len(paths)
        ax.scatter([first[0, 0]], [first[0, 1]], marker="o", s=70, color="#2ca02c", edgecolors="k", zorder=z,
                   label="start")
        ax.scatter([first[-1, 0]], [first[-1, 1]], marker="*", s=150, color="#ffbf00", edgecolors="k", zorder=z,
                   label="goal")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=7, framealpha=0.9)
    finish_axes(ax, grid, title if title is not None else f"roadmap: {graph.number_of_nodes()} nodes, "
                f"{graph.number_of_edges()} edges, {topomap.n_obstacles} obstacle(s)")
    return ax
