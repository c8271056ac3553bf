"""Property tests (hypothesis): graph invariants and planning on random polygon and disc domains.

The domains are rasterised and built with :func:`swarmtopo.pipeline.build_from_occupancy` (the
``--occupancy`` path). Obstacles may overlap each other or touch the walls; the segmentation then
merges them or makes them wall-attached, and N_O is whatever it finds.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmtopo import TopoMap
from swarmtopo.domain import Circle, Domain, Polygon, rasterize
from swarmtopo.errors import PlanningError
from swarmtopo.gvd import betti_numbers
from swarmtopo.pipeline import build_from_occupancy
from swarmtopo.topomap import build_graph, cycle_rank, graph_cells, prune

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@st.composite
def domains(draw):
    width = draw(st.floats(1.0, 2.0))
    height = draw(st.floats(1.0, 2.0))
    obstacles = []
    for _ in range(draw(st.integers(0, 5))):
        cx = draw(st.floats(0.1 * width, 0.9 * width))
        cy = draw(st.floats(0.1 * height, 0.9 * height))
        r = draw(st.floats(0.06, 0.25))
        if draw(st.booleans()):
            obstacles.append(Circle(cx, cy, r))
        else:  # a star-shaped (hence simple) polygon around (cx, cy)
            n = draw(st.integers(3, 7))
            base = np.sort(np.array(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n, unique=True))))
            radii = draw(st.lists(st.floats(0.3 * r, r), min_size=n, max_size=n))
            verts = tuple((cx + rr * math.cos(a), cy + rr * math.sin(a)) for a, rr in zip(base, radii))
            if shapely.Polygon(verts).is_valid and shapely.Polygon(verts).area > 1e-3:
                obstacles.append(Polygon(verts))
    h = max(width, height) / 45
    return Domain("random", width, height, obstacles=tuple(obstacles)), h


def _invariants(g: nx.MultiGraph, mask: np.ndarray, n_obstacles: int) -> None:
    b0, b1 = betti_numbers(mask)
    assert b1 == n_obstacles
    assert cycle_rank(g) == n_obstacles
    assert nx.number_connected_components(g) == b0
    cells = graph_cells(g, include_pruned=True)
    assert len(cells) == len(set(cells))
    assert set(cells) == {tuple(c) for c in np.argwhere(mask).tolist()}
    for w in g.nodes:
        if g.degree(w) == 2:
            assert g.has_edge(w, w)


@SETTINGS
@given(domains())
def test_graph_invariants_on_random_domains(case):
    domain, h = case
    r = build_from_occupancy(rasterize(domain, h), domain=domain)
    g = build_graph(r.agvd.mask, r.segmentation.labels, r.grid)
    _invariants(g, r.agvd.mask, r.n_obstacles)
    _invariants(prune(g), r.agvd.mask, r.n_obstacles)
    _invariants(prune(g, min_length=0.3), r.agvd.mask, r.n_obstacles)


@SETTINGS
@given(domains(), st.integers(0, 2**31 - 1))
def test_planned_paths_are_collision_free_on_random_domains(case, seed):
    domain, h = case
    r = build_from_occupancy(rasterize(domain, h), domain=domain)
    tm = TopoMap.from_result(r)
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = domain.bounds
    pts = [p for p in rng.uniform([xmin, ymin], [xmax, ymax], size=(40, 2)) if tm.clearance.at(*p) > 0][:2]
    if len(pts) < 2:
        return
    iy, ix = np.nonzero(tm.obstacles != 0)
    xe, ye = tm.grid.x_edges, tm.grid.y_edges
    occupied = shapely.union_all(list(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1])))
    try:
        res = tm.plan(pts[0], pts[1], k=2)
    except PlanningError as err:
        assert "unreachable" in str(err) or "no roadmap cell" in str(err)
        return
    for path in res.paths:
        line = shapely.linestrings(path.polyline)
        assert shapely.box(xmin, ymin, xmax, ymax).contains(line)
        assert occupied.is_empty or shapely.distance(line, occupied) > 0
        assert path.min_clearance > 0
    assert len({p.signature for p in res.paths}) == len(res.paths)
