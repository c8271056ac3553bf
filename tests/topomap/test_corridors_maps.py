"""The default roadmap on real maps (``shared/maps``): corridor recall, precision, planning, specks.

References are test-side: scipy's EDT with indices gives the nearest obstacle points, the
corridor axis is the set of free cells whose own nearest obstacle point and a neighbour's
subtend at least 120 degrees at the cell, and the GVD is where the nearest interior obstacle
(or the boundary) changes between 4-neighbours.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from _reference.corridors import corridor_axis_padded
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import ParameterError, PlanningError
from swarmtopo.gvd import GvdParams
from swarmtopo.pipeline import BuildParams, build_from_occupancy
from swarmtopo.topomap import TopoMap, graph_cells, restrict_clearance

MAPS = ["movingai-arena", "movingai-lak105d", "movingai-ost003d", "depot"]
CROSS = ndimage.generate_binary_structure(2, 1)
SQUARE = ndimage.generate_binary_structure(2, 2)


@pytest.fixture(scope="module")
def built(shared_maps_dir):
    cache = {}

    def get(name: str, **gvd):
        key = (name, tuple(sorted(gvd.items())))
        if key not in cache:
            d = load_domain(shared_maps_dir / f"{name}.yaml")
            occ = rasterize(d)
            r = build_from_occupancy(occ, BuildParams(gvd=GvdParams(**gvd)), domain=d)
            cache[key] = (d, occ, r)
        return cache[key]

    return get


def _references(obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corridor axis, GVD, clearance in cells) of a segmented map."""
    axis, d, fy, fx, pad = corridor_axis_padded(obstacles)
    site = np.full(pad.shape, -1, dtype=np.int64)
    inner = np.pad(obstacles, 1)
    site[inner > 0] = inner[inner > 0]
    near = site[fy, fx]

    def differ(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a != b) & ((a > 0) | (b > 0))

    gvd = np.zeros(pad.shape, dtype=bool)
    gvd[:, :-1] |= differ(near[:, :-1], near[:, 1:])
    gvd[:, 1:] |= differ(near[:, 1:], near[:, :-1])
    gvd[:-1, :] |= differ(near[:-1, :], near[1:, :])
    gvd[1:, :] |= differ(near[1:, :], near[:-1, :])
    crop = (slice(1, -1), slice(1, -1))
    return axis[crop], (gvd & ~pad)[crop], d[crop]


@pytest.mark.parametrize("name", MAPS)
def test_corridor_recall_and_precision(built, name):
    _, _, r = built(name)
    mask = r.agvd.mask
    axis, gvd, clearance = _references(r.segmentation.labels)
    corridors = axis & (clearance >= 1.5)
    to_roadmap = ndimage.distance_transform_edt(~mask)
    recall = (to_roadmap[corridors] <= 2).mean()
    to_reference = ndimage.distance_transform_edt(~(axis | gvd))
    precision = (to_reference[mask] <= 2).mean()
    assert recall >= 0.97
    assert precision >= 0.97


@pytest.mark.parametrize("name", MAPS)
def test_the_paper_gvd_misses_corridors_the_default_follows(built, name):
    _, _, pure = built(name, roadmap="gvd")
    _, _, r = built(name)
    axis, _, clearance = _references(r.segmentation.labels)
    corridors = axis & (clearance >= 1.5)
    recall_gvd = (ndimage.distance_transform_edt(~pure.agvd.mask)[corridors] <= 2).mean()
    recall = (ndimage.distance_transform_edt(~r.agvd.mask)[corridors] <= 2).mean()
    assert recall >= recall_gvd
    assert pure.segmentation.n_obstacles == r.segmentation.n_obstacles


@pytest.mark.parametrize("name", MAPS)
def test_random_pairs_in_one_free_region_all_plan_collision_free(built, name):
    _, _, r = built(name)
    tm = TopoMap.from_result(r)
    free = r.segmentation.labels == 0
    comp, n = ndimage.label(free, structure=SQUARE)
    sizes = np.bincount(comp.ravel())
    sizes[0] = 0
    rng = np.random.default_rng(11)
    regions = [k for k in np.argsort(sizes)[::-1][:3] if sizes[k] > 20]
    xc, yc = r.grid.x_centers, r.grid.y_centers
    planned = 0
    for k in regions:
        cells = np.argwhere(comp == k)
        for _ in range(8):
            (ay, ax), (by, bx) = cells[rng.choice(len(cells), 2, replace=False)]
            res = tm.plan((xc[ax], yc[ay]), (xc[bx], yc[by]))
            path = res.paths[0]
            assert path.min_clearance > 0
            poly = np.asarray(path.polyline)
            seg = np.diff(poly, axis=0)
            steps = np.maximum(1, np.ceil(np.hypot(*seg.T) / (r.grid.resolution / 8)).astype(int))
            pts = np.concatenate([poly[i] + np.linspace(0, 1, steps[i], endpoint=False)[:, None] * seg[i]
                                  for i in range(len(seg))] + [poly[-1:]])
            iy, ix = r.grid.index_of(pts[:, 0], pts[:, 1])
            assert free[iy, ix].all()
            planned += 1
    assert planned >= 8


def test_depot_keeps_the_obstacles_above_the_default_area_and_no_speck(built):
    d, occ, r = built("depot")
    h = occ.grid.resolution
    comp, n = ndimage.label(occ.occupied, structure=CROSS)
    sizes = np.bincount(comp.ravel(), minlength=n + 1)
    edge = set(np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]]).tolist())
    default_area = GvdParams().min_obstacle_area
    assert default_area is None  # the default follows the resolution: 2 x 2 cells
    interior_big = [k for k in range(1, n + 1) if k not in edge and sizes[k] * h * h > 4 * h * h * (1 + 1e-9)]
    assert r.segmentation.n_obstacles == len(interior_big)
    seg_comp, m = ndimage.label(r.segmentation.labels != 0, structure=CROSS)
    assert np.bincount(seg_comp.ravel())[1:].min() > 4  # no speck survives
    cleaning = r.summary()["occupancy_cleaning"]
    assert cleaning["specks_removed"] == int(sum(1 for k in range(1, n + 1) if sizes[k] <= 4))
    assert cleaning["min_obstacle_area_m2"] == pytest.approx(4 * h * h)
    assert r.summary()["parameters"]["min_obstacle_area"] is None


def test_min_obstacle_area_zero_keeps_every_speck(built):
    _, occ, r = built("depot", min_obstacle_area=0.0)
    assert np.array_equal(r.segmentation.labels != 0, occ.occupied)
    assert r.summary()["occupancy_cleaning"]["specks_removed"] == 0


@pytest.mark.parametrize("radius", [0.1, 0.2])
def test_robot_radius_keeps_only_edges_it_fits_along(built, radius):
    _, _, r = built("depot", robot_radius=radius)
    assert r.summary()["parameters"]["robot_radius"] == radius
    tm = TopoMap.from_result(r)
    assert tm.graph.number_of_edges() > 0
    assert all(e["min_clearance"] >= radius for _, _, e in tm.graph.edges(data=True))
    assert tm.graph.graph["robot_radius"] == radius
    full = TopoMap.from_result(built("depot")[2])
    narrow = [e for _, _, e in full.graph.edges(data=True) if e["min_clearance"] < radius]
    assert narrow  # the radius did drop something


def test_restrict_clearance_keeps_the_normal_form_and_lists_every_cell(built):
    _, _, r = built("movingai-ost003d")
    g = TopoMap.from_result(r).graph
    cut = restrict_clearance(g, 0.12)
    assert all(e["min_clearance"] >= 0.12 for _, _, e in cut.edges(data=True))
    assert all(cut.degree(n) != 2 or any(u == v for u, v in cut.edges(n)) for n in cut)  # no plain degree-2 node
    before = sorted(graph_cells(g, include_pruned=True))
    after = sorted(graph_cells(cut, include_pruned=True))
    assert before == after  # every cell still listed exactly once: kept, or among pruned_cells
    assert restrict_clearance(g, 0.0).number_of_edges() == g.number_of_edges()
    with pytest.raises(ParameterError, match="robot_radius"):
        restrict_clearance(g, -1.0)


def test_planning_with_a_robot_radius_keeps_the_robot_clear(built):
    radius = 0.15
    _, _, r = built("depot", robot_radius=radius)
    tm = TopoMap.from_result(r)
    assert tm.robot_radius == radius
    h = r.grid.resolution
    pad = np.pad(r.segmentation.labels != 0, 1, constant_values=True)
    clearance = ndimage.distance_transform_edt(~pad)[1:-1, 1:-1] * h - h / 2  # to the occupied squares, lower bound
    fits = clearance >= radius + h
    comp, _ = ndimage.label(fits, structure=CROSS)
    sizes = np.bincount(comp.ravel())
    sizes[0] = 0
    cells = np.argwhere(comp == np.argmax(sizes))
    rng = np.random.default_rng(5)
    xc, yc = r.grid.x_centers, r.grid.y_centers
    for _ in range(10):
        (ay, ax), (by, bx) = cells[rng.choice(len(cells), 2, replace=False)]
        path = tm.plan((xc[ax], yc[ay]), (xc[bx], yc[by])).paths[0]
        assert path.min_clearance >= radius - h  # centres at >= r, joined by steps of at most a diagonal
    iy, ix = np.argwhere((clearance < radius - h) & (r.segmentation.labels == 0))[0]
    with pytest.raises(PlanningError, match="robot radius"):
        tm.plan((xc[ix], yc[iy]), (xc[cells[0][1]], yc[cells[0][0]]))
