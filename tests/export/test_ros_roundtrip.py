"""End to end: a ROS 2 bag in the robots' own odometry frames -> build -> map_server, nav2-route, costmap.

The bag is written with rosbags: every robot logs ``nav_msgs/msg/Odometry`` in its own frame
``robot{r}/odom``, placed in the map frame by an initial-poses CSV (or the bag's ``/tf_static``).
Each export is read back with independent code: PIL and yaml for the maps (map_server's
loading rules), json and networkx for the route graph. The round trip gives the same grid as
``maps.npz`` and the same graph as the roadmap.
"""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest
import yaml
from _ros_bags import odometry_bag  # beside this file (pytest puts tests/export on sys.path)
from PIL import Image

from swarmtopo.cli import main
from swarmtopo.outputs import load_maps, load_summary
from swarmtopo.swarm import SimulationParams, simulate
from swarmtopo.topomap import read_graph

DOMAIN = "square-1"


@pytest.fixture(scope="module")
def sim_log():
    return simulate(DOMAIN, SimulationParams(n_robots=40, duration=160.0), rng=5)


@pytest.fixture(scope="module")
def poses(sim_log):
    rng = np.random.default_rng(1)
    return {int(r): (float(rng.uniform(0, 2)), float(rng.uniform(0, 2)), float(rng.uniform(-math.pi, math.pi)))
            for r in np.unique(sim_log.robot)}


@pytest.fixture(scope="module")
def reference(sim_log, tmp_path_factory):
    """The build from the log in the map frame (NPZ)."""
    from swarmtopo.logs import write_log

    out = tmp_path_factory.mktemp("ref")
    path = write_log(sim_log, out / "log.npz")
    assert main(["build", str(path), "--domain", DOMAIN, "-o", str(out / "map"), "--no-figures",
                 "--resolution", "0.04", "--bootstrap", "10"]) == 0
    return out / "map"


def _build_from_bag(tmp, sim_log, poses, how):
    bag = odometry_bag(tmp / "bag", sim_log, poses, tf_static=how == "tf_static")
    args = ["build", str(bag), "--domain", DOMAIN, "-o", str(tmp / "map"), "--no-figures", "--resolution", "0.04",
            "--bootstrap", "10"]
    if how == "initial poses":
        csv = tmp / "poses.csv"
        csv.write_text("robot,x,y,theta\n" + "".join(f"/robot{r},{x!r},{y!r},{t!r}\n" for r, (x, y, t) in poses.items()))
        args += ["--initial-poses", str(csv)]
    assert main(args) == 0
    return tmp / "map"


def _map_server_grid(yaml_path):
    """Occupancy classes by map_server's rules: row 0 the lowest y; -1 unknown, 0 free, 100 occupied."""
    meta = yaml.safe_load(yaml_path.read_text())
    v = np.asarray(Image.open(yaml_path.parent / meta["image"]), dtype=np.float64)
    p = (255.0 - v) / 255.0
    cls = np.where(p > meta["occupied_thresh"], 100, np.where(p < meta["free_thresh"], 0, -1))
    return cls[::-1], v[::-1], meta


def _route_roadmap(path):
    """The route graph as an undirected networkx multigraph of the roadmap nodes (intermediate nodes contracted)."""
    doc = json.loads(path.read_text())
    g = nx.MultiDiGraph()
    for f in doc["features"]:
        p = f["properties"]
        if f["geometry"]["type"] == "Point":
            g.add_node(p["id"], roadmap=p["metadata"].get("roadmap_node"), xy=f["geometry"]["coordinates"])
    for f in doc["features"]:
        p = f["properties"]
        if f["geometry"]["type"] == "LineString":
            g.add_edge(p["startid"], p["endid"])
    h = nx.MultiGraph()
    h.add_nodes_from(g.nodes)
    for a, b in {tuple(sorted(e)) for e in g.edges()}:
        count = g.number_of_edges(a, b)  # each undirected edge is written in both directions
        assert count == g.number_of_edges(b, a)
        h.add_edges_from([(a, b)] * (count if a != b else count // 2))
    for n in [n for n, d in g.nodes(data=True) if d["roadmap"] is None]:
        (_, a), (_, b) = list(h.edges(n))  # an intermediate node joins exactly two pieces
        h.remove_node(n)
        h.add_edge(a, b)
    return nx.relabel_nodes(h, {n: g.nodes[n]["roadmap"] for n in h.nodes}), g


def _edge_multiset(g):
    return sorted(tuple(sorted((u, v))) for u, v in g.edges())


@pytest.mark.parametrize("how", ["initial poses", "tf_static"])
def test_bag_in_odometry_frames_builds_the_same_map_and_exports_round_trip(tmp_path, sim_log, poses, reference, how):
    out = _build_from_bag(tmp_path, sim_log, poses, how)
    ref_maps, maps = load_maps(reference), load_maps(out)
    summary = load_summary(out)
    assert summary["n_obstacles"] == load_summary(reference)["n_obstacles"]
    np.testing.assert_allclose(maps["p_free"], ref_maps["p_free"], atol=1e-9)
    # the bag's topics /robot0../robot39 get the log's ids (natural order), so the bootstrap draws the
    # same robot groups: the same state, candidate holes included, and the same count distribution
    np.testing.assert_array_equal(maps["state"], ref_maps["state"])
    assert summary["n_obstacles_confidence"] == pytest.approx(load_summary(reference)["n_obstacles_confidence"],
                                                              abs=1e-9)
    assert summary["log"]["metadata"]["map_frame"] == "map"
    assert summary["warnings"] == [] and load_summary(reference)["warnings"] == []

    # map_server: the same grid (geometry and the three states)
    assert main(["export", str(out), "--format", "map_server", "-o", str(tmp_path / "ms")]) == 0
    cls, _, meta = _map_server_grid(tmp_path / "ms" / "map.yaml")
    assert cls.shape == tuple(summary["grid"]["shape"]) and meta["resolution"] == summary["grid"]["resolution"]
    assert meta["origin"] == [*summary["grid"]["origin"], 0.0]
    np.testing.assert_array_equal(cls, np.select([maps["state"] == 0, maps["state"] == 1], [0, 100], -1))
    _, v, meta = _map_server_grid(tmp_path / "ms" / "p_free.yaml")
    assert meta["mode"] == "scale"
    np.testing.assert_allclose(v / 255.0, maps["p_free"], atol=1 / 510 + 1e-12)

    # costmap: lethal on obstacles, unknown where unknown, decaying away from obstacles
    assert main(["export", str(out), "--format", "costmap", "-o", str(tmp_path / "cm"), "--robot-radius", "0.08",
                 "--inflation-radius", "0.3"]) == 0
    cost = np.asarray(Image.open(tmp_path / "cm" / "costmap.pgm"))[::-1]
    assert cost.shape == maps["state"].shape
    assert (cost[maps["state"] == 1] == 254).all() and (cost[maps["state"] == 2] == 255).all()
    free = maps["state"] == 0
    assert (cost[free] <= 253).all() and (cost[free] == 0).any()

    # nav2-route: the same graph as the roadmap
    assert main(["export", str(out), "--format", "nav2-route", "-o", str(tmp_path / "rt"),
                 "--segment-length", "0.25"]) == 0
    got, directed = _route_roadmap(tmp_path / "rt" / "route_graph.geojson")
    roadmap = read_graph(out / "topomap.json")
    assert set(got.nodes) == set(roadmap.nodes) and _edge_multiset(got) == _edge_multiset(roadmap)
    assert nx.is_isomorphic(got, nx.MultiGraph(roadmap))
    for _, d in directed.nodes(data=True):
        if d["roadmap"] is not None:
            assert d["xy"] == pytest.approx([roadmap.nodes[d["roadmap"]]["x"], roadmap.nodes[d["roadmap"]]["y"]],
                                            abs=5.1e-5)
