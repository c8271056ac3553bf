"""The builds end to end: :func:`build_map` (from a robot log) and :func:`build_from_occupancy`."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..domain import Domain, OccupancyGrid, domain_grid, rasterize
from ..grid import Grid
from ..gvd import wave_propagation
from ..logs import RobotLog
from ..segmentation import segment_obstacles, segment_occupancy
from ..topology import persistent_homology
from ._evidence import (
    evidence_assessment,
    evidence_bootstrap,
    evidence_probability,
    evidence_segmentation,
    evidence_topology,
    log_duration,
    map_coverage,
    not_assessed,
    paper_probability,
)
from ._params import BuildParams
from ._result import MapResult

__all__ = ["Progress", "build_from_occupancy", "build_map", "occupancy_for"]

Progress = Callable[[str, int, int], None]


class _Stages:
    """Runs the stages of one build in order: reports progress before each and times each."""

    def __init__(self, progress: Progress | None, n: int) -> None:
        self.progress, self.n, self.i = progress, n, 0
        self.timings: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str, key: str) -> Iterator[None]:
        """Report stage `name`, then time the block under ``timings[key]``."""
        t0 = time.perf_counter()
        if self.progress is not None:
            self.progress(name, self.i, self.n)
        self.i += 1
        yield
        self.timings[key] = time.perf_counter() - t0


def build_map(log: RobotLog, domain: Domain, params: BuildParams | None = None, *,
              progress: Progress | None = None) -> MapResult:
    """Build the topological map of `domain` from a robot log (paper Sec. IV-A).

    Parameters
    ----------
    log : RobotLog
        The robots' position estimates (means and covariances).
    domain : Domain
        The known domain boundary; its rasterisation grid is the map's grid.
    params : BuildParams, optional
        Default ``BuildParams()`` (``score="evidence"``). ``score="paper"`` runs the paper's
        pipeline exactly (the same maps as :func:`~swarmtopo.probability.probability_map`,
        :func:`~swarmtopo.topology.persistent_homology`,
        :func:`~swarmtopo.segmentation.segment_obstacles` and
        :func:`~swarmtopo.gvd.wave_propagation` called in turn).
    progress : callable, optional
        ``progress(stage_name, stage_index, n_stages)`` before each stage.

    Returns
    -------
    MapResult
        With ``coverage``, ``state`` and ``assessment`` for both scores.
    """
    params = BuildParams() if params is None else params
    grid = domain_grid(domain, params.resolution)
    extra: dict[str, Any] = {"log": {"records": len(log), "robots": log.n_robots, "metadata": log.metadata}}
    if params.score == "paper":
        return _paper_build(log, domain, grid, params, _Stages(progress, 5), extra)
    return _evidence_build(log, domain, grid, params, _Stages(progress, 6), extra)


def _paper_build(log: RobotLog, domain: Domain, grid: Grid, params: BuildParams, stages: _Stages,
                 extra: dict[str, Any]) -> MapResult:
    """The paper's pipeline: Eq. 2, the H1 arrows, the threshold segmentation, the AGVD; then the coverage."""
    topo = params.topology
    with stages.stage("probability map", "probability_map"):
        pmap = paper_probability(log, grid, params)
    with stages.stage("persistent homology", "persistent_homology"):
        barcode = persistent_homology(pmap.p_free, delta_min=topo.delta_min, delta_max=topo.delta_max,
                                      backend=topo.backend)
    with stages.stage("segmentation", "segmentation"):
        seg = segment_obstacles(pmap.p_free, alpha=barcode.alpha_opt, n_obstacles=barcode.n_obstacles)
    with stages.stage("wave propagation", "wave_propagation"):
        agvd = wave_propagation(seg.labels, seg.boundary, grid, method=params.gvd.method)
    with stages.stage("coverage", "coverage"):
        cov = map_coverage(log, pmap)
    assessment = not_assessed(seg.labels, grid, "paper")
    return MapResult(grid, pmap.p_free, seg, agvd, barcode, pmap, params, stages.timings, "log", domain, extra,
                     coverage=cov.coverage, state=seg.state, assessment=assessment)


def _evidence_build(log: RobotLog, domain: Domain, grid: Grid, params: BuildParams, stages: _Stages,
                    extra: dict[str, Any]) -> MapResult:
    """The evidence build: tiles, coverage, located barcode, bootstrap, three-state segmentation,
    verdict, and the AGVD that keeps out of unknown space."""
    with stages.stage("probability map", "probability_map"):
        tiles, pmap = evidence_probability(log, grid, params)
    with stages.stage("coverage", "coverage"):
        cov = map_coverage(log, pmap)
    with stages.stage("persistent homology", "persistent_homology"):
        barcode = evidence_topology(pmap.p_free, params)
    with stages.stage("confidence", "confidence"):
        boot = evidence_bootstrap(tiles, pmap, barcode, cov, params)
    with stages.stage("segmentation", "segmentation"):
        seg = evidence_segmentation(pmap, boot.features, cov, params)
        assessment = evidence_assessment(boot, seg, cov, grid, params, duration_s=log_duration(log))
    with stages.stage("wave propagation", "wave_propagation"):
        agvd = wave_propagation(seg.labels, seg.boundary, grid, method=params.gvd.method, unknown=seg.unknown)
    return MapResult(grid, pmap.p_free, seg, agvd, barcode, pmap, params, stages.timings, "log", domain, extra,
                     coverage=cov.coverage, state=seg.state, assessment=assessment,
                     clearance_margin_m=cov.sigma_eff_m)


def build_from_occupancy(occupancy: OccupancyGrid, params: BuildParams | None = None, *,
                         domain: Domain | None = None) -> MapResult:
    """Build the AGVD straight from an exact occupancy grid (stages 1 and 2 are skipped).

    ``p_free`` is 1 on free cells and 0 on occupied cells; the obstacles are the occupied
    4-connected components that do not touch the grid boundary. The map is exact: coverage 1
    everywhere, no unknown cells, verdict ``"not assessed"``.
    """
    params = BuildParams() if params is None else params
    p_free = np.where(occupancy.occupied, 0.0, 1.0)
    stages = _Stages(None, 2)
    with stages.stage("segmentation", "segmentation"):
        seg = segment_occupancy(occupancy.occupied)
    with stages.stage("wave propagation", "wave_propagation"):
        agvd = wave_propagation(seg.labels, seg.boundary, occupancy.grid, method=params.gvd.method)
    return MapResult(occupancy.grid, p_free, seg, agvd, None, None, params, stages.timings, "occupancy", domain, {},
                     coverage=np.ones(p_free.shape), state=seg.state,
                     assessment=not_assessed(seg.labels, occupancy.grid, "occupancy"))


def occupancy_for(domain: Domain, resolution: float | None) -> OccupancyGrid:
    """The exact occupancy grid of `domain` (its own pixels for a map_server map by default)."""
    return rasterize(domain, resolution)
