"""Planning on a map with a positional-uncertainty margin: the connectors keep out of it.

References: shapely's exact distance from each path vertex to the union of the closed squares
of the blocked cells and the outside of the grid (independent of the planner's clearance
field), and maps drawn here whose gaps and slots have known widths.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from swarmtopo.domain import OccupancyGrid, load_domain, rasterize
from swarmtopo.errors import PlanningError
from swarmtopo.grid import Grid
from swarmtopo.pipeline import build_from_occupancy
from swarmtopo.topomap import TopoMap
from swarmtopo.topomap._roadmap import FreeSpace, lead_in

H = 0.01
MARGIN = 0.05


def _frame_and_squares(blocked: np.ndarray, grid: Grid):
    iy, ix = np.nonzero(blocked)
    xe, ye = grid.x_edges, grid.y_edges
    squares = shapely.union_all(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1]))
    return squares, shapely.box(*grid.extent[0::2], *grid.extent[1::2]).exterior


def _exact(points: np.ndarray, blocked: np.ndarray, grid: Grid) -> np.ndarray:
    squares, frame = _frame_and_squares(blocked, grid)
    pts = shapely.points(points)
    return np.minimum(shapely.distance(pts, squares), shapely.distance(pts, frame))


@pytest.fixture(scope="module")
def rooms():
    """Two rooms (1 m x 1 m each) joined by a 6 cm gap in the wall between them; a 6 cm wide,
    40 cm deep dead-end slot cut into a block in the right room."""
    ny, nx = 100, 200
    occ = np.zeros((ny, nx), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[:, 98:102] = True
    occ[47:53, 98:102] = False  # the gap: 6 cells
    occ[20:80, 150:199] = True  # the block
    occ[47:53, 150:190] = False  # the slot: 6 cells wide, ending at x = 1.90 m
    grid = Grid(H, (0.0, 0.0), (ny, nx))
    res = build_from_occupancy(OccupancyGrid(occ, grid, "rooms"))
    return {m: TopoMap.from_result(res, clearance_margin_m=m) for m in (0.0, MARGIN)}


def test_the_margin_is_the_graphs_and_defaults_to_the_builds():
    d = load_domain("square-1")
    res = build_from_occupancy(rasterize(d), domain=d)
    assert TopoMap.from_result(res).margin == res.clearance_margin_m == 0.0
    assert TopoMap.from_result(res, clearance_margin_m=0.04).margin == 0.04


def test_a_gap_narrower_than_twice_the_margin_is_not_crossed(rooms):
    start, goal = (0.5, 0.5), (1.2, 0.3)
    path = rooms[0.0].plan(start, goal).paths[0].polyline
    assert path[:, 0].min() < 0.98 and path[:, 0].max() > 1.02  # through the 6 cm gap without a margin
    with pytest.raises(PlanningError, match=r"different connected parts of the free space more than 0.05 m"):
        rooms[MARGIN].plan(start, goal)


def test_an_end_whose_ascent_stalls_inside_the_margin_is_refused(rooms):
    slot = (1.85, 0.5)  # 3 cm from the slot's sides, everywhere along it
    assert len(rooms[0.0].plan(slot, (1.3, 0.9)).paths) == 1
    for start, goal, which in ((slot, (1.3, 0.9), "start"), ((1.3, 0.9), slot, "goal")):
        with pytest.raises(PlanningError, match=rf"{which} \(1.85, 0.5\): .*within the map's positional uncertainty"):
            rooms[MARGIN].plan(start, goal)


def _check_path(tm: TopoMap, poly: np.ndarray) -> int:
    """Every vertex clears the blocked cells by more than the margin, except a lead-in from each
    end along which the exact clearance strictly rises; returns the lead-in vertices seen."""
    exact = _exact(poly, tm.blocked, tm.grid)
    m = tm.margin
    inner = np.flatnonzero(exact > m)
    assert inner.size, "the path never leaves the margin"
    first, last = inner[0], inner[-1]
    assert np.all(exact[first:last + 1] > m)  # the connectors and the roadmap between the lead-ins
    assert np.all(np.diff(exact[1:first + 1]) > 0)  # the start's lead-in climbs (vertex 0 is the point)
    assert np.all(np.diff(exact[last:-1]) < 0)  # the goal's, reversed
    return int(first - 1 + len(poly) - 2 - last)


@pytest.mark.parametrize("name", ["square-3", "square-4"])
def test_connectors_keep_out_of_the_margin_after_their_lead_in(name):
    d = load_domain(name)
    res = build_from_occupancy(rasterize(d), domain=d)
    tm = TopoMap.from_result(res, clearance_margin_m=0.08)
    free = np.argwhere(~tm.blocked)
    rng = np.random.default_rng(3)
    planned = leads = refused = 0
    for i, j in rng.integers(0, len(free), size=(40, 2)):
        s = (tm.grid.x_centers[free[i, 1]], tm.grid.y_centers[free[i, 0]])
        g = (tm.grid.x_centers[free[j, 1]], tm.grid.y_centers[free[j, 0]])
        try:
            path = tm.plan(s, g).paths[0]
        except PlanningError as err:
            assert "positional uncertainty" in str(err) or "inside an obstacle" in str(err)
            refused += 1
            continue
        planned += 1
        leads += _check_path(tm, path.polyline)
        assert path.min_clearance > 0
    assert planned >= 20 and leads > 0  # the lead-ins were exercised


def test_lead_in_climbs_to_the_first_safe_cell_or_stalls():
    occ = np.zeros((5, 5), dtype=bool)
    occ[2, 2] = True
    grid = Grid(1.0, (0.0, 0.0), (5, 5))
    free = FreeSpace(occ, grid)
    y, x = np.mgrid[0:5, 0:5]
    clr = np.hypot(y - 2, x - 2).ravel()
    path = lead_in(2 * 5 + 3, free, clr > 2.0, clr)
    assert path is not None and path[0] == 13 and clr[path[-1]] > 2.0
    assert np.all(np.diff(clr[path]) > 0) and np.all(clr[path[:-1]] <= 2.0)
    assert lead_in(0, free, clr > 2.0, clr) == [0]  # already safe
    assert lead_in(13, free, clr > 9.0, clr) is None  # the corners are the highest cells: stalls there


def test_safe_cells_are_the_free_cells_clear_of_the_margin(rooms):
    """Against shapely's exact clearance of every cell centre (centres at the margin to 1e-9 m are
    left out: the clearance field and shapely may round them either way)."""
    tm = rooms[MARGIN]
    grid = tm.grid
    blocked = tm.blocked
    xc, yc = grid.centers()
    exact = _exact(np.column_stack([xc.ravel(), yc.ravel()]), blocked, grid).reshape(grid.shape)
    safe = tm.safe_cells
    assert safe.dtype == np.bool_ and safe.shape == grid.shape
    assert not (safe & blocked).any()
    clear = ~blocked & (exact > MARGIN + 1e-9)
    near = np.abs(exact - MARGIN) < 1e-9
    np.testing.assert_array_equal(safe[~near], clear[~near])
    np.testing.assert_array_equal(rooms[0.0].safe_cells, ~blocked)
    safe[0, 0] = not safe[0, 0]  # a copy: the planner's own cells do not change
    assert tm.safe_cells[0, 0] != safe[0, 0]


def _room_with_block():
    """A 1 m x 1 m room (walls one cell thick) with a 40 cm x 40 cm block in its middle."""
    n = 100
    occ = np.zeros((n, n), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[30:70, 30:70] = True
    return occ, Grid(H, (0.0, 0.0), (n, n))


def _cheapest(free: FreeSpace, source: int, target: int) -> list[int]:
    from scipy.sparse.csgraph import dijkstra

    from swarmtopo.topomap._roadmap import follow

    _, pred = dijkstra(free.csgraph, directed=False, indices=target, return_predecessors=True)
    return follow(pred, source)


def test_connector_moves_weigh_length_times_the_mean_cost_of_their_cells():
    """Each move's weight against its length (h or h sqrt 2) times the cost of its two cells,
    computed here from shapely's exact clearance of the cell centres."""
    from swarmtopo.topomap._roadmap import margin_cost

    occ, grid = _room_with_block()
    xc, yc = grid.centers()
    exact = _exact(np.column_stack([xc.ravel(), yc.ravel()]), occ, grid)
    ref = np.where(exact > MARGIN, 1.0 + MARGIN / np.maximum(exact - MARGIN, 1e-300), 1.0)
    blocked = occ | (exact.reshape(occ.shape) <= MARGIN)
    free = FreeSpace(blocked, grid, cost=margin_cost(exact.reshape(occ.shape), MARGIN))
    plain = FreeSpace(blocked, grid)
    g, g0 = free.csgraph.tocoo(), plain.csgraph.tocoo()
    assert np.array_equal(g.row, g0.row) and np.array_equal(g.col, g0.col)  # the same moves
    assert set(np.round(g0.data / H, 9)) == {1.0, round(np.sqrt(2.0), 9)}
    np.testing.assert_allclose(g.data, g0.data * 0.5 * (ref[g.row] + ref[g.col]), rtol=1e-9)
    assert np.array_equal(free.component, plain.component)


def test_cheapest_connectors_keep_clear_of_the_margin_where_they_can():
    """Around a block, the shortest grid path hugs the margin's edge; the path over the margin
    cost is longer, keeps more clearance everywhere, and is the cheaper of the two by the cost
    integrated here from shapely's clearance (so the search did minimise it)."""
    from swarmtopo.topomap._roadmap import margin_cost

    occ, grid = _room_with_block()
    xc, yc = grid.centers()
    exact = _exact(np.column_stack([xc.ravel(), yc.ravel()]), occ, grid).reshape(occ.shape)
    blocked = occ | (exact <= MARGIN)
    weighted = FreeSpace(blocked, grid, cost=margin_cost(exact, MARGIN))
    plain = FreeSpace(blocked, grid)
    source, target = 15 * 100 + 50, 85 * 100 + 50  # (0.505, 0.155) and (0.505, 0.855): the block between
    paths = {name: np.array(_cheapest(fs, source, target)) for name, fs in (("plain", plain), ("weighted", weighted))}

    def integral(cells: np.ndarray) -> tuple[float, float]:
        pts = np.column_stack([xc.ravel()[cells], yc.ravel()[cells]])
        c = _exact(pts, occ, grid)
        f = 1.0 + MARGIN / (c - MARGIN)
        ds = np.hypot(*np.diff(pts, axis=0).T)
        return float(ds.sum()), float(np.sum(ds * 0.5 * (f[1:] + f[:-1])))

    (len_p, cost_p), (len_w, cost_w) = integral(paths["plain"]), integral(paths["weighted"])
    assert len_w > len_p and cost_w < cost_p
    clr = {k: _exact(np.column_stack([xc.ravel()[v], yc.ravel()[v]]), occ, grid) for k, v in paths.items()}
    assert clr["plain"].min() - MARGIN < H  # the shortest path runs along the margin's edge
    # the weighted one keeps its clearance where the room lets it: the gap between block and wall is 0.29 m
    assert np.median(clr["weighted"]) > np.median(clr["plain"]) + 0.03
