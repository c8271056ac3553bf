"""Pruning of spurs (dead-end edges) from a roadmap graph.

A *spur* is an edge with one end node of degree 1 (the tip) and the other of degree >= 2. Removing
a spur and its tip removes one node and one edge, so the cycle rank ``E - V + C`` and the number of
components never change; the other end node, when it is left with two edge ends and no self-loop,
is dissolved into one edge, so the graph keeps its normal form (junctions, endpoints, cycle
nodes). An edge whose two ends are both tips (a component that is a single path) is never
removed, so no component disappears.

*Corner spurs* are the spurs whose tip touches the walls: the four wall labels of the AGVD stage
create one at each corner of the domain (and wherever a wall label changes along a wall-attached
obstacle), running diagonally into the corner; their tips have clearance ``h/2``. They carry no
homotopy information and are removed by default.
"""

from __future__ import annotations

import networkx as nx

from ..errors import ParameterError
from ._edit import dissolvable, dissolve, relabel, set_kinds

__all__ = ["prune", "restrict_clearance", "spurs"]


def spurs(g: nx.MultiGraph) -> list[tuple[int, int, int]]:
    """Removable spurs of `g` as ``(tip, base, key)`` tuples (see the module docstring)."""
    out = []
    for tip in g.nodes:
        if g.degree(tip) != 1:
            continue
        (_, other, key), = g.edges(tip, keys=True)
        if other != tip and g.degree(other) >= 2:
            out.append((tip, other, key))
    return out


def prune(g: nx.MultiGraph, *, min_length: float = 0.0, corner_spurs: bool = True,
          corner_clearance: float | None = None) -> nx.MultiGraph:
    """Remove short spurs and corner spurs, keeping the cycle rank and the connectivity.

    Spurs are removed one at a time, shortest first, until none qualifies; after each removal
    the node at its base is dissolved if it is left with two edge ends, so a qualifying spur may
    be a merge of earlier edges.

    Parameters
    ----------
    g : networkx.MultiGraph
        A roadmap graph from :func:`~swarmtopo.topomap.build_graph` (not modified).
    min_length : float, optional
        Remove spurs shorter than this many metres (default 0: none by length).
    corner_spurs : bool, optional
        Remove spurs whose tip has clearance at most `corner_clearance` (default True).
    corner_clearance : float, optional
        Metres; default ``1.5 * resolution`` (the tips of the corner spurs have ``h/2``).

    Returns
    -------
    networkx.MultiGraph
        A new graph, nodes renumbered ``0..V-1``. The cells of the removed tips and edges are
        appended to the graph attribute ``pruned_cells``, so the nodes, the edges and
        ``pruned_cells`` together still list every AGVD cell exactly once.

    Raises
    ------
    ParameterError
        A negative or non-finite `min_length` or `corner_clearance`.
    """
    if not (min_length >= 0 and min_length < float("inf")):
        raise ParameterError(f"min_length: expected a non-negative number of metres, got {min_length!r}")
    h = float(g.graph.get("resolution", 0.0))
    cc = 1.5 * h if corner_clearance is None else float(corner_clearance)
    if not (cc >= 0 and cc < float("inf")):
        raise ParameterError(f"corner_clearance: expected a non-negative number of metres, got {corner_clearance!r}")
    out = g.copy()
    out.graph = dict(g.graph)
    pruned = [list(c) for c in g.graph.get("pruned_cells", [])]

    def qualifies(tip: int, other: int, key: int) -> bool:
        d = out.edges[tip, other, key]
        if d["length"] < min_length:
            return True
        return corner_spurs and out.nodes[tip]["clearance"] <= cc

    while True:
        cands = [(out.edges[t, o, k]["length"], t, o, k) for t, o, k in spurs(out) if qualifies(t, o, k)]
        if not cands:
            break
        _, tip, other, key = min(cands)
        pruned += [list(c) for c in out.edges[tip, other, key]["cells"]]
        pruned += [list(c) for c in out.nodes[tip]["cells"]]
        out.remove_node(tip)
        if dissolvable(out, other):
            dissolve(out, other)
    out.graph["pruned_cells"] = pruned
    set_kinds(out)
    return relabel(out)


def restrict_clearance(g: nx.MultiGraph, robot_radius: float) -> nx.MultiGraph:
    """Keep only the edges a robot of `robot_radius` metres fits along.

    Every edge whose ``min_clearance`` is below the radius is removed (its cells go to
    ``pruned_cells``), a node left without edges (that had some) goes with it, and a node left
    with two edge ends is dissolved, so the graph keeps its normal form. The graph attribute
    ``robot_radius`` records the radius.

    Parameters
    ----------
    g : networkx.MultiGraph
        A roadmap graph (not modified).
    robot_radius : float
        Metres, >= 0 (0 keeps every edge).

    Returns
    -------
    networkx.MultiGraph
        A new graph, nodes renumbered ``0..V-1``.

    Raises
    ------
    ParameterError
        A negative or non-finite radius.
    """
    r = float(robot_radius)
    if not (r >= 0 and r < float("inf")):
        raise ParameterError(f"robot_radius: expected a non-negative number of metres, got {robot_radius!r}")
    out = g.copy()
    out.graph = dict(g.graph)
    out.graph["robot_radius"] = r
    pruned = [list(c) for c in g.graph.get("pruned_cells", [])]
    narrow = [(u, v, k) for u, v, k, d in out.edges(keys=True, data=True) if d["min_clearance"] < r]
    ends = {n for u, v, _ in narrow for n in (u, v)}
    for u, v, k in narrow:
        pruned += [list(c) for c in out.edges[u, v, k]["cells"]]
        out.remove_edge(u, v, k)
    for n in sorted(ends):
        if n not in out:
            continue
        if out.degree(n) == 0:
            pruned += [list(c) for c in out.nodes[n]["cells"]]
            out.remove_node(n)
        elif dissolvable(out, n):
            dissolve(out, n)
    out.graph["pruned_cells"] = pruned
    set_kinds(out)
    return relabel(out)
