"""Roadmap graph invariants: cycle rank = N_O, connectivity, coverage, geometry, pruning."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely

from _reference.digital import betti_1
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.gvd import GvdParams, betti_numbers
from swarmtopo.pipeline import BuildParams, build_from_occupancy
from swarmtopo.topomap import ClearanceField, build_graph, cycle_rank, graph_cells, prune

PRESETS = ["arena", "square-1", "square-3", "square-4", "large"]


@pytest.fixture(scope="module")
def built(request):
    cache = {}

    def get(name: str, roadmap: str = "corridors"):
        if (name, roadmap) not in cache:
            if name == "movingai":
                maps = request.getfixturevalue("shared_maps_dir")
                d = load_domain(maps / "movingai-arena.yaml")
            else:
                d = load_domain(name)
            r = build_from_occupancy(rasterize(d), BuildParams(gvd=GvdParams(roadmap=roadmap)), domain=d)
            g = build_graph(r.agvd.mask, r.segmentation.labels, r.grid)
            cache[name, roadmap] = (d, r, g, prune(g))
        return cache[name, roadmap]

    return get


def _obstacle_geometry(labels: np.ndarray, grid: Grid):
    """Independent obstacle set O: union of the closed occupied squares and a frame around the grid."""
    iy, ix = np.nonzero(labels != 0)
    xe, ye = grid.x_edges, grid.y_edges
    xmin, xmax, ymin, ymax = grid.extent
    big = 10 * max(xmax - xmin, ymax - ymin)
    frame = shapely.box(xmin - big, ymin - big, xmax + big, ymax + big).difference(shapely.box(xmin, ymin, xmax, ymax))
    return shapely.union_all(list(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1])) + [frame])


def _check_invariants(g: nx.MultiGraph, mask: np.ndarray, n_obstacles: int, grid: Grid,
                      labels: np.ndarray) -> None:
    # cycle rank E - V + C equals N_O (parallel edges and self-loops count)
    assert cycle_rank(g) == n_obstacles
    b0, b1 = betti_numbers(mask)
    assert b1 == n_obstacles
    # connectivity: one graph component per AGVD component
    assert nx.number_connected_components(g) == b0
    # coverage: every AGVD cell exactly once among nodes, edges and pruned cells
    cells = graph_cells(g, include_pruned=True)
    assert len(cells) == len(set(cells))
    assert set(cells) == {tuple(c) for c in np.argwhere(mask).tolist()}
    # normal form: node kinds follow degrees; degree-2 nodes only on pure cycles
    for w, d in g.nodes(data=True):
        deg = g.degree(w)
        expected = {0: "isolated", 1: "endpoint", 2: "cycle"}.get(deg, "junction")
        assert d["kind"] == expected
        if deg == 2:
            assert g.has_edge(w, w)
    # geometry: polylines join their end nodes through 8-adjacent cell centres (AGVD cells, or
    # the free cell a diagonal step would otherwise cut the corner of an obstacle beside)
    h = grid.resolution
    for u, v, d in g.edges(data=True):
        p = np.asarray(d["polyline"])
        a = d["polyline_from"]
        b = v if a == u else u
        assert a in (u, v)
        assert p[0].tolist() == [g.nodes[a]["x"], g.nodes[a]["y"]]
        assert p[-1].tolist() == [g.nodes[b]["x"], g.nodes[b]["y"]]
        steps = np.abs(np.diff(p, axis=0)) / h
        assert np.all(steps.max(axis=1) <= 1 + 1e-9) and np.all(steps.max(axis=1) >= 1 - 1e-9)
        iy, ix = grid.index_of(p[:, 0], p[:, 1])
        detour = ~mask[iy, ix]
        assert not detour[0] and not detour[-1]
        for j in np.flatnonzero(detour):
            assert labels[iy[j], ix[j]] == 0 and mask[iy[j - 1], ix[j - 1]] and mask[iy[j + 1], ix[j + 1]]
            assert abs(iy[j + 1] - iy[j - 1]) == 1 and abs(ix[j + 1] - ix[j - 1]) == 1
            assert labels[iy[j - 1] + iy[j + 1] - iy[j], ix[j - 1] + ix[j + 1] - ix[j]] != 0
        assert d["length"] == pytest.approx(float(np.hypot(*np.diff(p, axis=0).T).sum()), rel=1e-12)
        assert 0 < d["min_clearance"] <= d["mean_clearance"] + 1e-12


@pytest.mark.parametrize("name", PRESETS + ["movingai"])
def test_invariants_before_and_after_pruning(built, name):
    d, r, g, pg = built(name, "gvd")
    for graph in (g, pg):
        _check_invariants(graph, r.agvd.mask, r.n_obstacles, r.grid, r.segmentation.labels)
    # the paper's GVD (four wall sites): pruning removed exactly the four corner spurs and nothing else
    assert sum(1 for w in g if g.degree(w) == 1) == 4
    assert sum(1 for w in pg if pg.degree(w) == 1) == 0
    assert len(pg.graph["pruned_cells"]) > 0
    assert betti_1(r.agvd.mask) == r.n_obstacles


@pytest.mark.parametrize("name", PRESETS + ["movingai"])
def test_corridor_roadmaps_have_no_corner_spurs(built, name):
    """The corridors roadmap (the default) keeps the invariants and has no spur into a corner:
    every tip it has is a dead end with more clearance than the corner spurs' h/2."""
    d, r, g, pg = built(name)
    for graph in (g, pg):
        _check_invariants(graph, r.agvd.mask, r.n_obstacles, r.grid, r.segmentation.labels)
    h = r.grid.resolution
    assert all(g.nodes[w]["clearance"] > 1.5 * h for w in g if g.degree(w) == 1)
    assert pg.number_of_edges() == g.number_of_edges()  # nothing for the corner-spur pruning to do


@pytest.mark.parametrize("name", ["square-3", "movingai"])
def test_edge_clearances_are_true_minima(built, name):
    """min_clearance equals the exact shapely distance of the polyline; dense sampling agrees."""
    d, r, g, _ = built(name)
    geom = _obstacle_geometry(r.segmentation.labels, r.grid)
    shapely.prepare(geom)
    step = r.grid.resolution / 25
    for _, _, e in g.edges(data=True):
        p = np.asarray(e["polyline"])
        exact = shapely.distance(shapely.linestrings(p), geom)
        assert e["min_clearance"] == pytest.approx(exact, abs=1e-12)
        seg = np.diff(p, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step).astype(int))
        pts = np.concatenate([p[i] + np.linspace(0, 1, n[i], endpoint=False)[:, None] * seg[i]
                              for i in range(len(seg))] + [p[-1:]])
        sampled = shapely.distance(shapely.points(pts), geom)
        assert sampled.min() >= e["min_clearance"] - 1e-12
        assert sampled.min() <= e["min_clearance"] + step  # distance is 1-Lipschitz
        assert e["mean_clearance"] == pytest.approx(sampled.mean(), rel=0.02)


def test_pruning_by_length_keeps_rank_and_connectivity(built):
    d, r, g, _ = built("large")
    for length in (0.5, 2.0, 1e9):
        pg = prune(g, min_length=length, corner_spurs=False)
        assert cycle_rank(pg) == cycle_rank(g)
        assert nx.number_connected_components(pg) == nx.number_connected_components(g)
        cells = graph_cells(pg, include_pruned=True)
        assert sorted(cells) == sorted(graph_cells(g))
        assert all(pg.edges[e]["length"] >= length for e in pg.edges(keys=True)
                   if min(pg.degree(e[0]), pg.degree(e[1])) == 1)
    assert prune(g, corner_spurs=False).number_of_edges() == g.number_of_edges()


# --------------------------------------------------------------------------- small cell sets


def _from_art(art: str) -> np.ndarray:
    rows = art.strip("\n").split("\n")[::-1]
    return np.pad(np.array([[c == "#" for c in row] for row in rows]), 2)


CASES = {
    # name: (art, V, E, kinds)
    "pure cycle": (".###.\n#...#\n#...#\n.###.", 1, 1, ["cycle"]),
    "diamond": (".#.\n#.#\n.#.", 1, 1, ["cycle"]),
    "isolated cell": ("#", 1, 0, ["isolated"]),
    "two cells": ("##", 2, 1, ["endpoint"] * 2),
    "L corner": ("#..\n#..\n###", 2, 1, ["endpoint"] * 2),
    "T junction": ("#####\n..#..\n..#..", 4, 3, ["endpoint"] * 3 + ["junction"]),
    "plus": ("..#..\n..#..\n#####\n..#..\n..#..", 5, 4, ["endpoint"] * 4 + ["junction"]),
    "diagonal X": ("#...#\n.#.#.\n..#..\n.#.#.\n#...#", 5, 4, ["endpoint"] * 4 + ["junction"]),
    "2x2 block X": ("#..#\n.##.\n.##.\n#..#", 5, 4, ["endpoint"] * 4 + ["junction"]),
    "thick bar": ("#######\n#######\n#######", 2, 1, ["endpoint"] * 2),
    "thick ring": ("#######\n##...##\n##...##\n#######", None, None, None),
    "theta": (".#####.\n#..#..#\n#..#..#\n.#####.", 2, 3, ["junction"] * 2),
    "ring of junctions": (".#.#.#.\n#######\n##...##\n#######\n.#.#.#.", None, None, None),
    "two components": ("#....\n.##..\n.##..\n....#", None, None, None),
}


@pytest.mark.parametrize("name", list(CASES))
def test_small_cell_sets(name):
    art, n_v, n_e, kinds = CASES[name]
    m = _from_art(art)
    grid = Grid(0.1, (0.0, 0.0), m.shape)
    g = build_graph(m, np.zeros(m.shape, np.int32), grid)
    b0, b1 = betti_numbers(m)
    assert cycle_rank(g) == b1 == betti_1(m)
    assert nx.number_connected_components(g) == b0
    cells = graph_cells(g)
    assert len(cells) == len(set(cells)) and set(cells) == {tuple(c) for c in np.argwhere(m).tolist()}
    if n_v is not None:
        assert (g.number_of_nodes(), g.number_of_edges()) == (n_v, n_e)
        assert sorted(nx.get_node_attributes(g, "kind").values()) == sorted(kinds)
    pg = prune(g, min_length=1e9)
    assert cycle_rank(pg) == cycle_rank(g)
    assert nx.number_connected_components(pg) == nx.number_connected_components(g)


def _corner_case():
    """A diagonal chain of AGVD cells (2, 2) .. (9, 9) passing the corner of the occupied cell (5, 4)."""
    grid = Grid(0.05, (0.0, 0.0), (12, 12))
    m = np.zeros((12, 12), bool)
    m[np.arange(2, 10), np.arange(2, 10)] = True
    obs = np.zeros((12, 12), np.int32)
    obs[5, 4] = 1  # beside the step (4, 4) -> (5, 5); its other side, (4, 5), is free
    return grid, m, obs


def test_diagonal_steps_do_not_cut_obstacle_corners():
    grid, m, obs = _corner_case()
    g = build_graph(m, obs, grid)
    (u, v, d), = g.edges(data=True)
    h = grid.resolution
    exact = shapely.distance(shapely.linestrings(np.asarray(d["polyline"])), _obstacle_geometry(obs, grid))
    assert exact == pytest.approx(h / 2, abs=1e-12)  # the step goes round through the free cell (4, 5)
    assert d["min_clearance"] == pytest.approx(exact, abs=1e-12)
    assert [grid.x_centers[5], grid.y_centers[4]] in d["polyline"]
    assert d["length"] == pytest.approx(h * (6 * np.sqrt(2) + 2))
    assert graph_cells(g) and set(graph_cells(g)) == {tuple(c) for c in np.argwhere(m).tolist()}


def test_a_zero_width_gap_has_zero_clearance():
    """Both cells beside a diagonal step occupied: the roadmap edge touches them (clearance 0), even
    where floating point puts the segment 1e-17 m off the shared corner."""
    grid, m, obs = _corner_case()
    obs[4, 5] = 2
    g = build_graph(m, obs, grid)
    assert [d["min_clearance"] for _, _, d in g.edges(data=True)] == [0.0]
    occ = np.zeros((12, 12), bool)
    occ[5, 8] = True
    field = ClearanceField(occ, grid)
    assert field.polyline_min(np.array([[0.425, 0.225], [0.475, 0.275]])) == 0.0  # through its corner
    occ = np.zeros((12, 12), bool)
    occ[3, 2] = True
    assert ClearanceField(occ, grid).at(0.15, 0.15) == 0.0  # the corner point itself


def test_roadmap_clearance_is_zero_or_at_least_half_a_cell_on_a_map_with_diagonal_walls(shared_maps_dir):
    """Polyline vertices are free cell centres and steps are 4-steps or corner-free diagonals, so an
    edge's clearance is 0 (a zero-width gap) or >= h/2 -- never a touch rounded to a tiny value."""
    d = load_domain(shared_maps_dir / "depot.yaml")
    r = build_from_occupancy(rasterize(d), domain=d)
    g = build_graph(r.agvd.mask, r.segmentation.labels, r.grid)
    h = r.grid.resolution
    mins = np.array([e["min_clearance"] for _, _, e in g.edges(data=True)])
    assert ((mins == 0) | (mins >= h / 2 - 1e-12)).all(), np.sort(mins[(mins > 0) & (mins < h / 2)])[:5]
    assert (mins >= h / 2 - 1e-12).mean() > 0.8


def test_bad_inputs():
    grid = Grid(0.1, (0.0, 0.0), (5, 5))
    m = np.zeros((5, 5), bool)
    m[2, 2] = True
    obs = np.zeros((5, 5), np.int32)
    with pytest.raises(ParameterError, match="shape"):
        build_graph(m[:4], obs, grid)
    # an AGVD cell on an occupied cell is accepted, with zero clearance
    g = build_graph(m, np.where(m, -1, 0).astype(np.int32), grid)
    assert g.nodes[0]["clearance"] == 0.0
    with pytest.raises(ParameterError, match="integer"):
        build_graph(m, obs.astype(float), grid)
    with pytest.raises(ParameterError, match="min_length"):
        prune(build_graph(m, obs, grid), min_length=-1.0)


def test_straight_runs_keep_the_point_set_of_a_polyline():
    from swarmtopo.topomap._clearance import _straight_runs

    h = 0.05
    p = np.array([[0.0, 0.0], [h, 0.0], [2 * h, 0.0], [3 * h, h], [4 * h, 2 * h], [4 * h, 3 * h], [3 * h, 3 * h],
                  [4 * h, 3 * h], [5 * h, 3 * h]])
    got = _straight_runs(p, h)
    # the runs' inner vertices go; corners, the U-turn and its way back stay
    np.testing.assert_array_equal(got, p[[0, 2, 4, 5, 6, 8]])
    assert shapely.hausdorff_distance(shapely.linestrings(got), shapely.linestrings(p)) < 1e-12  # the same points
    rng = np.random.default_rng(8)
    for _ in range(50):
        steps = rng.integers(-1, 2, size=(rng.integers(2, 30), 2)) * h
        walk = np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)]) + 0.4  # 8-connected steps, some zero
        merged = _straight_runs(walk, h)
        assert merged.shape[0] <= walk.shape[0]
        target = shapely.box(0.31, 0.33, 0.37, 0.41)
        assert shapely.distance(shapely.linestrings(merged), target) == pytest.approx(
            shapely.distance(shapely.linestrings(walk), target), abs=1e-12)
