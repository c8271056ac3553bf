"""Path planning on the roadmap graph.

A request ``start -> goal`` is served in four steps.

1. **Checks.** Both points must be finite, inside the open grid rectangle, not in an unknown
   cell (``state == 2``, when the map has them), in free space (clearance > 0, see
   :mod:`swarmtopo.topomap._clearance`; unknown cells are blocked) and in the same connected
   part of the free space (cells joined by grid moves, below), else
   :class:`~swarmtopo.errors.PlanningError`.
2. **Joining the roadmap.** Grid moves go between free cells, 8-connected without corner cutting
   (a diagonal move needs both cells it passes between to be free), so every move is a segment
   of positive clearance. ``connect="retract"`` (default) climbs the clearance of the cell
   centres (steepest ascent, like the retraction onto a Voronoi diagram) until it steps onto a
   roadmap cell, and finishes with the shortest grid path to the nearest roadmap cell if it
   stops on a plateau first; ``connect="shortest"`` takes the shortest grid path to the nearest
   roadmap cell (multi-source Dijkstra from the roadmap). Roadmap cells are the vertices of the
   usable edges' polylines (edges whose minimum clearance exceeds `min_clearance`) and the
   nodes. The connector is ``[start, centre of its cell, ..., roadmap cell]``.

   On a map with a positional-uncertainty margin ``m > 0`` (an evidence build's ``sigma_eff``,
   the graph's ``clearance_margin_m``) a mapped edge may lie up to about ``m`` short of the true
   one, so the connectors, like the roadmap, keep their cell centres more than ``m`` from every
   blocked cell (`safe`). A start or goal inside the margin first takes a lead-in
   (:func:`~swarmtopo.topomap._roadmap.lead_in`): steepest clearance ascent, each cell clearer
   than the last, until a cell outside the margin; it is refused if the ascent stalls first.
   Ends joined only through the margin (a gap narrower than ``2 m``) are refused like ends in
   different parts of the free space. Past the lead-in the connectors' grid paths are the
   cheapest, not the shortest: a move costs its length times ``1 + m / (c - m)`` (the mean of
   its two cells; :func:`~swarmtopo.topomap._roadmap.margin_cost`), ``c`` the clearance of the
   cell centre and ``c - m`` the clearance the map guarantees, so they keep to the middle of the
   free space instead of running along the margin's edge, where a vertex that the blur cut back
   reaches furthest. Which ends can be joined does not change.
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

:func:`plan_paths` runs these as named phases: :func:`check_options`, :func:`attach_ends`
(steps 1-2), :func:`search_graph` and :func:`subdivide` (the graph of step 3) and
:func:`enumerate_classes` (step 3's search and step 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import networkx as nx
import numpy as np

from ..errors import ParameterError, PlanningError
from ._clearance import ClearanceField, cell_indices, polyline_length
from ._edit import edge_polyline
from ._homotopy import Rays, signature
from ._roadmap import FreeSpace, Item, Polyline, Roadmap, connector, lead_in, reattach, splice_lead

__all__ = ["Attachment", "FreeSpace", "PlanResult", "PlannedPath", "Roadmap", "attach_ends", "check_options",
           "enumerate_classes", "plan_paths", "search_graph", "subdivide"]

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


# --------------------------------------------------------------------------- planning


def _check_point(name: str, p: Any, field: ClearanceField, unknown: np.ndarray | None = None) -> tuple[float, float]:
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
    if unknown is not None and unknown[cell_indices(field.grid, x, y)]:
        raise PlanningError(f"{name} ({x:g}, {y:g}) is in unknown space: the data does not show whether that cell "
                            "is free; plan from explored free space")
    if not field.at(x, y) > 0:
        raise PlanningError(f"{name} ({x:g}, {y:g}) is inside an obstacle (or on its boundary)")
    return x, y


def _split(h: nx.MultiGraph, attach: dict[str, Item], field: ClearanceField, w: float) -> dict[str, Any]:
    """Insert the attachment points into `h` (in place); returns the node of each name."""
    node_for: dict[str, Any] = {}
    by_edge: dict[Item, list[tuple[int, str]]] = {}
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
               max_candidates: int | None = None, unknown: np.ndarray | None = None,
               robot_radius: float = 0.0, safe: FreeSpace | None = None, margin: float = 0.0) -> PlanResult:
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
    robot_radius : float, optional
        Metres (default 0): a start or goal whose cell centre is closer than this to an obstacle
        is refused (`free` is then expected to block every such cell).
    unknown : (ny, nx) ndarray of bool, optional
        The unknown cells (blocked in `field` and `free`): a start or goal there is refused
        with a message saying so.
    safe : FreeSpace, optional
        The grid moves the connectors may use, through the cells whose centre clears the blocked
        cells by more than `margin` (default `free`: no margin); `roadmap` is built on it.
    margin : float, optional
        The positional-uncertainty margin `safe` keeps, metres (default 0; for the messages).

    Returns
    -------
    PlanResult

    Raises
    ------
    PlanningError
        A bad start or goal (outside the map, in unknown space, in an obstacle), or a goal
        unreachable from the start.
    ParameterError
        Bad `k`, `clearance_weight`, `connect` or `max_candidates`.
    """
    w, cap = check_options(k, clearance_weight, connect, max_candidates)
    att = attach_ends(field, free, roadmap, start, goal, connect, unknown=unknown, robot_radius=robot_radius,
                      safe=safe, margin=margin)
    h, ns, ng = search_graph(roadmap, att, field, w)
    conn_cost = sum((polyline_length(np.asarray(c)) + w * field.integrals(c)[1] for c in (att.conn_s, att.conn_g)), 0.0)
    try:
        paths, exhausted = enumerate_classes(h, subdivide(h), ns, ng, att, field, rays, k=int(k), cap=cap,
                                             conn_cost=conn_cost)
    except nx.NetworkXNoPath as err:
        raise PlanningError(f"goal ({att.goal[0]:g}, {att.goal[1]:g}) is unreachable from start "
                            f"({att.start[0]:g}, {att.start[1]:g}) on the roadmap") from err
    paths.sort(key=lambda p: p.cost)
    message = None
    if len(paths) < k:
        why = "all simple roadmap paths examined" if exhausted else f"search stopped after {cap} candidate paths"
        message = (f"only {len(paths)} distinct homotopy class(es) between start and goal on the roadmap, "
                   f"{k} asked for ({why})")
    return PlanResult(tuple(paths), att.start, att.goal, int(k), len(paths) == k, message)


def check_options(k: Any, clearance_weight: Any, connect: Any, max_candidates: Any) -> tuple[float, int]:
    """Phase 0: the weight ``W`` (float) and the candidate bound, or ParameterError."""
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
    return w, cap


@dataclass(frozen=True, eq=False)
class Attachment:
    """Start and goal joined to one component of the roadmap.

    Attributes
    ----------
    start, goal : tuple of float
        The checked points, metres.
    conn_s, conn_g : list of [x, y]
        Connectors from the point to its roadmap cell, metres.
    item_s, item_g : tuple
        The roadmap item each connector ends on (``Roadmap.items``).
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    conn_s: Polyline
    conn_g: Polyline
    item_s: Item
    item_g: Item


def attach_ends(field: ClearanceField, free: FreeSpace, roadmap: Roadmap, start: Any, goal: Any,
                connect: str, *, unknown: np.ndarray | None = None, robot_radius: float = 0.0,
                safe: FreeSpace | None = None, margin: float = 0.0) -> Attachment:
    """Phases 1-2: check both points and join them to one roadmap component, or PlanningError.

    With `safe` (the moves outside the positional-uncertainty `margin`) each end takes its
    lead-in out of the margin over the moves of `free`, and the connectors use `safe` only.
    """
    s = _check_point("start", start, field, unknown)
    g = _check_point("goal", goal, field, unknown)
    cs, cg = _cell_of(s, field), _cell_of(g, field)
    clr = field.centres().ravel()
    if robot_radius > 0:
        for name, c, p in (("start", cs, s), ("goal", cg, g)):
            if clr[c] < robot_radius:
                raise PlanningError(f"{name} ({p[0]:g}, {p[1]:g}): its cell is {clr[c]:.3g} m from the nearest "
                                    f"obstacle, closer than the robot radius {robot_radius:g} m")
    space = free if safe is None else safe
    leads = {"start": [cs], "goal": [cg]}
    if safe is not None:
        for name, c, p in (("start", cs, s), ("goal", cg, g)):
            lead = lead_in(c, free, safe.free.ravel(), clr)
            if lead is None:
                raise PlanningError(f"{name} ({p[0]:g}, {p[1]:g}): its cell is {clr[c]:.3g} m from the nearest "
                                    f"obstacle, within the map's positional uncertainty ({margin:.3g} m), and "
                                    "climbing away from the obstacles does not leave that margin")
            leads[name] = lead
    es, eg = leads["start"][-1], leads["goal"][-1]
    if space.component[es] != space.component[eg]:
        within = f" more than {margin:.3g} m (the map's positional uncertainty) from the obstacles" if margin > 0 else ""
        raise PlanningError(f"goal ({g[0]:g}, {g[1]:g}) is unreachable from start ({s[0]:g}, {s[1]:g}): they lie in "
                            f"different connected parts of the free space{within}")
    for name, c, p in (("start", es, s), ("goal", eg, g)):
        if not np.isfinite(roadmap.dist[c]):
            raise PlanningError(f"{name} ({p[0]:g}, {p[1]:g}): no roadmap cell can be reached from it")
    conn_s, item_s = connector(s, es, space, roadmap, clr, connect)
    conn_g, item_g = connector(g, eg, space, roadmap, clr, connect)
    if roadmap.component_of(item_s) != roadmap.component_of(item_g):
        conn_s, conn_g, item_s, item_g = reattach(s, g, es, eg, conn_s, conn_g, item_s, item_g, space, roadmap, clr)
    conn_s, conn_g = (splice_lead(c, leads[n], field.grid) for c, n in ((conn_s, "start"), (conn_g, "goal")))
    return Attachment(s, g, conn_s, conn_g, item_s, item_g)


def search_graph(roadmap: Roadmap, att: Attachment, field: ClearanceField, w: float) -> tuple[nx.MultiGraph, Any, Any]:
    """Phase 3a: the usable roadmap with edge costs, split at the attachment points.

    Returns the graph and the nodes of the start and the goal.
    """
    h = nx.MultiGraph()
    for n in roadmap.graph.nodes:
        h.add_node(n)
    for u, v, key, d in roadmap.graph.edges(keys=True, data=True):
        h.add_edge(u, v, key=key, polyline=d["polyline"], polyline_from=d["polyline_from"], length=d["length"],
                   inv_clearance=d["inv_clearance"], cost=d["length"] + w * d["inv_clearance"])
    node_for = _split(h, {"start": att.item_s, "goal": att.item_g}, field, w)
    return h, node_for["start"], node_for["goal"]


def subdivide(h: nx.MultiGraph) -> nx.Graph:
    """Phase 3b: a simple graph with every non-loop edge of `h` split by a middle node.

    The middle node ``("edge", u, v, key)`` carries half the cost on each side, so parallel
    edges become distinct simple paths; self-loops are dropped (a simple path never uses one).
    """
    simple = nx.Graph()
    simple.add_nodes_from(h.nodes)
    for u, v, key, d in h.edges(keys=True, data=True):
        if u != v:
            mid = ("edge", u, v, key)
            simple.add_edge(u, mid, weight=0.5 * d["cost"])
            simple.add_edge(mid, v, weight=0.5 * d["cost"])
    return simple


def enumerate_classes(h: nx.MultiGraph, simple: nx.Graph, ns: Any, ng: Any, att: Attachment, field: ClearanceField,
                      rays: Rays, *, k: int, cap: int, conn_cost: float) -> tuple[list[PlannedPath], bool]:
    """Phase 3c-4: candidate routes in order of cost, one path per new homotopy signature.

    Returns the paths (in the order found) and whether the candidates ran out before `cap`.
    Raises :class:`networkx.NetworkXNoPath` when the goal's node cannot be reached.
    """
    if ns == ng:
        candidates: Any = iter([[ns]])
    elif k == 1:
        candidates = iter([nx.dijkstra_path(simple, ns, ng, weight="weight")])
    else:
        candidates = nx.shortest_simple_paths(simple, ns, ng, weight="weight")
    conn_s, conn_g = att.conn_s, att.conn_g
    paths: list[PlannedPath] = []
    seen: set[tuple[int, ...]] = set()
    examined = 0
    for route in candidates:
        if examined >= cap:
            return paths, False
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
    return paths, True


def _cell_of(p: tuple[float, float], field: ClearanceField) -> int:
    """Flat index of the cell holding `p` (the grid's 1e-9 edge tolerance, clamped to the grid)."""
    iy, ix = cell_indices(field.grid, p[0], p[1])
    return int(iy) * field.grid.nx + int(ix)


def _route_polyline(h: nx.MultiGraph, route: list[Any]) -> tuple[list[list[float]], float]:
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

