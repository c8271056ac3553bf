"""Planning: collision-free paths (map and ground truth), true clearances, homotopy classes, errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from swarmtopo import TopoMap
from swarmtopo.domain import Domain, Rectangle, load_domain, rasterize
from swarmtopo.errors import ParameterError, PlanningError
from swarmtopo.pipeline import build_from_occupancy
from swarmtopo.topomap import crossings, obstacle_rays, reduce_word, signature

PRESETS = ["arena", "square-1", "square-3", "square-4", "large"]


@pytest.fixture(scope="module")
def maps(request):
    cache = {}

    def get(name: str):
        if name not in cache:
            if name == "movingai":
                d = load_domain(request.getfixturevalue("shared_maps_dir") / "movingai-arena.yaml")
            else:
                d = load_domain(name)
            r = build_from_occupancy(rasterize(d), domain=d)
            tm = TopoMap.from_result(r)
            cache[name] = (d, tm, _obstacle_geometry(tm))
        return cache[name]

    return get


def _obstacle_geometry(tm: TopoMap):
    """Independent obstacle set: union of the closed occupied squares plus a frame around the grid."""
    grid = tm.grid
    iy, ix = np.nonzero(tm.obstacles != 0)
    xe, ye = grid.x_edges, grid.y_edges
    xmin, xmax, ymin, ymax = grid.extent
    big = 10 * max(xmax - xmin, ymax - ymin)
    frame = shapely.box(xmin - big, ymin - big, xmax + big, ymax + big).difference(shapely.box(xmin, ymin, xmax, ymax))
    geom = shapely.union_all(list(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1])) + [frame])
    shapely.prepare(geom)
    return geom


def _dense(poly: np.ndarray, step: float) -> np.ndarray:
    seg = np.diff(poly, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step).astype(int))
    return np.concatenate([poly[i] + np.linspace(0, 1, n[i], endpoint=False)[:, None] * seg[i]
                           for i in range(len(seg))] + [poly[-1:]])


def _random_pairs(d: Domain, tm: TopoMap, n: int, seed: int):
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = d.bounds
    out = []
    while len(out) < n:
        s, g = rng.uniform([xmin, ymin], [xmax, ymax], size=(2, 2))
        # free in the ground truth and on the map (a cell whose centre is in an obstacle is occupied)
        if d.is_free(*s) and d.is_free(*g) and tm.clearance.at(*s) > 0 and tm.clearance.at(*g) > 0:
            out.append((s, g))
    return out


def _winding(loop: np.ndarray, c: np.ndarray) -> int:
    v = loop - c
    a = np.arctan2(v[:, 1], v[:, 0])
    da = np.diff(np.concatenate([a, a[:1]]))
    da = (da + np.pi) % (2 * np.pi) - np.pi
    return int(round(da.sum() / (2 * np.pi)))


def _interior_points(tm: TopoMap) -> list[np.ndarray]:
    """One occupied cell centre per obstacle label (independent of the signature rays)."""
    pts = []
    for i in range(1, tm.n_obstacles + 1):
        iy, ix = np.argwhere(tm.obstacles == i)[len(np.argwhere(tm.obstacles == i)) // 2]
        pts.append(np.array([tm.grid.x_centers[ix], tm.grid.y_centers[iy]]))
    return pts


def _check_path(path, tm: TopoMap, geom, start, goal) -> None:
    p = path.polyline
    assert p.shape[1] == 2 and p.dtype == np.float64
    assert np.allclose(p[0], start) and np.allclose(p[-1], goal)
    # collision-free on the map: the exact distance of the polyline to O is positive ...
    exact = shapely.distance(shapely.linestrings(p), geom)
    assert exact > 0
    # ... and equals the reported minimum clearance, which dense sampling cannot undercut
    assert path.min_clearance == pytest.approx(exact, abs=1e-12)
    step = tm.grid.resolution / 20
    sampled = shapely.distance(shapely.points(_dense(p, step)), geom)
    assert sampled.min() >= path.min_clearance - 1e-12
    assert sampled.min() <= path.min_clearance + step
    assert path.length == pytest.approx(float(np.hypot(*np.diff(p, axis=0).T).sum()), rel=1e-12)


@pytest.mark.parametrize("connect", ["retract", "shortest"])
def test_random_paths_are_collision_free_on_map_and_ground_truth(maps, connect):
    n_pairs = 30 if connect == "retract" else 10
    total = free_truth = free_map = 0
    for name in PRESETS + ["movingai"]:
        d, tm, geom = maps(name)
        for s, g in _random_pairs(d, tm, n_pairs, seed=7):
            res = tm.plan(s, g, connect=connect)
            assert len(res.paths) == 1 and res.complete
            path = res.paths[0]
            _check_path(path, tm, geom, s, g)
            total += 1
            free_map += path.min_clearance > 0
            pts = _dense(path.polyline, tm.grid.resolution / 20)
            free_truth += bool(d.is_free(pts[:, 0], pts[:, 1]).all())
    assert free_map / total == 1.0
    assert free_truth / total >= 0.98


@pytest.mark.parametrize("name", ["square-4", "square-3", "large", "movingai"])
def test_k_paths_are_in_pairwise_different_homotopy_classes(maps, name):
    d, tm, geom = maps(name)
    centres = _interior_points(tm)
    k = 4
    n_paths = n_truth_free = 0
    for s, g in _random_pairs(d, tm, 4, seed=11):
        res = tm.plan(s, g, k=k)
        if name == "square-4":
            assert len(res.paths) == 4 and res.complete and res.message is None
        costs = [p.cost for p in res.paths]
        assert costs == sorted(costs)
        assert len({p.signature for p in res.paths}) == len(res.paths)
        for p in res.paths:
            _check_path(p, tm, geom, s, g)
            pts = _dense(p.polyline, tm.grid.resolution / 20)
            n_paths += 1
            n_truth_free += bool(d.is_free(pts[:, 0], pts[:, 1]).all())
        for a, b in itertools.combinations(res.paths, 2):
            loop = np.concatenate([a.polyline, b.polyline[::-1]])
            assert any(_winding(loop, c) != 0 for c in centres)
    assert n_truth_free / n_paths >= 0.95


def test_fewer_classes_than_asked_is_reported(maps):
    d, tm, _ = maps("square-1")
    res = tm.plan((0.2, 0.2), (1.8, 1.8), k=3)
    assert len(res.paths) == 2 and not res.complete
    assert "only 2 distinct homotopy class" in res.message
    doc = res.to_dict()
    assert doc["complete"] is False and doc["n_classes"] == 2 and len(doc["paths"]) == 2
    assert set(doc["paths"][0]) >= {"polyline", "length", "min_clearance", "signature"}
    # the two classes pass the disc on either side: winding number +-1 around its centre
    loop = np.concatenate([res.paths[0].polyline, res.paths[1].polyline[::-1]])
    assert abs(_winding(loop, np.array([1.0, 1.0]))) == 1


def test_same_cell_start_and_goal(maps):
    d, tm, geom = maps("square-4")
    res = tm.plan((0.101, 0.102), (0.103, 0.104), k=2)
    assert len(res.paths) >= 1
    _check_path(res.paths[0], tm, geom, (0.101, 0.102), (0.103, 0.104))


def test_clearance_weight_trades_length_for_clearance(maps):
    d, tm, geom = maps("large")
    s, g = (10.0, 6.5), (10.0, 13.5)  # below and above the 0.6 m gap between the central rectangles
    short = tm.plan(s, g).paths[0]
    safe = tm.plan(s, g, clearance_weight=5.0).paths[0]
    assert short.signature != safe.signature
    assert safe.length > short.length and safe.min_clearance > short.min_clearance
    assert short.cost == pytest.approx(short.length)
    assert safe.cost > safe.length
    _check_path(safe, tm, geom, s, g)


# --------------------------------------------------------------------------- signatures


def test_signature_of_loops_and_reduction():
    grid_d = load_domain("square-1")
    r = build_from_occupancy(rasterize(grid_d, 0.05), domain=grid_d)
    rays = obstacle_rays(r.segmentation.labels, r.grid)
    assert rays.labels.tolist() == [1]
    x, y = rays.points[0]
    assert grid_d.is_free(x, y) == np.False_  # the representative point is inside the disc
    t = np.linspace(0, 2 * np.pi, 50)
    ccw = np.stack([1 + 0.6 * np.cos(t), 1 + 0.6 * np.sin(t)], axis=1)
    assert signature(ccw, rays) == (-1,)  # counter-clockwise: crosses the upward ray right to left
    assert signature(ccw[::-1], rays) == (1,)
    twice = np.concatenate([ccw, ccw[1:]])
    assert signature(twice, rays) == (-1, -1)
    there_and_back = np.concatenate([ccw[:30], ccw[:30][::-1]])
    assert crossings(there_and_back, rays) == [-1, 1]
    assert signature(there_and_back, rays) == ()
    assert reduce_word([1, 2, -2, -1, 3]) == (3,)
    assert reduce_word([]) == ()


# --------------------------------------------------------------------------- bad requests


@pytest.mark.parametrize("start, match", [
    ((0.5, 0.45), "inside an obstacle"),
    ((0.3, 0.45), "inside an obstacle"),  # on the obstacle's boundary
    ((2.5, 0.5), "outside the map"),
    ((-0.1, 0.5), "outside the map"),
    ((0.0, 0.5), "outside the map"),  # on the wall
    ((math.nan, 0.5), "finite"),
    ((0.5, math.inf), "finite"),
    ((0.5,), "two coordinates"),
])
def test_bad_start(maps, start, match):
    d, tm, _ = maps("square-4")
    with pytest.raises(PlanningError, match=match):
        tm.plan(start, (1.9, 1.9))
    with pytest.raises(PlanningError, match=match.replace("start", "goal")):
        tm.plan((1.9, 1.9), start)


def test_bad_options(maps):
    d, tm, _ = maps("square-4")
    for kwargs in ({"k": 0}, {"k": 1.5}, {"clearance_weight": -1.0}, {"clearance_weight": math.nan},
                   {"connect": "teleport"}, {"min_clearance": -1.0}, {"max_candidates": 0}):
        with pytest.raises(ParameterError):
            tm.plan((0.1, 0.1), (1.9, 1.9), **kwargs)


def test_unreachable_goal():
    # a wall from the south side to the north side splits the domain into two rooms
    d = Domain("split", 2.0, 1.0, obstacles=(Rectangle(0.95, 0.0, 1.05, 1.0),))
    r = build_from_occupancy(rasterize(d, 0.05), domain=d)
    tm = TopoMap.from_result(r)
    assert tm.plan((0.3, 0.5), (0.6, 0.5)).paths[0].min_clearance > 0
    with pytest.raises(PlanningError, match="unreachable"):
        tm.plan((0.3, 0.5), (1.7, 0.5))
