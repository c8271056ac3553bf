"""Path planning on the roadmap graph.

A request ``start -> goal`` is served in four steps.

1. **Checks.** Both points must be finite, inside the open grid rectangle and in free space
   (clearance > 0, see :mod:`swarmtopo.topomap._clearance`), and in the same connected part of
   the free space (cells joined by grid moves, below), else :class:`~swarmtopo.errors.PlanningError`.
2. **Joining the roadmap.** Grid moves go between free cells, 8-connected without corner cutting
   (a diagonal move needs both cells it passes between to be free), so every move is a segment
   of positive clearance. ``connect="retract"`` (default) climbs the clearance of the cell
   centres (steepest ascent, like the retraction onto a Voronoi diagram) until it steps onto a
   roadmap cell, and finishes with the shortest grid path to the nearest roadmap cell if it
   stops on a plateau first; ``connect="shortest"`` takes the shortest grid path to the nearest
   roadmap cell (multi-source Dijkstra from the roadmap). Roadmap cells are the vertices of the
   usable edges' polylines (edges whose minimum clearance exceeds `min_clearance`) and the
   nodes. The connector is ``[start, centre of its cell, ..., roadmap cell]``.
3. **Graph search.** The edge containing the attachment vertex is split there (a node when the
   vertex is a node). Edge costs are ``length + W * ∫ ds / c`` (``W = clearance_weight`` in
   metres; ``W = 0`` is the plain length). One path: Dijkstra. ``k`` paths: Yen's k shortest
   simple paths (:func:`networkx.shortest_simple_paths` on the graph with every edge subdivided,
   so parallel edges count) in order of cost, keeping a path only when its homotopy signature
   (:mod:`swarmtopo.topomap._homotopy`) is new, until `k` classes are found or `max_candidates`
   candidates were examined. Paths are simple on the roadmap (no node twice), so classes that
   wind around an obstacle more than once are not enumerated.
4. **Result.** The polyline ``connector(start) + roadmap path + reverse(connector(goal))``, its
   length, its exact minimum clearance and its signature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import networkx as nx
import numpy as np

from ..errors import ParameterError, PlanningError
from ..grid import Grid
from ._clearance import ClearanceField, polyline_length
from ._graph import edge_polyline
from ._homotopy import Rays, signature

__all__ = ["PlannedPath", "PlanResult", "plan_paths", "FreeSpace", "Roadmap"]

Connect = Literal["retract", "shortest"]


@dataclass(frozen=True, eq=False)
class PlannedPath:
    """One planned path.

    Attributes
    ----------
    polyline : (n, 2) ndarray of float64
        Vertices from start to goal, metres (read-only).
    length : float
        Metres.
    min_clearance : float
        Exact minimum clearance along the polyline, metres (> 0: collision-free on the map).
    signature : tuple of int
        Homotopy signature: the reduced word of signed ray crossings (``+i``: crossing the
        upward ray of obstacle ``i`` left to right).
    cost : float
        Planning cost ``length + W * ∫ ds / c`` (equal to `length` when ``W = 0``).
    """

    polyline: np.ndarray
    length: float
    min_clearance: float
    signature: tuple[int, ...]
    cost: float

    def to_dict(self) -> dict[str, Any]:
        """``{"polyline": [[x, y], ...], "length", "min_clearance", "signature", "cost"}``."""
        return {"polyline": self.polyline.tolist(), "length": self.length, "min_clearance": self.min_clearance,
                "signature": list(self.signature), "cost": self.cost}


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The answer to a planning request.

    Attributes
    ----------
    paths : tuple of PlannedPath
        Pairwise in different homotopy classes, cheapest (shortest when ``W = 0``) first.
    start, goal : tuple of float
        The request, metres.
    k : int
        Number of paths asked for.
    complete : bool
        True when ``len(paths) == k``.
    message : str or None
        Why fewer than `k` paths came back (None when complete).
    """

    paths: tuple[PlannedPath, ...]
    start: tuple[float, float]
    goal: tuple[float, float]
    k: int
    complete: bool
    message: str | None

    def to_dict(self) -> dict[str, Any]:
        """The ``path.json`` document: ``{"paths": [...], "k", "n_classes", "complete", ...}``."""
        return {"paths": [p.to_dict() for p in self.paths], "start": list(self.start), "goal": list(self.goal),
                "k": self.k, "n_classes": len(self.paths), "complete": self.complete, "message": self.message}


# --------------------------------------------------------------------------- free space


class FreeSpace:
    """Grid moves through free cells (8-connected, no corner cutting) and their components.

    Parameters
    ----------
    occupied : (ny, nx) ndarray of bool
    grid : Grid
    """

    def __init__(self, occupied: np.ndarray, grid: Grid) -> None:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        free = ~np.asarray(occupied, dtype=bool)
        ny, nx = free.shape
        self.grid = grid
        self.free = free
        ids = np.arange(ny * nx, dtype=np.int64).reshape(ny, nx)
        h = grid.resolution
        rows, cols, w = [], [], []

        def add(a: np.ndarray, b: np.ndarray, ok: np.ndarray, length: float) -> None:
            rows.append(a[ok])
            cols.append(b[ok])
            w.append(np.full(int(ok.sum()), length))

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
        return g.indices[g.indptr[cell]:g.indptr[cell + 1]]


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
        from scipy.sparse.csgraph import dijkstra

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
        items: list[tuple] = []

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

    def component_of(self, item: tuple) -> int:
        node = item[1] if item[0] == "node" else item[1][0]
        return self.node_component[node]


# --------------------------------------------------------------------------- connectors


def _follow(pred: np.ndarray, cell: int) -> list[int]:
    path = [cell]
    while pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    return path


def _retract(cell: int, free: FreeSpace, roadmap: Roadmap, clearance: np.ndarray) -> list[int]:
    """Steepest clearance ascent from `cell` until a roadmap cell is stepped on."""
    path = [cell]
    cur = cell
    while roadmap.target[cur] < 0:
        nb = free.moves(cur)
        hits = nb[roadmap.target[nb] >= 0]
        if hits.size:
            path.append(int(hits[np.argmax(clearance[hits])]))
            return path
        better = nb[clearance[nb] > clearance[cur]]
        if better.size == 0:
            return path[:-1] + _follow(roadmap.pred, cur)
        cur = int(better[np.argmax(clearance[better])])
        path.append(cur)
    return path


def _connector(point: tuple[float, float], cell: int, free: FreeSpace, roadmap: Roadmap, clearance: np.ndarray,
               connect: str, pred: np.ndarray | None = None) -> tuple[list[list[float]], tuple]:
    if pred is not None:
        cells = _follow(pred, cell)
    elif connect == "retract":
        cells = _retract(cell, free, roadmap, clearance)
    else:
        cells = _follow(roadmap.pred, cell)
    nx_ = free.grid.nx
    xc, yc = free.grid.x_centers, free.grid.y_centers
    poly = [[float(point[0]), float(point[1])]] + [[float(xc[c % nx_]), float(yc[c // nx_])] for c in cells]
    return poly, roadmap.items[roadmap.target[cells[-1]]]


# --------------------------------------------------------------------------- planning


def _check_point(name: str, p: Any, field: ClearanceField) -> tuple[float, float]:
    try:
        arr = np.asarray(p, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as err:
        raise PlanningError(f"{name}: expected two coordinates (x, y) in metres, got {p!r}") from err
    if arr.size != 2:
        raise PlanningError(f"{name}: expected two coordinates (x, y) in metres, got {arr.size}")
    x, y = float(arr[0]), float(arr[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise PlanningError(f"{name}: expected finite coordinates, got ({x}, {y})")
    xmin, ymin, xmax, ymax = field.bounds
    if not field.inside(x, y):
        raise PlanningError(f"{name} ({x:g}, {y:g}) is outside the map, which spans "
                            f"x in ({xmin:g}, {xmax:g}) and y in ({ymin:g}, {ymax:g}) m")
    if not field.at(x, y) > 0:
        raise PlanningError(f"{name} ({x:g}, {y:g}) is inside an obstacle (or on its boundary)")
    return x, y


def _split(h: nx.MultiGraph, attach: dict[str, tuple], field: ClearanceField, w: float) -> dict[str, Any]:
    """Insert the attachment points into `h` (in place); returns the node of each name."""
    node_for: dict[str, Any] = {}
    by_edge: dict[tuple, list[tuple[int, str]]] = {}
    for name, item in attach.items():
        if item[0] == "node":
            node_for[name] = item[1]
        else:
            by_edge.setdefault(item[1], []).append((item[2], name))
    for (u, v, k), hits in by_edge.items():
        d = h.edges[u, v, k]
        a = d["polyline_from"]
        b = v if a == u else u
        poly = edge_polyline(h, a, b, k)
        h.remove_edge(u, v, k)
        idx_node: dict[int, str] = {}
        for i, name in sorted(hits):
            node_for[name] = idx_node.setdefault(i, name)
        cuts = sorted(idx_node)
        ends = [a] + [idx_node[i] for i in cuts] + [b]
        bounds = [0] + cuts + [len(poly) - 1]
        for j in range(len(ends) - 1):
            piece = poly[bounds[j]:bounds[j + 1] + 1]
            _, inv = field.integrals(piece)
            length = polyline_length(np.asarray(piece))
            h.add_edge(ends[j], ends[j + 1], polyline=piece, polyline_from=ends[j], length=length,
                       inv_clearance=inv, cost=length + w * inv)
    return node_for


def plan_paths(field: ClearanceField, free: FreeSpace, roadmap: Roadmap, rays: Rays,
               start: Any, goal: Any, *, k: int = 1, clearance_weight: float = 0.0, connect: Connect = "retract",
               max_candidates: int | None = None) -> PlanResult:
    """Plan up to `k` paths in distinct homotopy classes (see the module docstring).

    Parameters
    ----------
    field : ClearanceField
    free : FreeSpace
    roadmap : Roadmap
    rays : Rays
    start, goal : sequence of two floats
        Metres.
    k : int, optional
        Number of homotopy classes asked for (>= 1).
    clearance_weight : float, optional
        ``W`` in metres (>= 0).
    connect : {"retract", "shortest"}, optional
    max_candidates : int, optional
        Bound on the candidate paths examined (default ``max(20, 10 k)``).

    Returns
    -------
    PlanResult

    Raises
    ------
    PlanningError
        A bad start or goal, or a goal unreachable from the start.
    ParameterError
        Bad `k`, `clearance_weight`, `connect` or `max_candidates`.
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ParameterError(f"k: expected a positive integer, got {k!r}")
    w = float(clearance_weight)
    if not (math.isfinite(w) and w >= 0):
        raise ParameterError(f"clearance_weight: expected a non-negative number of metres, got {clearance_weight!r}")
    if connect not in ("retract", "shortest"):
        raise ParameterError(f"connect: expected 'retract' or 'shortest', got {connect!r}")
    cap = max(20, 10 * int(k)) if max_candidates is None else int(max_candidates)
    if cap < 1:
        raise ParameterError(f"max_candidates: expected a positive integer, got {max_candidates!r}")
    s = _check_point("start", start, field)
    g = _check_point("goal", goal, field)
    cs, cg = _cell_of(s, field), _cell_of(g, field)
    if free.component[cs] != free.component[cg]:
        raise PlanningError(f"goal ({g[0]:g}, {g[1]:g}) is unreachable from start ({s[0]:g}, {s[1]:g}): they lie in "
                            "different connected parts of the free space")
    for name, c, p in (("start", cs, s), ("goal", cg, g)):
        if not np.isfinite(roadmap.dist[c]):
            raise PlanningError(f"{name} ({p[0]:g}, {p[1]:g}): no roadmap cell can be reached from it")
    clr = field.centres().ravel()
    conn_s, item_s = _connector(s, cs, free, roadmap, clr, connect)
    conn_g, item_g = _connector(g, cg, free, roadmap, clr, connect)
    if roadmap.component_of(item_s) != roadmap.component_of(item_g):
        conn_s, conn_g, item_s, item_g = _reattach(s, g, cs, cg, conn_s, conn_g, item_s, item_g, free, roadmap, clr)

    h = nx.MultiGraph()
    for n in roadmap.graph.nodes:
        h.add_node(n)
    for u, v, key, d in roadmap.graph.edges(keys=True, data=True):
        h.add_edge(u, v, key=key, polyline=d["polyline"], polyline_from=d["polyline_from"], length=d["length"],
                   inv_clearance=d["inv_clearance"], cost=d["length"] + w * d["inv_clearance"])
    node_for = _split(h, {"start": item_s, "goal": item_g}, field, w)
    ns, ng = node_for["start"], node_for["goal"]
    conn_cost = sum(polyline_length(np.asarray(c)) + w * field.integrals(c)[1] for c in (conn_s, conn_g))

    simple = nx.Graph()
    simple.add_nodes_from(h.nodes)
    for u, v, key, d in h.edges(keys=True, data=True):
        if u != v:
            mid = ("edge", u, v, key)
            simple.add_edge(u, mid, weight=0.5 * d["cost"])
            simple.add_edge(mid, v, weight=0.5 * d["cost"])
    try:
        if ns == ng:
            candidates: Any = iter([[ns]])
        elif k == 1:
            candidates = iter([nx.dijkstra_path(simple, ns, ng, weight="weight")])
        else:
            candidates = nx.shortest_simple_paths(simple, ns, ng, weight="weight")
        paths: list[PlannedPath] = []
        seen: set[tuple[int, ...]] = set()
        examined = 0
        exhausted = True
        for route in candidates:
            if examined >= cap:
                exhausted = False
                break
            examined += 1
            poly, cost = _route_polyline(h, route)
            full = _dedupe(conn_s + poly[1:] + conn_g[::-1][1:] if poly else conn_s + conn_g[::-1][1:])
            sig = signature(full, rays)
            if sig in seen:
                continue
            seen.add(sig)
            arr = np.asarray(full, dtype=np.float64)
            arr.setflags(write=False)
            paths.append(PlannedPath(arr, polyline_length(arr), field.polyline_min(arr), sig, cost + conn_cost))
            if len(paths) == k:
                break
    except nx.NetworkXNoPath as err:
        raise PlanningError(f"goal ({g[0]:g}, {g[1]:g}) is unreachable from start ({s[0]:g}, {s[1]:g}) "
                            "on the roadmap") from err
    paths.sort(key=lambda p: p.cost)
    message = None
    if len(paths) < k:
        why = "all simple roadmap paths examined" if exhausted else f"search stopped after {cap} candidate paths"
        message = (f"only {len(paths)} distinct homotopy class(es) between start and goal on the roadmap, "
                   f"{k} asked for ({why})")
    return PlanResult(tuple(paths), s, g, int(k), len(paths) == k, message)


def _cell_of(p: tuple[float, float], field: ClearanceField) -> int:
    grid = field.grid
    xmin, ymin, _, _ = field.bounds
    h = grid.resolution
    iy = min(max(int(math.floor((p[1] - ymin) / h)), 0), grid.ny - 1)
    ix = min(max(int(math.floor((p[0] - xmin) / h)), 0), grid.nx - 1)
    return iy * grid.nx + ix


def _reattach(s, g, cs, cg, conn_s, conn_g, item_s, item_g, free: FreeSpace, roadmap: Roadmap, clr):
    """Attach both ends to one roadmap component (shortest grid paths), or raise PlanningError."""
    from scipy.sparse.csgraph import dijkstra

    for fixed, other_name in ((item_s, "goal"), (item_g, "start")):
        comp = roadmap.component_of(fixed)
        cells = np.array([c for c in roadmap.cells if roadmap.component_of(roadmap.items[roadmap.target[c]]) == comp])
        dist, pred, _ = dijkstra(free.csgraph, directed=False, indices=cells, return_predecessors=True, min_only=True)
        if other_name == "goal" and np.isfinite(dist[cg]):
            conn_g, item_g = _connector(g, cg, free, roadmap, clr, "shortest", pred)
            return conn_s, conn_g, item_s, item_g
        if other_name == "start" and np.isfinite(dist[cs]):
            conn_s, item_s = _connector(s, cs, free, roadmap, clr, "shortest", pred)
            return conn_s, conn_g, item_s, item_g
    raise PlanningError(f"goal ({g[0]:g}, {g[1]:g}) is unreachable from start ({s[0]:g}, {s[1]:g}) on the roadmap")


def _route_polyline(h: nx.MultiGraph, route: list) -> tuple[list[list[float]], float]:
    """Polyline and cost of a route ``[n0, ("edge", u, v, key), n1, ...]`` in the subdivided graph."""
    if len(route) == 1:
        return [], 0.0
    poly: list[list[float]] = []
    cost = 0.0
    for a, mid, b in zip(route[0::2], route[1::2], route[2::2]):
        _, u, v, key = mid
        piece = edge_polyline(h, a, b, key)
        cost += h.edges[u, v, key]["cost"]
        poly += piece if not poly else piece[1:]
    return poly, cost


def _dedupe(poly: list[list[float]]) -> list[list[float]]:
    out = [poly[0]]
    for p in poly[1:]:
        if p[0] != out[-1][0] or p[1] != out[-1][1]:
            out.append(p)
    return out

