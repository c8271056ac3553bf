"""Planning with unknown cells, and clearances as lower bounds.

References: the unknown cells themselves (dense samples of every planned path are looked up in
the grid), and shapely's exact distance from each edge polyline to the union of the closed
squares of the blocked cells (obstacle and unknown) and the outside of the grid rectangle.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy import ndimage

from swarmtopo.errors import PlanningError
from swarmtopo.grid import Grid
from swarmtopo.gvd import wave_propagation
from swarmtopo.outputs import write_maps, write_summary
from swarmtopo.topomap import TopoMap, build_graph, cycle_rank, graph_to_json

CROSS = ndimage.generate_binary_structure(2, 1)
SHAPE = (90, 120)
H = 0.02
GRID = Grid(H, (0.0, 0.0), SHAPE)


def disc(cy, cx, r):
    y, x = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    return (y + 0.5 - cy) ** 2 + (x + 0.5 - cx) ** 2 <= r * r


@pytest.fixture(scope="module")
def world():
    obstacle = disc(45, 35, 12)
    blob = disc(45, 85, 10)
    obstacles = obstacle.astype(np.int32)
    boundary = np.where(obstacle & ~ndimage.binary_erosion(obstacle, CROSS), 1, 0).astype(np.int32)
    state = np.where(obstacle, 1, np.where(blob, 2, 0)).astype(np.int8)
    agvd = wave_propagation(obstacles, boundary, GRID, unknown=blob)
    return obstacles, state, agvd.mask


def blocked_geometry(blocked):
    iy, ix = np.nonzero(blocked)
    xe, ye = GRID.x_edges, GRID.y_edges
    squares = shapely.union_all(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1]))
    return squares, shapely.box(*GRID.extent[0::2], *GRID.extent[1::2]).exterior


def exact_clearance(geom, squares, frame):
    return min(geom.distance(squares), geom.distance(frame))


def cells_on(polyline, step=H / 8):
    pts = np.asarray(polyline)
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / step)) + 1)
        out.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    xy = np.concatenate(out)
    iy, ix = GRID.index_of(xy[:, 0], xy[:, 1])
    return np.clip(iy, 0, SHAPE[0] - 1), np.clip(ix, 0, SHAPE[1] - 1)


def test_planned_paths_never_enter_unknown_cells(world):
    obstacles, state, mask = world
    tm = TopoMap.from_arrays(mask, obstacles, GRID, state=state)
    clear = ndimage.distance_transform_edt(state == 0)
    xs, ys = np.nonzero(clear > 3)
    rng = np.random.default_rng(3)
    for _ in range(12):
        a, b = rng.choice(xs.size, 2, replace=False)
        start = (GRID.x_centers[ys[a]], GRID.y_centers[xs[a]])
        goal = (GRID.x_centers[ys[b]], GRID.y_centers[xs[b]])
        res = tm.plan(start, goal, k=3)
        assert res.paths
        for path in res.paths:
            iy, ix = cells_on(path.polyline)
            assert (state[iy, ix] == 0).all()
            assert path.min_clearance > 0
    # the unknown blob is a hole of the roadmap: three classes around two holes between far points
    assert len(tm.plan((0.1, 0.9), (2.3, 0.9), k=3).paths) == 3


@pytest.mark.parametrize("which", ["start", "goal"])
def test_a_start_or_goal_in_unknown_space_is_refused(world, which):
    obstacles, state, mask = world
    tm = TopoMap.from_arrays(mask, obstacles, GRID, state=state)
    inside, free = (1.71, 0.91), (0.2, 0.2)
    start, goal = (inside, free) if which == "start" else (free, inside)
    with pytest.raises(PlanningError, match=rf"{which} \(1.71, 0.91\) is in unknown space"):
        tm.plan(start, goal)


@pytest.mark.parametrize("margin", [0.0, 0.03])
def test_edge_clearances_are_lower_bounds_of_the_distance_to_blocked_cells(world, margin):
    obstacles, state, mask = world
    g = build_graph(mask, obstacles, GRID, state=state, clearance_margin_m=margin)
    squares, frame = blocked_geometry(state != 0)
    assert g.number_of_edges() > 0
    for _, _, d in g.edges(data=True):
        exact = exact_clearance(shapely.LineString(d["polyline"]), squares, frame)
        assert 0.0 <= d["min_clearance"] <= max(exact - margin, 0.0) + 1e-9  # a lower bound
        if margin == 0.0:
            assert d["min_clearance"] == pytest.approx(exact, abs=1e-9)
        else:
            assert d["min_clearance"] == pytest.approx(max(exact - margin, 0.0), abs=1e-9)
        assert d["mean_clearance"] >= d["min_clearance"]
    for _, d in g.nodes(data=True):
        exact = exact_clearance(shapely.Point(d["x"], d["y"]), squares, frame)
        assert d["clearance"] == pytest.approx(max(exact - margin, 0.0), abs=1e-9)
    assert cycle_rank(g) == 2 and g.graph["n_unknown"] == 1
    assert ("clearance_margin_m" in g.graph) == (margin > 0)


def test_a_two_state_map_gives_the_graph_of_today(world):
    obstacles, _, _ = world
    occupied = obstacles != 0
    boundary = np.where(occupied & ~ndimage.binary_erosion(occupied, CROSS), 1, 0).astype(np.int32)
    mask = wave_propagation(obstacles, boundary, GRID).mask
    plain = graph_to_json(build_graph(mask, obstacles, GRID))
    with_state = graph_to_json(build_graph(mask, obstacles, GRID, state=occupied.astype(np.int8),
                                           clearance_margin_m=0.0))
    assert plain == with_state


def test_load_reads_the_state_map(world, tmp_path):
    obstacles, state, mask = world
    write_summary(tmp_path, {"grid": GRID.to_dict(), "n_obstacles": int(max(obstacles.max(), 0))})
    write_maps(tmp_path, {"p_free": np.where(state == 0, 0.9, 0.0), "obstacles": obstacles, "agvd": mask,
                          "state": state})
    tm = TopoMap.load(tmp_path)  # no topomap.json: rebuilt from the AGVD and the state map
    np.testing.assert_array_equal(tm.state, state)
    with pytest.raises(PlanningError, match="unknown"):
        tm.plan((1.71, 0.91), (0.2, 0.2))
    TopoMap.from_arrays(mask, obstacles, GRID, state=state).write(tmp_path)
    again = TopoMap.load(tmp_path)  # with topomap.json
    assert again.graph.graph["n_unknown"] == 1
    assert len(again.plan((0.1, 0.9), (2.3, 0.9), k=3).paths) == 3
