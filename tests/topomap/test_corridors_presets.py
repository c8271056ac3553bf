"""Swarm builds on the presets: the corridors roadmap only adds branches to the paper's GVD."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from swarmtopo.domain import load_domain
from swarmtopo.gvd import GvdParams, betti_numbers
from swarmtopo.pipeline import BuildParams, build_map
from swarmtopo.swarm import SimulationParams, simulate
from swarmtopo.topomap import TopoMap, cycle_rank, graph_cells


@pytest.mark.parametrize("name", ["arena", "square-3"])
def test_corridors_keep_every_gvd_edge_and_the_topology(name):
    d = load_domain(name)
    log = simulate(d, SimulationParams(n_robots=50, duration=160.0), rng=1)
    gvd, cor = (build_map(log, d, BuildParams(resolution=0.02, gvd=GvdParams(roadmap=r))) for r in ("gvd", "corridors"))
    assert np.array_equal(gvd.segmentation.labels, cor.segmentation.labels)
    assert np.array_equal(gvd.p_free, cor.p_free)
    assert betti_numbers(cor.agvd.mask) == betti_numbers(gvd.agvd.mask)
    tg, tc = TopoMap.from_result(gvd), TopoMap.from_result(cor)
    assert cycle_rank(tc.graph) == cycle_rank(tg.graph)
    kept = np.zeros(gvd.agvd.mask.shape, dtype=bool)
    for y, x in graph_cells(tg.graph):  # the paper's roadmap once its corner spurs are pruned
        kept[y, x] = True
    to_corridors = ndimage.distance_transform_edt(~cor.agvd.mask)[kept]
    assert to_corridors.max() <= 1.5  # every GVD edge is still there, to within a diagonal step
    assert not (cor.agvd.mask & (cor.segmentation.state != 0)).any()


def test_paper_score_builds_keep_the_paper_gvd():
    d = load_domain("square-1")
    log = simulate(d, SimulationParams(n_robots=20, duration=60.0), rng=2)
    a = build_map(log, d, BuildParams(resolution=0.04, score="paper", gvd=GvdParams(roadmap="gvd")))
    b = build_map(log, d, BuildParams(resolution=0.04, score="paper"))
    assert np.array_equal(a.agvd.mask, b.agvd.mask)
    assert np.array_equal(a.agvd.labels, b.agvd.labels)
