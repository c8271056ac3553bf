"""Exports: map_server maps, the Nav2 costmap, the nav2_route graph and GeoJSON, read back independently.

The readers here are written from the formats' documentation, not from swarmtopo's code:
map_server's ``map_io`` (row 0 the top, occupancy ``(255 - v) / 255``, thresholds), Nav2's
inflation cost (``InflationLayer::computeCost``) and nav2_route's GeoJSON graph loader (nodes
``Point`` with ``id``, edges ``LineString``/``MultiLineString`` with ``id``, ``startid``, ``endid``).
"""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest
import yaml
from PIL import Image

from swarmtopo.cli import main
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import ParameterError
from swarmtopo.export import export_folder, nav2_costmap, route_graph, split_polyline
from swarmtopo.outputs import load_maps, load_summary, write_maps
from swarmtopo.pipeline import build_from_occupancy, write_outputs
from swarmtopo.topomap import TopoMap


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """An output folder (square-4, exact occupancy at 2 cm) with an unknown patch in its state map."""
    out = tmp_path_factory.mktemp("build")
    d = load_domain("square-4")
    write_outputs(build_from_occupancy(rasterize(d, 0.02), domain=d), out, figures=False)
    maps = load_maps(out)
    state = maps["state"].copy()
    state[5:9, 60:70] = 2  # an unknown region away from the obstacles
    maps["state"] = state
    write_maps(out, maps)
    return out


def _read_map_server(yaml_path):
    """map_server's loader: (occupancy classes with row 0 the lowest y, metadata). -1 unknown, 0 free, 100 occupied."""
    meta = yaml.safe_load(yaml_path.read_text())
    img = np.asarray(Image.open(yaml_path.parent / meta["image"]).convert("L"), dtype=np.float64)
    occ = (255.0 - img) / 255.0 if meta["negate"] == 0 else img / 255.0
    cls = np.full(img.shape, -1)
    cls[occ > meta["occupied_thresh"]] = 100
    cls[occ < meta["free_thresh"]] = 0
    return cls[::-1], occ[::-1], meta


def test_trinary_map_has_the_state_and_the_grid(folder, tmp_path):
    paths = export_folder(folder, "map_server", tmp_path)
    assert sorted(p.name for p in paths) == ["map.pgm", "map.yaml", "p_free.pgm", "p_free.yaml"]
    summary = load_summary(folder)
    state = load_maps(folder)["state"]
    cls, _, meta = _read_map_server(tmp_path / "map.yaml")
    assert meta["mode"] == "trinary" and cls.shape == tuple(summary["grid"]["shape"])
    assert meta["resolution"] == summary["grid"]["resolution"]
    assert meta["origin"][:2] == summary["grid"]["origin"] and meta["origin"][2] == 0
    expected = np.select([state == 0, state == 1, state == 2], [0, 100, -1])
    np.testing.assert_array_equal(cls, expected)
    assert (cls == -1).sum() == 40


def test_scale_map_keeps_p_free(folder, tmp_path):
    export_folder(folder, "map_server", tmp_path)
    p_free = load_maps(folder)["p_free"]
    _, occ, meta = _read_map_server(tmp_path / "p_free.yaml")
    assert meta["mode"] == "scale"
    np.testing.assert_allclose(1.0 - occ, p_free, atol=1 / 510 + 1e-12)


def test_exports_read_back_through_swarmtopo_and_build_occupancy(folder, tmp_path):
    export_folder(folder, "map_server", tmp_path)
    summary = load_summary(folder)
    state = load_maps(folder)["state"]
    occ = rasterize(load_domain(tmp_path / "map.yaml"))
    # the domain of a map_server map is the bounding box of its free pixels: here the whole grid
    assert occ.grid.shape == tuple(summary["grid"]["shape"])
    assert occ.grid.resolution == summary["grid"]["resolution"]
    assert occ.grid.origin == pytest.approx(tuple(summary["grid"]["origin"]), abs=1e-12)
    np.testing.assert_array_equal(occ.occupied, state != 0)  # unknown pixels are not free
    scale = rasterize(load_domain(tmp_path / "p_free.yaml"))
    np.testing.assert_array_equal(scale.occupied, load_maps(folder)["p_free"] <= 0.75)
    out2 = tmp_path / "rebuilt"
    assert main(["build", "--occupancy", str(tmp_path / "map.yaml"), "-o", str(out2), "--no-figures"]) == 0
    s2 = load_summary(out2)
    assert s2["grid"]["shape"] == summary["grid"]["shape"]
    # the same obstacles, plus the unknown patch unless the occupancy build cleans it away as a speck
    rebuilt = load_maps(out2)["obstacles"] > 0
    assert not (rebuilt & (state == 0)).any()
    assert (rebuilt | ~(load_maps(folder)["obstacles"] > 0)).all()


def _reference_cost(state, h, r, R, k):
    """Nav2's computeCost from the distance to the nearest obstacle centre (brute force)."""
    obs = np.argwhere(state == 1)
    out = np.zeros(state.shape, dtype=int)
    for iy, ix in np.ndindex(state.shape):
        if state[iy, ix] == 2:
            out[iy, ix] = 255
            continue
        d = h * np.sqrt(((obs - (iy, ix)) ** 2).sum(axis=1)).min() if len(obs) else math.inf
        if d == 0:
            out[iy, ix] = 254
        elif d <= r:
            out[iy, ix] = 253
        elif d <= R:
            out[iy, ix] = int((253 - 1) * math.exp(-k * (d - r)))
    return out


def test_costmap_matches_nav2s_formula(folder, tmp_path):
    rng = np.random.default_rng(3)
    state = (rng.random((17, 23)) < 0.05).astype(np.int8)
    state[0, :4] = 2
    got = nav2_costmap(state, 0.05, robot_radius=0.1, inflation_radius=0.4, cost_scaling_factor=6.0)
    np.testing.assert_array_equal(got, _reference_cost(state, 0.05, 0.1, 0.4, 6.0))
    export_folder(folder, "costmap", tmp_path, robot_radius=0.05, inflation_radius=0.2)
    img = np.asarray(Image.open(tmp_path / "costmap.pgm"))[::-1]
    meta = yaml.safe_load((tmp_path / "costmap.yaml").read_text())
    assert meta["image"] == "costmap.pgm" and meta["resolution"] == 0.02
    st = load_maps(folder)["state"]
    np.testing.assert_array_equal(img, nav2_costmap(st, 0.02, robot_radius=0.05, inflation_radius=0.2))
    assert set(np.unique(img[st == 1])) == {254} and set(np.unique(img[st == 2])) == {255}
    with pytest.raises(ParameterError, match="inflation_radius"):
        export_folder(folder, "costmap", tmp_path, robot_radius=0.3, inflation_radius=0.2)


def _route_to_graph(doc):
    """nav2_route's loader, then the route graph with the intermediate nodes contracted (networkx)."""
    nodes = [f for f in doc["features"] if f["geometry"]["type"] == "Point"]
    edges = [f for f in doc["features"] if f["geometry"]["type"] in ("LineString", "MultiLineString")]
    ids = [f["properties"]["id"] for f in nodes + edges]
    assert len(ids) == len(set(ids)) and all(isinstance(i, int) and i >= 0 for i in ids)
    g = nx.MultiDiGraph()
    for f in nodes:
        assert f["properties"]["frame"] == "map"
        g.add_node(f["properties"]["id"], xy=tuple(f["geometry"]["coordinates"]),
                   roadmap=f["properties"]["metadata"].get("roadmap_node"))
    for f in edges:
        p = f["properties"]
        coords = f["geometry"]["coordinates"]
        assert coords[0] == list(g.nodes[p["startid"]]["xy"]) and coords[-1] == list(g.nodes[p["endid"]]["xy"])
        g.add_edge(p["startid"], p["endid"], id=p["id"], length=p["metadata"]["length"], coords=coords)
    return g


def _contract(g):
    """Undirected roadmap: one edge per pair of opposite route edges, degree-2 intermediate nodes removed."""
    u = nx.MultiGraph()
    for _, d in g.nodes(data=True):
        if d["roadmap"] is not None:
            u.add_node(d["roadmap"])
    seen = set()
    for a, b, d in g.edges(data=True):
        if g.nodes[a]["roadmap"] is None or d["id"] in seen:
            continue
        # walk from a roadmap node through intermediate nodes to the next roadmap node
        length, prev, cur, data = 0.0, a, b, d
        seen.add(d["id"])
        length += data["length"]
        while g.nodes[cur]["roadmap"] is None:
            nxt = [(v, dd) for _, v, dd in g.out_edges(cur, data=True) if v != prev]
            assert len(nxt) == 1
            prev, (cur, data) = cur, nxt[0]
            seen.add(data["id"])
            length += data["length"]
        u.add_edge(g.nodes[a]["roadmap"], g.nodes[cur]["roadmap"], length=length)
    return u


@pytest.mark.parametrize("segment_length", [None, 0.15])
def test_route_graph_is_the_roadmap(folder, tmp_path, segment_length):
    args = ["export", str(folder), "--format", "nav2-route", "-o", str(tmp_path)]
    if segment_length:
        args += ["--segment-length", str(segment_length)]
    assert main(args) == 0
    doc = json.loads((tmp_path / "route_graph.geojson").read_text())
    g = _route_to_graph(doc)
    roadmap = TopoMap.load(folder).graph
    pairs = {(a, b) for a, b in g.edges()}
    assert all((b, a) in pairs for a, b in pairs)  # every route edge has its opposite
    if segment_length:
        assert max(d["length"] for *_, d in g.edges(data=True)) <= segment_length + 1e-3
        assert g.number_of_nodes() > roadmap.number_of_nodes()
    u = _contract(g)  # each roadmap edge is walked once from each end
    got = sorted(sorted((a, b)) for a, b in u.edges())
    want = sorted(sorted((a, b)) for a, b in roadmap.edges() for _ in range(2))
    assert got == want
    assert nx.is_isomorphic(nx.MultiGraph(u), nx.MultiGraph([e for e in roadmap.edges() for _ in range(2)]))
    total = sum(d["length"] for *_, d in roadmap.edges(data=True))
    route_total = sum(d["length"] for *_, d in g.edges(data=True)) / 2
    assert 0.9 * total <= route_total <= total + 1e-3  # polylines simplified within half a cell


def test_split_polyline_pieces_are_equal_and_cover_the_line():
    line = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    pieces = split_polyline(line, 0.7)
    lengths = [np.hypot(*np.diff(p, axis=0).T).sum() for p in pieces]
    assert len(pieces) == 5 and np.allclose(lengths, 0.6)
    assert np.array_equal(pieces[0][0], line[0]) and np.array_equal(pieces[-1][-1], line[-1])
    assert all(np.array_equal(a[-1], b[0]) for a, b in zip(pieces[:-1], pieces[1:]))
    assert len(split_polyline(line, None)) == 1 and len(split_polyline(line, 5.0)) == 1
    assert len(split_polyline(line, None, min_pieces=3)) == 3
    assert len(split_polyline(np.zeros((3, 2)), 0.1, min_pieces=3)) == 1  # nothing to cut


def test_route_graph_has_no_self_loops():
    g = nx.MultiGraph(resolution=0.1)
    g.add_node(0, x=0.0, y=0.0, clearance=0.1, cells=[])
    loop = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]
    g.add_edge(0, 0, polyline=loop, polyline_from=0, length=4.0, min_clearance=0.1)
    doc = route_graph(g)
    edges = [f["properties"] for f in doc["features"] if f["geometry"]["type"] == "LineString"]
    assert len(edges) == 6 and all(e["startid"] != e["endid"] for e in edges)


def test_route_graph_refuses_a_bad_segment_length(folder):
    with pytest.raises(ParameterError, match="segment_length"):
        route_graph(TopoMap.load(folder).graph, segment_length=0.0)


def test_geojson_export_has_obstacle_polygons_and_a_frame(folder, tmp_path):
    export_folder(folder, "geojson", tmp_path)
    doc = json.loads((tmp_path / "topomap.geojson").read_text())
    assert doc["frame"] == "map" and "metres" in doc["crs"]["properties"]["name"]
    polys = [f for f in doc["features"] if f["properties"]["feature"] == "obstacle"]
    labels = load_maps(folder)["obstacles"]
    assert sorted(f["properties"]["label"] for f in polys) == [1, 2, 3, 4]
    import shapely.geometry

    for f in polys:
        shape = shapely.geometry.shape(f["geometry"])
        cells = (labels == f["properties"]["label"]).sum() * 0.02**2
        assert shape.is_valid and abs(shape.area - cells) <= 0.1 * cells
    # every float is rounded to 0.1 mm
    text = (tmp_path / "topomap.geojson").read_text()
    for token in text.replace("[", ",").replace("]", ",").replace(":", ",").replace("}", ",").split(","):
        if "." in token and token.strip().replace(".", "").replace("-", "").isdigit():
            assert len(token.strip().split(".")[1]) <= 4


def test_export_of_a_folder_that_is_not_a_build_is_one_line_exit_2(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--format", "map_server"]) == 2
    assert "summary.json" in capsys.readouterr().err
