"""The builds end to end: :func:`build_map` (from a robot log) and :func:`build_from_occupancy`."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..domain import Domain, OccupancyGrid, domain_grid, rasterize
from ..domain._clean import clean_occupancy
from ..grid import Grid
from ..gvd import keep_clear, wave_propagation
from ..gvd._params import default_min_obstacle_area
from ..logs import RobotLog
from ..probability import ScoreTiles
from ..segmentation import segment_obstacles, segment_occupancy, with_candidates
from ..topology import persistent_homology
from ._evidence import (
    evidence_assessment,
    evidence_bootstrap,
    evidence_hidden,
    evidence_probability,
    evidence_segmentation,
    evidence_topology,
    log_duration,
    map_coverage,
    not_assessed,
    paper_probability,
    scored_log,
    shape_blur,
    tiles_probability,
)
from ._jit import JitClock
from ._outside import check_outside
from ._params import BuildParams
from ._result import MapResult
from ._warnings import with_warnings

__all__ = ["Progress", "build_from_occupancy", "build_map", "build_stages", "occupancy_for"]

Progress = Callable[[str, int, int], None]


class _Stages:
    """Runs the stages of one build in order: reports progress before each and times each.

    The time numba spends compiling its kernels or loading them from the cache (a cold cache
    after an install costs 20-30 s) is left out of ``timings`` and summed in ``compile_s``,
    which is also written to `extra` (the summary's ``compile_s``) when given.
    """

    def __init__(self, progress: Progress | None, n: int, extra: dict[str, Any] | None = None) -> None:
        self.progress, self.n, self.i = progress, n, 0
        self.timings: dict[str, float] = {}
        self.compile_s, self.extra, self._clock = 0.0, extra, JitClock()

    @contextmanager
    def stage(self, name: str, key: str) -> Iterator[None]:
        """Report stage `name`, then time the block under ``timings[key]`` (without numba's compiler)."""
        t0 = time.perf_counter()
        if self.progress is not None:
            self.progress(name, self.i, self.n)
        self.i += 1
        jit0 = self._clock.seconds
        with self._clock:
            yield
        jit = self._clock.seconds - jit0
        self.timings[key] = time.perf_counter() - t0 - jit
        self.compile_s += jit
        if self.extra is not None:
            self.extra["compile_s"] = round(self.compile_s, 6)


def build_map(log: RobotLog, domain: Domain, params: BuildParams | None = None, *,
              progress: Progress | None = None, clip_outside: bool = False) -> MapResult:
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
    clip_outside : bool, optional
        Keep estimates more than a few sigma outside the domain (with a warning line and their
        count) instead of refusing the log (:func:`~swarmtopo.pipeline._outside.check_outside`).

    Returns
    -------
    MapResult
        With ``coverage``, ``state`` and ``assessment`` for both scores.

    Raises
    ------
    LogFormatError
        When estimates lie far outside the domain and `clip_outside` is False.
    """
    clipped = check_outside(log, domain, clip_outside=clip_outside)  # input gate: estimates far outside
    params = BuildParams() if params is None else params
    return build_stages(log, domain, domain_grid(domain, params.resolution), params, progress=progress,
                        clipped=clipped)


def build_stages(log: RobotLog, domain: Domain, grid: Grid, params: BuildParams, *,
                 progress: Progress | None = None, tiles: ScoreTiles | None = None, tiles_s: float = 0.0,
                 clipped: tuple[str, ...] = ()) -> MapResult:
    """The stages of :func:`build_map` after its input gate, then the build's warnings.

    Parameters
    ----------
    log, domain, params, progress
        As :func:`build_map`; `grid` is ``domain_grid(domain, params.resolution)``.
    tiles : ScoreTiles, optional
        The score tiles of `log`'s records on `grid`, made elsewhere (the incremental map, Dask):
        the probability map is then the rescaled ``tiles.total()``. With the tiles of
        :func:`~swarmtopo.probability.robot_score_tiles` (of :func:`~swarmtopo.pipeline._evidence.scored_log`'s
        records for the evidence score) the result is bitwise :func:`build_map`'s;
        with ``score="paper"`` it equals it to about 1e-15 relative (the tiles' sum instead of one
        running sum). `tiles_s` (seconds spent making them) is added to the ``probability_map`` timing.
    clipped : tuple of str
        The outside-domain gate's warning lines, put before the build's own warnings.
    """
    extra: dict[str, Any] = {"log": {"records": len(log), "robots": log.n_robots, "metadata": log.metadata}}
    if params.score == "paper":
        stages = _Stages(progress, 5, extra)
        result = _paper_build(log, domain, grid, params, stages, extra, tiles)
    else:
        stages = _Stages(progress, 6, extra)
        result = _evidence_build(log, domain, grid, params, stages, extra, tiles)
    stages.timings["probability_map"] += tiles_s
    result = dataclasses.replace(result, warnings=result.warnings + clipped) if clipped else result
    return with_warnings(result, log, domain)  # MapResult.warnings: mismatches and thin data


def _paper_build(log: RobotLog, domain: Domain, grid: Grid, params: BuildParams, stages: _Stages,
                 extra: dict[str, Any], tiles: ScoreTiles | None) -> MapResult:
    """The paper's pipeline: Eq. 2, the H1 arrows, the threshold segmentation, the AGVD; then the coverage."""
    topo = params.topology
    with stages.stage("probability map", "probability_map"):
        pmap = (paper_probability(log, grid, params) if tiles is None
                else tiles_probability(tiles, grid, params, len(log)))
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
                    extra: dict[str, Any], tiles: ScoreTiles | None) -> MapResult:
    """The evidence build: tiles, coverage, located barcode, bootstrap, three-state segmentation,
    hidden-obstacle scan, verdict, and the AGVD that keeps out of unknown space and whose every
    cell keeps a positive clearance lower bound (:func:`~swarmtopo.gvd.keep_clear` by ``sigma_eff``)."""
    with stages.stage("probability map", "probability_map"):
        records = scored_log(log, params)  # the log's own, or its path segments
        if tiles is None:
            tiles, pmap = evidence_probability(records, grid, params)
        else:
            pmap = tiles_probability(tiles, grid, params, len(records))
    with stages.stage("coverage", "coverage"):
        cov = map_coverage(records, pmap)
    with stages.stage("persistent homology", "persistent_homology"):
        barcode = evidence_topology(pmap.p_free, params)
    with stages.stage("confidence", "confidence"):
        boot = evidence_bootstrap(tiles, pmap, barcode, cov, params)
    with stages.stage("segmentation", "segmentation"):
        seg = evidence_segmentation(pmap, boot, cov, params, shape_sigma_m=shape_blur(log, records, grid))
        hidden = evidence_hidden(pmap, boot, seg, cov, params)
        assessment = evidence_assessment(boot, seg, cov, pmap, params, duration_s=log_duration(log), hidden=hidden)
        if hidden is not None:
            seg = with_candidates(seg, hidden.cells)
    with stages.stage("wave propagation", "wave_propagation"):
        agvd = keep_clear(wave_propagation(seg.labels, seg.boundary, grid, method=params.gvd.method,
                                           unknown=seg.unknown, roadmap=params.gvd.roadmap), cov.sigma_eff_m)
    return MapResult(grid, pmap.p_free, seg, agvd, barcode, pmap, params, stages.timings, "log", domain, extra,
                     coverage=cov.coverage, state=seg.state, assessment=assessment,
                     clearance_margin_m=cov.sigma_eff_m)


def build_from_occupancy(occupancy: OccupancyGrid, params: BuildParams | None = None, *,
                         domain: Domain | None = None) -> MapResult:
    """Build the AGVD straight from an exact occupancy grid (stages 1 and 2 are skipped).

    First the specks and tiny free islands below ``params.gvd.min_obstacle_area`` are removed
    (:func:`swarmtopo.domain._clean.clean_occupancy`; default
    :func:`~swarmtopo.gvd._params.default_min_obstacle_area`), recorded in ``summary.json`` under
    ``occupancy_cleaning``. ``p_free`` is 1 on free cells and 0 on occupied cells; the obstacles
    are the occupied 4-connected components that do not touch the grid boundary. The roadmap is
    ``params.gvd.roadmap``. The map is exact: coverage 1 everywhere, no unknown cells, verdict
    ``"not assessed"``.
    """
    params = BuildParams() if params is None else params
    gvd = params.gvd
    extra: dict[str, Any] = {}
    stages = _Stages(None, 2)
    with stages.stage("segmentation", "segmentation"):
        area = gvd.min_obstacle_area
        cleaned = clean_occupancy(occupancy, default_min_obstacle_area(occupancy.grid.resolution) if area is None
                                  else area)
        occupancy = cleaned.occupancy
        extra["occupancy_cleaning"] = cleaned.summary()
        seg = segment_occupancy(occupancy.occupied)
    p_free = np.where(occupancy.occupied, 0.0, 1.0)
    with stages.stage("wave propagation", "wave_propagation"):
        agvd = wave_propagation(seg.labels, seg.boundary, occupancy.grid, method=gvd.method, roadmap=gvd.roadmap)
    return MapResult(occupancy.grid, p_free, seg, agvd, None, None, params, stages.timings, "occupancy", domain, extra,
                     coverage=np.ones(p_free.shape), state=seg.state,
                     assessment=not_assessed(seg.labels, occupancy.grid, "occupancy"))


def occupancy_for(domain: Domain, resolution: float | None) -> OccupancyGrid:
    """The exact occupancy grid of `domain` (its own pixels for a map_server map by default)."""
    return rasterize(domain, resolution)
