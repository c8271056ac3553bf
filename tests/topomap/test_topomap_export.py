"""GraphML, node-link JSON and GeoJSON round trips, the build outputs and TopoMap.load."""

from __future__ import annotations

import json

import networkx as nx
import numpy as np
import pytest

from swarmtopo import TopoMap
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import ParameterError
from swarmtopo.pipeline import build_from_occupancy, write_outputs
from swarmtopo.topomap import (
    build_graph,
    graph_from_geojson,
    graph_from_json,
    graph_to_geojson,
    graph_to_json,
    prune,
    read_graph,
    write_graph_files,
)


@pytest.fixture(scope="module")
def result():
    d = load_domain("square-4")
    return build_from_occupancy(rasterize(d, 0.02), domain=d)


@pytest.fixture(scope="module")
def graphs(result):
    g = build_graph(result.agvd.mask, result.segmentation.labels, result.grid)
    return {"raw": g, "pruned": prune(g)}


def _assert_same(a: nx.MultiGraph, b: nx.MultiGraph) -> None:
    assert isinstance(b, nx.MultiGraph) and not b.is_directed()
    assert a.graph == b.graph
    assert dict(a.nodes(data=True)) == dict(b.nodes(data=True))
    ea = {(min(u, v), max(u, v), k): d for u, v, k, d in a.edges(keys=True, data=True)}
    eb = {(min(u, v), max(u, v), k): d for u, v, k, d in b.edges(keys=True, data=True)}
    assert ea == eb
    assert nx.is_isomorphic(a, b, node_match=lambda x, y: x == y,
                            edge_match=lambda x, y: sorted(map(json.dumps, x.values())) ==
                            sorted(map(json.dumps, y.values())))


def _dist_to_line(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point to a polyline (independent of shapely: projection on each segment)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    L2 = np.maximum((ab**2).sum(axis=1), 1e-300)
    t = np.clip(((points[:, None, :] - a[None]) * ab[None]).sum(axis=2) / L2[None], 0.0, 1.0)
    proj = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - proj) ** 2).sum(axis=2)).min(axis=1)


def _assert_close(a: nx.MultiGraph, b: nx.MultiGraph, tol: float) -> None:
    """`b` is `a` read back from GeoJSON: floats to 0.1 mm, polylines simplified within `tol`."""
    assert set(a.nodes) == set(b.nodes)
    for n, d in a.nodes(data=True):
        for k, v in d.items():
            assert b.nodes[n][k] == (pytest.approx(v, abs=5.1e-5) if isinstance(v, float) else v)
    ea = {(min(u, v), max(u, v), k): d for u, v, k, d in a.edges(keys=True, data=True)}
    eb = {(min(u, v), max(u, v), k): d for u, v, k, d in b.edges(keys=True, data=True)}
    assert ea.keys() == eb.keys()
    for e, d in ea.items():
        got = eb[e]
        for k, v in d.items():
            if k == "polyline":
                orig, line = np.asarray(v), np.asarray(got[k])
                assert len(line) <= len(orig)
                np.testing.assert_allclose(line[[0, -1]], orig[[0, -1]], atol=5.1e-5)
                if len(line) > 1:
                    assert _dist_to_line(orig, line).max() <= tol + 1e-4
            else:
                assert got[k] == (pytest.approx(v, abs=5.1e-5) if isinstance(v, float) else v)


@pytest.mark.parametrize("which", ["raw", "pruned"])
def test_files_round_trip(graphs, which, tmp_path):
    g = graphs[which]
    paths = write_graph_files(g, tmp_path)
    assert [p.name for p in paths] == ["topomap.graphml", "topomap.json", "topomap.geojson"]
    for p in paths[:2]:  # GraphML and node-link JSON are exact
        _assert_same(g, read_graph(p))
    _assert_close(g, read_graph(paths[2]), 0.5 * g.graph["resolution"])


def test_in_memory_round_trip_and_multigraph_features(graphs):
    g = graphs["pruned"]
    _assert_same(g, graph_from_json(json.loads(json.dumps(graph_to_json(g)))))
    _assert_close(g, graph_from_geojson(json.loads(json.dumps(graph_to_geojson(g)))), 0.5 * g.graph["resolution"])
    # a multigraph with a self-loop and parallel edges survives as well
    h = g.copy()
    u = next(iter(h.nodes))
    d = dict(next(iter(h.edges(data=True)))[2])
    d["polyline_from"] = u
    xy = [h.nodes[u]["x"], h.nodes[u]["y"]]
    d["polyline"] = [xy, [xy[0] + 0.02, xy[1]], xy]
    h.add_edge(u, u, **d)
    h.add_edge(u, u, **d)
    _assert_same(h, graph_from_json(json.loads(json.dumps(graph_to_json(h)))))
    _assert_close(h, graph_from_geojson(json.loads(json.dumps(graph_to_geojson(h, tolerance=0.0)))), 0.0)


def test_geojson_layout(graphs, tmp_path):
    g = graphs["pruned"]
    write_graph_files(g, tmp_path)
    doc = json.loads((tmp_path / "topomap.geojson").read_text())
    assert doc["type"] == "FeatureCollection"
    kinds = [f["geometry"]["type"] for f in doc["features"]]
    assert kinds.count("Point") == g.number_of_nodes()
    assert kinds.count("LineString") == g.number_of_edges()
    for f in doc["features"]:
        coords = np.asarray(f["geometry"]["coordinates"], dtype=float).reshape(-1, 2)
        assert np.all((coords >= 0) & (coords <= 2.0))  # map coordinates, metres
    nl = json.loads((tmp_path / "topomap.json").read_text())
    assert nl["multigraph"] is True and len(nl["edges"]) == g.number_of_edges()


def test_write_outputs_writes_the_graph_and_load_reads_it(result, tmp_path):
    write_outputs(result, tmp_path, figures=False)
    for name in ("topomap.graphml", "topomap.json", "topomap.geojson", "maps.npz", "summary.json"):
        assert (tmp_path / name).is_file()
    tm = TopoMap.load(tmp_path)
    _assert_same(tm.graph, TopoMap.from_result(result).graph)
    assert tm.p_free.shape == tm.obstacles.shape == result.grid.shape
    assert tm.n_obstacles == 4
    # without the graph files the roadmap is rebuilt from maps.npz
    for name in ("topomap.graphml", "topomap.json", "topomap.geojson"):
        (tmp_path / name).unlink()
    _assert_same(TopoMap.load(tmp_path).graph, tm.graph)


def test_load_errors(tmp_path):
    with pytest.raises(ParameterError, match="summary.json: no such file"):
        TopoMap.load(tmp_path)
    (tmp_path / "x.txt").write_text("{}")
    with pytest.raises(ParameterError):
        read_graph(tmp_path / "x.txt")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ParameterError):
        read_graph(tmp_path / "bad.json")
    (tmp_path / "bad.geojson").write_text('{"type": "FeatureCollection"}')
    with pytest.raises(ParameterError):
        read_graph(tmp_path / "bad.geojson")


@pytest.mark.parametrize("content, needle", [
    ("[1, 2]", "expected a node-link object, got list"),
    ('{"nodes": [{"id": 0, "y": 0.5, "clearance": 0.1, "cells": []}], "edges": []}', "node 0: field 'x'"),
])
def test_malformed_node_link_json_names_the_file_and_field(tmp_path, content, needle):
    (tmp_path / "topomap.json").write_text(content)
    with pytest.raises(ParameterError, match="topomap.json") as info:
        read_graph(tmp_path / "topomap.json")
    assert needle in str(info.value)


def test_a_saved_graph_missing_an_edge_field_is_a_parameter_error(result, tmp_path):
    from swarmtopo.cli import main

    write_outputs(result, tmp_path, figures=False)
    data = json.loads((tmp_path / "topomap.json").read_text())
    del data["edges"][0]["min_clearance"]
    (tmp_path / "topomap.json").write_text(json.dumps(data))
    with pytest.raises(ParameterError, match=r"topomap.json: edge .*field 'min_clearance'"):
        TopoMap.load(tmp_path)
    assert main(["plan", str(tmp_path), "--start", "0.1", "0.1", "--goal", "1.9", "1.9"]) == 2
    (tmp_path / "topomap.graphml").write_text("<graphml><not closed")
    with pytest.raises(ParameterError, match="topomap.graphml"):
        read_graph(tmp_path / "topomap.graphml")
