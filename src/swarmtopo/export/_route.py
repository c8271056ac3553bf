"""The roadmap as a Nav2 route graph (``nav2_route``'s GeoJSON graph file).

The layout is the one ``nav2_route``'s ``GeoJsonGraphFileLoader`` reads (its sample graphs in
``nav2_route/graphs/*.geojson``):

- a ``FeatureCollection``; every node is a ``Point`` feature with ``properties.id`` (an unsigned
  integer) and ``properties.frame`` (the frame of its coordinates, ``"map"``);
- every edge is a ``LineString`` feature with ``properties.id``, ``startid`` and ``endid``
  (node ids). Route edges are *directed*, so each roadmap edge is written once in each
  direction;
- ids are unique across nodes and edges (nodes first, then edges);
- extra data goes into ``properties.metadata`` (here: the roadmap node or edge it comes from,
  the length and the clearances, metres).

With ``segment_length = L`` every roadmap edge longer than ``L`` is cut into the fewest pieces of
equal arc length at most ``L``, with an intermediate node at each cut, so that a tool that draws
straight lines between nodes follows the roadmap's geometry to within the polyline's bends. A
roadmap self-loop (the one node of a cycle around an obstacle) is always cut into at least three
pieces, so that no route edge starts and ends at the same node.
"""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np

from .._validate import check_number
from ..topomap import round_floats, simplify_polyline

__all__ = ["route_graph", "split_polyline"]


def split_polyline(polyline: np.ndarray, segment_length: float | None, *, min_pieces: int = 1) -> list[np.ndarray]:
    """Cut an (N, 2) polyline into pieces of equal arc length at most `segment_length` metres.

    Returns the pieces in order, each an (M, 2) array starting where the previous one ends (the
    cut points are interpolated on the polyline). ``None`` or a polyline no longer than
    `segment_length` gives ``[polyline]``, unless `min_pieces` asks for more (a polyline of zero
    length is never cut).

    Examples
    --------
    >>> [p.tolist() for p in split_polyline(np.array([[0.0, 0.0], [3.0, 0.0]]), 1.5)]
    [[[0.0, 0.0], [1.5, 0.0]], [[1.5, 0.0], [3.0, 0.0]]]
    """
    pts = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    seg = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
    total = float(seg.sum())
    n = 1 if segment_length is None else max(1, math.ceil(total / segment_length - 1e-9))
    n = max(n, min_pieces)
    if n == 1 or total == 0.0 or len(pts) < 2:
        return [pts]
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    cuts = total * np.arange(1, n) / n
    cut_pts = np.stack([np.interp(cuts, cum, pts[:, 0]), np.interp(cuts, cum, pts[:, 1])], axis=1)
    pieces: list[np.ndarray] = []
    start, prev = 0.0, pts[0]
    for k in range(n):
        end = total if k == n - 1 else float(cuts[k])
        inner = pts[(cum > start) & (cum < end)]
        last = pts[-1] if k == n - 1 else cut_pts[k]
        pieces.append(np.vstack([prev, inner, last]))
        start, prev = end, last
    return pieces


def _node_feature(node_id: int, x: float, y: float, frame: str, metadata: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "properties": {"id": node_id, "frame": frame, "metadata": metadata},
            "geometry": {"type": "Point", "coordinates": [x, y]}}


def _edge_feature(edge_id: int, start: int, end: int, coords: np.ndarray, metadata: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "properties": {"id": edge_id, "startid": start, "endid": end, "metadata": metadata},
            "geometry": {"type": "LineString", "coordinates": coords.tolist()}}


def route_graph(graph: nx.MultiGraph, *, segment_length: float | None = None, frame: str = "map",
                tolerance: float | None = None) -> dict[str, Any]:
    """The Nav2 route graph (GeoJSON, JSON-ready) of a roadmap graph.

    Parameters
    ----------
    graph : networkx.MultiGraph
        A swarmtopo roadmap (:mod:`swarmtopo.topomap`): nodes with ``x``, ``y``, ``clearance``;
        edges with ``polyline``, ``polyline_from``, ``length``, ``min_clearance``.
    segment_length : float, optional
        Metres; cut longer edges into pieces with intermediate nodes (see the module docstring).
    frame : str, optional
        The ``frame`` of every node (default ``"map"``).
    tolerance : float, optional
        Polylines are simplified within this distance, metres (default half a cell of the graph's
        ``resolution``).

    Returns
    -------
    dict
        ``{"type": "FeatureCollection", "name", "crs", "features"}``, floats rounded to 0.1 mm.
    """
    if segment_length is not None:
        segment_length = check_number(segment_length, "segment_length", low=0.0, low_open=True)
    tol = 0.5 * float(graph.graph.get("resolution", 0.0)) if tolerance is None else float(tolerance)
    features: list[dict[str, Any]] = []
    ids: dict[Any, int] = {}
    for n, d in sorted(graph.nodes(data=True), key=lambda item: item[0]):
        ids[n] = len(ids)
        features.append(_node_feature(ids[n], float(d["x"]), float(d["y"]), frame,
                                      {"roadmap_node": n, "clearance": float(d["clearance"])}))
    next_id = len(ids)
    edges: list[tuple[int, int, np.ndarray, dict[str, Any]]] = []
    for u, v, k, d in sorted(graph.edges(keys=True, data=True), key=lambda e: (min(e[0], e[1]), max(e[0], e[1]), e[2])):
        src = d["polyline_from"]
        dst = v if src == u else u
        meta = {"roadmap_edge": [src, dst, k], "min_clearance": float(d["min_clearance"])}
        # a self-loop (the one node of a cycle) becomes a triangle of pieces at least: no edge starts where it ends
        pieces = split_polyline(simplify_polyline(np.asarray(d["polyline"], dtype=np.float64), tol), segment_length,
                                min_pieces=3 if src == dst else 1)
        chain = [ids[src]]
        for piece in pieces[:-1]:
            x, y = piece[-1]
            features.append(_node_feature(next_id, float(x), float(y), frame, {"roadmap_edge": [src, dst, k]}))
            chain.append(next_id)
            next_id += 1
        chain.append(ids[dst])
        for a, b, piece in zip(chain[:-1], chain[1:], pieces):
            length = float(np.hypot(*np.diff(piece, axis=0).T).sum())
            edges.append((a, b, piece, {**meta, "length": length}))
    for a, b, piece, meta in edges:
        features.append(_edge_feature(next_id, a, b, piece, meta))
        features.append(_edge_feature(next_id + 1, b, a, piece[::-1], meta))
        next_id += 2
    doc = {"type": "FeatureCollection", "name": "swarmtopo route graph",
           "crs": {"type": "name", "properties": {"name": f"local metric frame '{frame}' (metres, not EPSG)"}},
           "features": features}
    out: dict[str, Any] = round_floats(doc)
    return out
