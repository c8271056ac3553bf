"""The free space and the roadmap of the planner, and the connectors that join them.

See :mod:`swarmtopo.topomap._plan` for the planning request as a whole: :class:`FreeSpace` holds
the grid moves (8-connected, no corner cutting) and their components, :class:`Roadmap` the
usable edges, their attachment cells and the distance field from them, and :func:`connector`
the path from a start or goal to the roadmap (``"retract"`` or ``"shortest"``), after the
:func:`lead_in` that takes it out of the positional-uncertainty margin of a map that has one.
"""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from ..errors import PlanningError
from ..grid import Grid

__all__ = ["FreeSpace", "Item", "Point", "Polyline", "Roadmap", "connector", "follow", "lead_in", "margin_cost",
           "reattach", "retract", "splice_lead"]

#: A roadmap item: ``("node", n)`` or ``("edge", (u, v, key), i)`` (vertex ``i`` of the polyline).
Item = tuple[Any, ...]
#: A point ``(x, y)``, metres.
Point = tuple[float, float]
#: A polyline ``[[x, y], ...]``, metres.
Polyline = list[list[float]]


class FreeSpace:
    """Grid moves through free cells (8-connected, no corner cutting) and their components.

    Parameters
    ----------
    occupied : (ny, nx) ndarray of bool
    grid : Grid
    cost : (ny, nx) ndarray of float64, optional, keyword-only
        A cost per metre of each cell (``>= 1`` where free; default 1 everywhere): a move between
        cells ``a`` and ``b`` weighs its length times ``(cost_a + cost_b) / 2`` in :attr:`csgraph`,
        so shortest paths over it minimise ``∫ cost ds`` (the trapezoid rule over each move).
        Connectivity does not depend on it.
    """

    def __init__(self, occupied: np.ndarray, grid: Grid, *, cost: np.ndarray | None = None) -> None:
        free = ~np.asarray(occupied, dtype=bool)
        ny, nx = free.shape
        self.grid = grid
        self.free = free
        ids = np.arange(ny * nx, dtype=np.int64).reshape(ny, nx)
        h = grid.resolution
        per_m = np.ones(ny * nx) if cost is None else np.asarray(cost, dtype=np.float64).ravel()
        rows, cols, w = [], [], []

        def add(a: np.ndarray, b: np.ndarray, ok: np.ndarray, length: float) -> None:
            rows.append(a[ok])
            cols.append(b[ok])
            w.append(length * 0.5 * (per_m[a[ok]] + per_m[b[ok]]))

        add(ids[:, :-1], ids[:, 1:], free[:, :-1] & free[:, 1:], h)
        add(ids[:-1, :], ids[1:, :], free[:-1, :] & free[1:, :], h)
        quad = free[:-1, :-1] & free[1:, 1:] & free[1:, :-1] & free[:-1, 1:]
        add(ids[:-1, :-1], ids[1:, 1:], quad, h * math.sqrt(2.0))
        add(ids[:-1, 1:], ids[1:, :-1], quad, h * math.sqrt(2.0))
        r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
        m = coo_matrix((np.concatenate([ww, ww]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                       shape=(ny * nx, ny * nx))
        self.csgraph = m.tocsr()
        _, self.component = connected_components(self.csgraph, directed=False)

    def moves(self, cell: int) -> np.ndarray:
        """Flat indices of the cells one grid move away from flat cell `cell`."""
        g = self.csgraph
        out: np.ndarray = g.indices[g.indptr[cell]:g.indptr[cell + 1]]
        return out


def margin_cost(clearance: np.ndarray, margin: float) -> np.ndarray:
    """The cost per metre of the connectors' cells on a map with a positional-uncertainty margin.

    Parameters
    ----------
    clearance : (ny, nx) ndarray of float64
        Clearance of every cell centre from the blocked cells, metres.
    margin : float
        The margin ``m > 0``, metres (the map's ``sigma_eff``).

    Returns
    -------
    (ny, nx) ndarray of float64
        ``1 + m / (c - m)`` where the clearance ``c`` exceeds ``m`` (the safe cells), 1 elsewhere
        (cells the connectors do not use).

    Notes
    -----
    ``c - m`` is the clearance the map guarantees (the lower bound of the roadmap's edges), ``m``
    its uncertainty: a move whose guaranteed clearance is small beside the uncertainty is dear,
    one clear of the margin by several ``m`` costs little more than its length. The roadmap's
    own edge cost ``length + W ∫ ds / c`` has the same form, with the map's uncertainty as
    ``W``. A shortest grid path over plain lengths runs along the margin's edge, where a
    vertex of the true obstacle that the blur cut back reaches furthest (on the held-out regime
    seed 13135 a connector ran 390 cells along it and three of its cells were inside a 57
    degree vertex); over this cost it keeps to the middle of the free space where it can.

    Examples
    --------
    >>> margin_cost(np.array([0.05, 0.15, 0.3]), 0.1).round(3).tolist()
    [1.0, 3.0, 1.5]
    """
    c = np.asarray(clearance, dtype=np.float64)
    out: np.ndarray = np.ones_like(c)
    safe = c > margin
    out[safe] = 1.0 + margin / (c[safe] - margin)
    return out


# --------------------------------------------------------------------------- roadmap


class Roadmap:
    """The usable part of a roadmap graph, its attachment cells and their distance field.

    Parameters
    ----------
    graph : networkx.MultiGraph
    free : FreeSpace
    min_clearance : float
        Edges whose minimum clearance is at most this (metres) are not used.
    """

    def __init__(self, graph: nx.MultiGraph, free: FreeSpace, *, min_clearance: float = 0.0) -> None:
        grid = free.grid
        ny, nx_ = grid.shape
        usable = nx.MultiGraph()
        usable.graph.update(graph.graph)
        for n, d in graph.nodes(data=True):
            usable.add_node(n, **d)
        for u, v, k, d in graph.edges(keys=True, data=True):
            if d["min_clearance"] > min_clearance:
                usable.add_edge(u, v, key=k, **d)
        self.graph = usable
        comp = {}
        for i, members in enumerate(nx.connected_components(usable)):
            for n in members:
                comp[n] = i
        self.node_component = comp
        target = np.full(ny * nx_, -1, dtype=np.int64)
        items: list[Item] = []

        def flat(x: float, y: float) -> int:
            iy, ix = grid.index_of(x, y)
            return int(iy) * nx_ + int(ix)

        for n, d in graph.nodes(data=True):
            if usable.degree(n) > 0 or graph.degree(n) == 0:
                f = flat(d["x"], d["y"])
                if target[f] < 0 and free.free.ravel()[f]:
                    target[f] = len(items)
                    items.append(("node", n))
        for u, v, k, d in usable.edges(keys=True, data=True):
            poly = d["polyline"]
            for i in range(1, len(poly) - 1):
                f = flat(*poly[i])
                if target[f] < 0 and free.free.ravel()[f]:
                    target[f] = len(items)
                    items.append(("edge", (u, v, k), i))
        self.target = target
        self.items = items
        cells = np.flatnonzero(target >= 0)
        self.cells = cells
        if cells.size:
            self.dist, self.pred, _ = dijkstra(free.csgraph, directed=False, indices=cells,
                                               return_predecessors=True, min_only=True)
        else:
            self.dist = np.full(ny * nx_, np.inf)
            self.pred = np.full(ny * nx_, -9999, dtype=np.int64)

    def component_of(self, item: Item) -> int:
        """The roadmap component of an item's node (an edge's first end)."""
        node = item[1] if item[0] == "node" else item[1][0]
        return self.node_component[node]


# --------------------------------------------------------------------------- connectors


def follow(pred: np.ndarray, cell: int) -> list[int]:
    """Cells from `cell` along the predecessors `pred` (flat indices) to a source."""
    path = [cell]
    while pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return path


def _steeper(cur: int, free: FreeSpace, clearance: np.ndarray) -> int | None:
    """The clearest cell one move from `cur` that is strictly clearer than it (None if none)."""
    nb = free.moves(cur)
    better = nb[clearance[nb] > clearance[cur]]
    return int(better[np.argmax(clearance[better])]) if better.size else None


def retract(cell: int, free: FreeSpace, roadmap: Roadmap, clearance: np.ndarray) -> list[int]:
    """Steepest clearance ascent from `cell` until a roadmap cell is stepped on."""
    path = [cell]
    cur = cell
    while roadmap.target[cur] < 0:
        nb = free.moves(cur)
        hits = nb[roadmap.target[nb] >= 0]
        if hits.size:
            path.append(int(hits[np.argmax(clearance[hits])]))
            return path
        step = _steeper(cur, free, clearance)
        if step is None:
            return path[:-1] + follow(roadmap.pred, cur)
        cur = step
        path.append(cur)
    return path


def lead_in(cell: int, free: FreeSpace, safe: np.ndarray, clearance: np.ndarray) -> list[int] | None:
    """Steepest clearance ascent from `cell` over the moves of `free` until a `safe` cell.

    Parameters
    ----------
    cell : int
        Flat index of the start (or goal) cell.
    free : FreeSpace
        The moves the ascent may take (every free cell, the margin's too).
    safe : (ny * nx,) ndarray of bool
        The cells the connectors may use (flat): those whose centre clears the obstacles by more
        than the map's positional-uncertainty margin.
    clearance : (ny * nx,) ndarray of float64
        Clearance of every cell centre, metres (flat).

    Returns
    -------
    list of int or None
        The cells from `cell` to the first safe one (``[cell]`` when `cell` is safe), each
        clearer than the one before; None when the ascent stalls first (no neighbour is clearer).

    Examples
    --------
    >>> occ = np.zeros((1, 5), dtype=bool); occ[0, 0] = True
    >>> from swarmtopo.grid import Grid
    >>> free = FreeSpace(occ, Grid(1.0, (0.0, 0.0), (1, 5)))
    >>> clr = np.array([0.0, 0.5, 1.5, 2.5, 3.5])
    >>> lead_in(1, free, clr > 2.0, clr)
    [1, 2, 3]
    >>> lead_in(1, free, clr > 9.0, clr) is None
    True
    """
    path = [cell]
    while not safe[path[-1]]:
        step = _steeper(path[-1], free, clearance)
        if step is None:
            return None
        path.append(step)
    return path


def splice_lead(conn: Polyline, lead: list[int], grid: Grid) -> Polyline:
    """The connector `conn` (``[point, centre of lead[-1], ...]``) with the lead-in's cell centres
    put between its point and its first cell."""
    nx_ = grid.nx
    centres = [[float(grid.x_centers[c % nx_]), float(grid.y_centers[c // nx_])] for c in lead[:-1]]
    return conn[:1] + centres + conn[1:]


def connector(point: Point, cell: int, free: FreeSpace, roadmap: Roadmap, clearance: np.ndarray,
              connect: str, pred: np.ndarray | None = None) -> tuple[Polyline, Item]:
    """Path from `point` (in flat cell `cell`) to the roadmap and the item it ends on.

    Along `pred` (predecessors of a multi-source shortest-path search) when given, else by
    :func:`retract` (``connect == "retract"``) or the roadmap's own shortest-path field.
    """
    if pred is not None:
        cells = follow(pred, cell)
    elif connect == "retract":
        cells = retract(cell, free, roadmap, clearance)
    else:
        cells = follow(roadmap.pred, cell)
    nx_ = free.grid.nx
    xc, yc = free.grid.x_centers, free.grid.y_centers
    poly = [[float(point[0]), float(point[1])]] + [[float(xc[c % nx_]), float(yc[c // nx_])] for c in cells]
    return poly, roadmap.items[roadmap.target[cells[-1]]]


def reattach(s: Point, g: Point, cs: int, cg: int, conn_s: Polyline, conn_g: Polyline, item_s: Item, item_g: Item,
             free: FreeSpace, roadmap: Roadmap, clr: np.ndarray) -> tuple[Polyline, Polyline, Item, Item]:
    """Attach both ends to one roadmap component (shortest grid paths), or raise PlanningError."""
    for fixed, other_name in ((item_s, "goal"), (item_g, "start")):
        comp = roadmap.component_of(fixed)
        cells = np.array([c for c in roadmap.cells if roadmap.component_of(roadmap.items[roadmap.target[c]]) == comp])
        dist, pred, _ = dijkstra(free.csgraph, directed=False, indices=cells, return_predecessors=True, min_only=True)
        if other_name == "goal" and np.isfinite(dist[cg]):
            conn_g, item_g = connector(g, cg, free, roadmap, clr, "shortest", pred)
            return conn_s, conn_g, item_s, item_g
        if other_name == "start" and np.isfinite(dist[cs]):
            conn_s, item_s = connector(s, cs, free, roadmap, clr, "shortest", pred)
            return conn_s, conn_g, item_s, item_g
    raise PlanningError(f"goal ({g[0]:g}, {g[1]:g}) is unreachable from start ({s[0]:g}, {s[1]:g}) on the roadmap")
