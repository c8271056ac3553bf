"""Writing and reading roadmap graphs: GraphML, node-link JSON and GeoJSON.

All three formats carry the same graph: node ids (ints), edge keys, every node, edge and graph
attribute of :mod:`swarmtopo.topomap._graph`, coordinates in metres in the map frame. Reading a
file back gives a graph equal to the one written (same nodes, keys and attributes).

- ``topomap.graphml``: :func:`networkx.write_graphml`; list-valued attributes (``polyline``,
  ``cells``, ``origin``, ``shape``, ``pruned_cells``) are JSON strings.
- ``topomap.json``: :func:`networkx.node_link_data` (``edges="edges"``), plain JSON.
- ``topomap.geojson``: a FeatureCollection (RFC 7946 layout) of ``Point`` features (nodes,
  ``properties.feature == "node"``), ``LineString`` features (edges, ``"edge"``) and, when the
  obstacles are given, ``Polygon`` features (``"obstacle"``, with their ``label``) in map
  coordinates (metres, not longitude/latitude); a ``crs`` member and the ``frame`` member say so
  (a local metric frame, ``"map"``). The graph attributes are the foreign member ``"swarmtopo"``.
  QGIS and web maps open it. It is a display and interchange format: edge polylines and obstacle
  outlines are simplified within half a cell (shapely ``simplify``) and every float is rounded to
  0.1 mm (:func:`round_floats`), so reading it back gives the graph up to those tolerances.
  GraphML and node-link JSON are exact.

Writing is fast on large graphs: the JSON files are encoded in one call without indentation or
key sorting, and GraphML is written from pre-encoded attribute strings.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any
from xml.etree.ElementTree import ParseError

import networkx as nx
import numpy as np
import shapely

from .._io import atomic_write
from ..errors import ParameterError
from ..grid import Grid

__all__ = [
    "FILE_NAMES",
    "graph_to_json",
    "graph_from_json",
    "graph_to_geojson",
    "graph_from_geojson",
    "write_graphml",
    "read_graphml",
    "write_graph_files",
    "read_graph",
    "round_floats",
    "simplify_polyline",
    "obstacle_polygons",
    "GEOJSON_FRAME",
]

FILE_NAMES = ("topomap.graphml", "topomap.json", "topomap.geojson")

_GRAPH_LISTS = ("origin", "shape", "pruned_cells")
_NODE_LISTS = ("cells",)
_EDGE_LISTS = ("polyline", "cells")
_EDGE_SCALARS = ("length", "min_clearance", "mean_clearance", "inv_clearance")
#: The frame of every coordinate in the JSON outputs (the domain's, ROS's ``map`` frame).
GEOJSON_FRAME = "map"
#: Decimal places of every float in the JSON outputs: 0.1 mm.
_DIGITS = 4


def round_floats(obj: Any, digits: int = _DIGITS) -> Any:
    """`obj` (nested dicts, lists and tuples of JSON values) with every float rounded to `digits` places.

    Examples
    --------
    >>> round_floats({"a": [0.123456, 2, [1e-7]], "b": "x"})
    {'a': [0.1235, 2, [0.0]], 'b': 'x'}
    """
    if isinstance(obj, float):
        return round(obj, digits)
    if isinstance(obj, dict):
        return {k: round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_floats(v, digits) for v in obj]
    return obj


def simplify_polyline(polyline: Any, tolerance: float) -> np.ndarray:
    """An (N, 2) polyline simplified within `tolerance` metres (shapely, Douglas-Peucker), ends kept.

    Examples
    --------
    >>> simplify_polyline([[0.0, 0.0], [1.0, 0.01], [2.0, 0.0]], 0.05).tolist()
    [[0.0, 0.0], [2.0, 0.0]]
    """
    pts = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 3 or tolerance <= 0:
        return pts
    if np.array_equal(pts[0], pts[-1]):  # a closed loop: keep a midpoint so that it stays a loop
        mid = len(pts) // 2
        return np.vstack([simplify_polyline(pts[: mid + 1], tolerance), simplify_polyline(pts[mid:], tolerance)[1:]])
    out: np.ndarray = shapely.get_coordinates(shapely.simplify(shapely.linestrings(pts), tolerance))
    return out


def obstacle_polygons(labels: np.ndarray, grid: Grid) -> list[tuple[int, Any]]:
    """The outline of every obstacle ``1..N`` of a label map as ``(label, shapely geometry)``, metres.

    Each obstacle is the union of its cells' squares (a Polygon, or a MultiPolygon when its cells
    touch only at corners; merged from one rectangle per run of cells along a row), simplified
    within half a cell.

    Examples
    --------
    >>> lab = np.array([[1, 1, 0], [1, 0, 0]])
    >>> [(k, shape.area) for k, shape in obstacle_polygons(lab, Grid(1.0, (0.0, 0.0), (2, 3)))]
    [(1, 3.0)]
    """
    lab = np.asarray(labels)
    padded = np.pad(lab, ((0, 0), (1, 1)))
    inner = padded[:, 1:-1]
    sy, sx = np.nonzero((inner > 0) & (inner != padded[:, :-2]))  # first cell of each run
    _, ex = np.nonzero((inner > 0) & (inner != padded[:, 2:]))  # last cell: same order, so paired
    if len(sy) == 0:
        return []
    h = grid.resolution
    x0, y0 = grid.origin
    values = lab[sy, sx]
    order = np.argsort(values, kind="stable")
    boxes = shapely.box(x0 + sx * h, y0 + sy * h, x0 + (ex + 1) * h, y0 + (sy + 1) * h)[order]
    values = values[order]
    cuts = np.flatnonzero(np.diff(values)) + 1
    starts = np.concatenate([[0], cuts])
    return [(int(values[i]), shapely.simplify(shapely.union_all(part), 0.5 * h, preserve_topology=True))
            for i, part in zip(starts, np.split(boxes, cuts))]


# --------------------------------------------------------------------------- node-link JSON


def graph_to_json(g: nx.MultiGraph) -> dict[str, Any]:
    """Node-link dictionary of `g` (JSON-serialisable)."""
    data: dict[str, Any] = nx.node_link_data(g, edges="edges")
    return data


def graph_from_json(data: dict[str, Any]) -> nx.MultiGraph:
    """Inverse of :func:`graph_to_json`."""
    if not isinstance(data, dict):
        raise ParameterError(f"topomap JSON: expected a node-link object, got {type(data).__name__}")
    try:
        g = nx.node_link_graph(data, directed=False, multigraph=True, edges="edges")
    except (KeyError, TypeError, AttributeError, nx.NetworkXError) as err:
        raise ParameterError(f"topomap JSON: not a node-link graph ({err})") from err
    return nx.MultiGraph(g)


# --------------------------------------------------------------------------- GraphML


def _encode(d: dict[str, Any], lists: tuple[str, ...]) -> dict[str, Any]:
    return {k: (json.dumps(v) if k in lists else v) for k, v in d.items()}


def _decode(d: dict[str, Any], lists: tuple[str, ...]) -> dict[str, Any]:
    return {k: (json.loads(v) if k in lists and isinstance(v, str) else v) for k, v in d.items()}


def write_graphml(g: nx.MultiGraph, path: str | Path) -> Path:
    """Write `g` as GraphML (atomically); list attributes become JSON strings."""
    h = nx.MultiGraph()
    h.graph.update(_encode(g.graph, _GRAPH_LISTS))
    for n, d in g.nodes(data=True):
        h.add_node(n, **_encode(d, _NODE_LISTS))
    for u, v, k, d in g.edges(keys=True, data=True):
        h.add_edge(u, v, key=k, **_encode(d, _EDGE_LISTS))
    buf = io.BytesIO()
    nx.write_graphml(h, buf, encoding="utf-8", prettyprint=True)

    def write(fh: IO[Any]) -> None:
        fh.write(buf.getvalue())

    return atomic_write(path, write, binary=True)


def read_graphml(path: str | Path) -> nx.MultiGraph:
    """Read a graph written by :func:`write_graphml`."""
    try:
        h = nx.read_graphml(path, node_type=int, edge_key_type=int, force_multigraph=True)
    except (ParseError, ValueError, KeyError, nx.NetworkXError) as err:
        raise ParameterError(f"{path}: not a swarmtopo GraphML roadmap ({err})") from err
    g = nx.MultiGraph()
    g.graph.update(_decode({k: v for k, v in h.graph.items() if k not in ("node_default", "edge_default")},
                           _GRAPH_LISTS))
    for n, d in h.nodes(data=True):
        g.add_node(n, **_decode(d, _NODE_LISTS))
    for u, v, k, d in h.edges(keys=True, data=True):
        d = _decode(d, _EDGE_LISTS)
        d.pop("id", None)
        g.add_edge(u, v, key=k, **d)
    return g


# --------------------------------------------------------------------------- GeoJSON


def graph_to_geojson(g: nx.MultiGraph, *, obstacles: list[tuple[int, Any]] | None = None,
                     tolerance: float | None = None) -> dict[str, Any]:
    """GeoJSON FeatureCollection of `g` (metres, frame ``"map"``), floats rounded to 0.1 mm.

    Parameters
    ----------
    g : networkx.MultiGraph
        A roadmap graph.
    obstacles : list of (int, shapely geometry), optional
        The obstacle outlines (:func:`obstacle_polygons`), written as ``Polygon`` (or
        ``MultiPolygon``) features with ``properties.feature == "obstacle"`` and their ``label``.
    tolerance : float, optional
        Edge polylines are simplified within this distance, metres (default half a cell of the
        graph's ``resolution``; 0 keeps every point).

    Returns
    -------
    dict
        Point features for the nodes, LineString features for the edges, then the obstacles;
        their floats rounded to 0.1 mm. The graph attributes (member ``"swarmtopo"``) are exact.
    """
    tol = 0.5 * float(g.graph.get("resolution", 0.0)) if tolerance is None else float(tolerance)
    features: list[dict[str, Any]] = []
    for n, d in g.nodes(data=True):
        props = {"feature": "node", "id": n, **{k: v for k, v in d.items() if k not in ("x", "y")}}
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [d["x"], d["y"]]},
                         "properties": props})
    for u, v, k, d in g.edges(keys=True, data=True):
        src = d["polyline_from"]
        dst = v if src == u else u
        props = {"feature": "edge", "source": src, "target": dst, "key": k,
                 **{a: b for a, b in d.items() if a not in ("polyline", "polyline_from")}}
        line = simplify_polyline(d["polyline"], tol).tolist()
        features.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": line},
                         "properties": props})
    for label, shape in obstacles or []:
        features.append({"type": "Feature", "geometry": shapely.geometry.mapping(shape),
                         "properties": {"feature": "obstacle", "label": label}})
    doc = {"type": "FeatureCollection", "name": "swarmtopo roadmap",
           "crs": {"type": "name", "properties": {
               "name": f"local metric frame '{GEOJSON_FRAME}': x, y in metres, not longitude/latitude"}},
           "frame": GEOJSON_FRAME, "features": round_floats(features)}
    return {**doc, "swarmtopo": dict(g.graph)}  # the grid (resolution, origin) exact: it is not a coordinate


def graph_from_geojson(data: dict[str, Any]) -> nx.MultiGraph:
    """Inverse of :func:`graph_to_geojson`."""
    if not isinstance(data, dict):
        raise ParameterError(f"topomap GeoJSON: expected a FeatureCollection object, got {type(data).__name__}")
    try:
        g = nx.MultiGraph()
        g.graph.update(data["swarmtopo"])
        feats = data["features"]
        for f in feats:
            p = f["properties"]
            if p["feature"] == "node":
                x, y = f["geometry"]["coordinates"]
                attrs = {k: v for k, v in p.items() if k not in ("feature", "id")}
                g.add_node(p["id"], x=x, y=y, **attrs)
        for f in feats:
            p = f["properties"]
            if p["feature"] == "edge":  # obstacle features are not part of the graph
                attrs = {k: v for k, v in p.items() if k not in ("feature", "source", "target", "key")}
                g.add_edge(p["source"], p["target"], key=p["key"], polyline=f["geometry"]["coordinates"],
                           polyline_from=p["source"], **attrs)
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise ParameterError(f"topomap GeoJSON: missing or malformed member ({err!r})") from err
    return _ordered(g)


def _ordered(g: nx.MultiGraph) -> nx.MultiGraph:
    """Same graph with nodes inserted in sorted order (node order is not part of the format)."""
    out = nx.MultiGraph()
    out.graph.update(g.graph)
    for n in sorted(g.nodes):
        out.add_node(n, **g.nodes[n])
    for u, v, k, d in g.edges(keys=True, data=True):
        out.add_edge(u, v, key=k, **d)
    return out


# --------------------------------------------------------------------------- files


def _dump(obj: Any) -> Callable[[IO[Any]], None]:
    # json.dumps encodes in C in one shot; json.dump streams through the pure-Python encoder (10x slower)
    text = json.dumps(obj, allow_nan=False, separators=(",", ":"))

    def write(fh: IO[Any]) -> None:
        fh.write(text)

    return write


def write_graph_files(g: nx.MultiGraph, out_dir: str | Path, *,
                      obstacles: list[tuple[int, Any]] | None = None) -> list[Path]:
    """Write ``topomap.graphml``, ``topomap.json`` and ``topomap.geojson`` into `out_dir`.

    `obstacles` (:func:`obstacle_polygons`) go into the GeoJSON as Polygon features. Each file is
    written atomically. Returns the three paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [
        write_graphml(g, out / FILE_NAMES[0]),
        atomic_write(out / FILE_NAMES[1], _dump(graph_to_json(g))),
        atomic_write(out / FILE_NAMES[2], _dump(graph_to_geojson(g, obstacles=obstacles))),
    ]


def read_graph(path: str | Path) -> nx.MultiGraph:
    """Read a roadmap graph from ``.graphml``, ``.json`` (node-link) or ``.geojson``.

    Raises
    ------
    ParameterError
        An unknown suffix or malformed content.
    OSError
        The file cannot be read.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".graphml":
        g = read_graphml(p)
    elif suffix not in (".json", ".geojson"):
        raise ParameterError(f"{p}: expected a .graphml, .json or .geojson roadmap file")
    else:
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ParameterError(f"{p}: not valid JSON ({err})") from err
        try:
            g = graph_from_geojson(data) if suffix == ".geojson" else graph_from_json(data)
        except ParameterError as err:
            raise ParameterError(f"{p}: {err}") from err
    _check_graph(g, p)
    return g


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_points(v: Any) -> bool:
    return (isinstance(v, list) and len(v) > 0
            and all(isinstance(q, list) and len(q) == 2 and all(_is_number(c) for c in q) for q in v))


def _check_graph(g: nx.MultiGraph, where: Path) -> None:
    """Raise ParameterError naming the element and field that a roadmap graph lacks or has malformed."""
    for n, d in g.nodes(data=True):
        _check_fields(d, where, f"node {n!r}", ("x", "y", "clearance"))
    for u, v, k, d in g.edges(keys=True, data=True):
        edge = f"edge ({u!r}, {v!r}, key {k!r})"
        if not _is_points(d.get("polyline")):
            raise ParameterError(f"{where}: {edge}: field 'polyline': expected a non-empty list of [x, y] "
                                 "in metres")
        if d.get("polyline_from") not in (u, v):
            raise ParameterError(f"{where}: {edge}: field 'polyline_from': expected one of its end nodes, "
                                 f"got {d.get('polyline_from')!r}")
        _check_fields(d, where, edge, _EDGE_SCALARS)


def _check_fields(d: dict[str, Any], where: Path, element: str, numbers: tuple[str, ...]) -> None:
    """The finite-number fields `numbers` and the list field ``cells`` of one node or edge."""
    for key in numbers:
        if not _is_number(d.get(key)):
            raise ParameterError(f"{where}: {element}: field {key!r}: expected a finite number, "
                                 f"got {d.get(key)!r}")
    if not isinstance(d.get("cells"), list):
        raise ParameterError(f"{where}: {element}: field 'cells': expected a list of [iy, ix], "
                             f"got {d.get('cells')!r}")
