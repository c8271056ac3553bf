"""The phases of a build: the evidence score with its confidence, and the paper's pipeline.

Each phase is a plain function of explicit data, so that each can be tested alone;
:func:`~swarmtopo.pipeline.build_map` runs them in order under its stage timer.

``score="evidence"``:

1. :func:`evidence_probability`: per-robot-group score tiles and their sum rescaled as the
   paper rescales (``p_free``); :func:`map_coverage`, the coverage map; both of the records of
   :func:`scored_log` (the log's own, or its path segments with ``kernel="segment"``);
2. :func:`evidence_topology`: the barcode of ``p_free`` with the cells of every bar;
3. :func:`evidence_bootstrap`: the bootstrap over robot groups (``sigma_p``, each feature's
   ``q``) and the significant features;
4. :func:`evidence_segmentation`: the explored significant features grown to their edges (the
   keep-out shapes, and with :func:`shape_blur` the best-estimate shapes), the
   walls, and the unknown cells (three-state map), among them the candidate holes that were not
   counted (:func:`candidate_holes`), so that the roadmap keeps out of them;
   :func:`evidence_hidden`: the free cells where an obstacle of the smallest width may hide
   uncounted, added to those candidates (:func:`~swarmtopo.segmentation.with_candidates`);
5. :func:`evidence_assessment`: the count's distribution and confidence, the verdict, and each
   obstacle's confidence;
6. the AGVD with the unknown cells blocked, keeping only the cells whose clearance lower bound
   is positive (:func:`~swarmtopo.gvd.keep_clear` by ``sigma_eff``; in :mod:`._build`).

``score="paper"``: :func:`paper_probability` (Eq. 2 over all records), then the barcode, the
threshold segmentation at ``alpha_opt`` and the AGVD exactly as the paper builds them;
:func:`map_coverage` is computed as well (it changes none of the maps) and the assessment is
:func:`not_assessed`.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from ..confidence import (
    FWHM_PER_SIGMA,
    FeatureBootstrap,
    HiddenObstacles,
    bootstrap_features,
    detection_power,
    evidence_from_segmentation,
    hidden_obstacles,
    verdict,
)
from ..grid import Grid
from ..logs import RobotLog
from ..probability import (
    Coverage,
    ProbabilityMap,
    ScoreTiles,
    blur_sigma,
    coverage_map,
    path_segments,
    probability_map,
    rescale_score,
    robot_score_tiles,
)
from ..segmentation import Segmentation, segment_features
from ..topology import Barcode, persistent_homology
from ._params import BuildParams
from ._result import Assessment, ObstacleReport, obstacle_reports

__all__ = ["NOT_ASSESSED", "candidate_holes", "evidence_assessment", "evidence_bootstrap", "evidence_hidden",
           "evidence_probability", "evidence_segmentation", "evidence_topology", "log_duration", "map_coverage",
           "not_assessed", "paper_probability", "scored_log", "shape_blur", "tiles_probability"]

#: The reason given by builds without a confidence model.
NOT_ASSESSED = {
    "paper": "the paper's score (--score paper) has no confidence model: every H1 arrow at delta_max is "
             "counted; use --score evidence for a confidence and a verdict",
    "occupancy": "built from an exact occupancy grid: nothing to assess",
}


def scored_log(log: RobotLog, params: BuildParams) -> RobotLog:
    """The records the evidence score integrates: `log` itself (``params.kernel == "point"``), or
    its path-segment records (``"segment"``, the evidence score's default,
    :func:`~swarmtopo.probability.path_segments`), with the same metadata; the coverage and the
    bootstrap use the same records."""
    prob = params.probability
    if params.kernel == "point" or len(log) == 0:
        return log
    seg = path_segments(log.mean, log.cov, log.robot, log.t, max_gap_s=prob.segment_max_gap_s)
    return RobotLog(seg.robot, seg.t, seg.mean, seg.cov, None, log.metadata)


def evidence_probability(log: RobotLog, grid: Grid, params: BuildParams) -> tuple[ScoreTiles, ProbabilityMap]:
    """Phase 1: the score tiles of the robot groups and the probability map of their sum."""
    prob = params.probability
    tiles = robot_score_tiles(log.mean, log.cov, log.robot, grid, support_sigmas=prob.support_sigmas,
                              truncate=prob.truncate)
    return tiles, tiles_probability(tiles, grid, params, len(log))


def tiles_probability(tiles: ScoreTiles, grid: Grid, params: BuildParams, n_samples: int) -> ProbabilityMap:
    """The probability map of the tiles' sum.

    ``p_free`` is the paper's rescaling (:func:`~swarmtopo.probability.rescale_score`) of
    ``tiles.total()``, which equals the Eq. 2 score of all records to about 1e-12.
    """
    prob = params.probability
    score = tiles.total()
    p_free, scale = rescale_score(score, method=prob.rescale, C=prob.C, quantile=prob.quantile)
    for a in (score, p_free):
        a.flags.writeable = False
    return ProbabilityMap(p_free=p_free, score=score, grid=grid, rescale=prob.rescale, C=prob.C, scale=scale,
                          n_samples=n_samples)


def map_coverage(log: RobotLog, pmap: ProbabilityMap) -> Coverage:
    """The coverage of every cell of the map (both scores; :func:`~swarmtopo.probability.coverage_map`)."""
    return coverage_map(pmap.score, log.mean, log.cov, log.robot, log.t, pmap.grid)


def paper_probability(log: RobotLog, grid: Grid, params: BuildParams) -> ProbabilityMap:
    """The paper's probability map (Eq. 2 over all records, then the rescaling)."""
    prob = params.probability
    return probability_map(log.mean, log.cov, grid, rescale=prob.rescale, C=prob.C, quantile=prob.quantile,
                           support_sigmas=prob.support_sigmas, truncate=prob.truncate)


def evidence_topology(p_free: np.ndarray, params: BuildParams) -> Barcode:
    """Phase 2: the barcode of `p_free`, with the birth and death cells of every bar."""
    topo = params.topology
    return persistent_homology(p_free, delta_min=topo.delta_min, delta_max=topo.delta_max, backend=topo.backend,
                               locations=True)


def evidence_bootstrap(tiles: ScoreTiles, pmap: ProbabilityMap, barcode: Barcode, coverage: Coverage,
                       params: BuildParams) -> FeatureBootstrap:
    """Phase 3: the bootstrap over robot groups; ``FeatureBootstrap.features`` are the H1 features
    with their significance (persistence above ``pi*``)."""
    prob = params.probability
    # the resamples run on as many threads as the numba kernels (the result does not depend on it)
    return bootstrap_features(tiles, pmap.p_free, barcode, rescale=prob.rescale, quantile=prob.quantile, C=prob.C,
                              sigma_eff_cells=coverage.sigma_eff_m / pmap.grid.resolution, params=params.confidence,
                              n_threads=max(1, int(numba.get_num_threads())))


def candidate_holes(boot: FeatureBootstrap, delta_max: float, risk: float) -> tuple[int, ...]:
    """The features the roadmap must keep out of although they are not counted.

    Every candidate (``q > Q_MIN``: it can change the count) that is an obstacle with
    probability ``q >= risk`` (``ConfidenceParams.risk``) and is neither significant nor
    a non-significant arrow (those are unknown space already, see
    :func:`~swarmtopo.segmentation.segment_features`).
    """
    if risk >= 1.0:  # blocks none, not even a hole of q = 1.0
        return ()
    feats = boot.features
    return tuple(j for j in boot.candidates()
                 if boot.q[j] >= risk and not feats[j].significant and float(feats[j].death_clipped) < delta_max)


def evidence_segmentation(pmap: ProbabilityMap, boot: FeatureBootstrap, coverage: Coverage,
                          params: BuildParams, *, shape_sigma_m: float | None = None) -> Segmentation:
    """Phase 4: the three-state segmentation of the significant features (explored, grown), with
    the :func:`candidate_holes` grown as obstacles are and made unknown; with `shape_sigma_m`
    (:func:`shape_blur`) the best-estimate shapes as well (``Segmentation.estimate``)."""
    topo = params.topology
    return segment_features(pmap.p_free, boot.features, score=pmap.score, coverage=coverage.coverage,
                            sigma_eff_m=coverage.sigma_eff_m, grid=pmap.grid, level=params.confidence.level,
                            delta_min=topo.delta_min, delta_max=topo.delta_max,
                            candidates=candidate_holes(boot, topo.delta_max, params.confidence.risk),
                            shape_sigma_m=shape_sigma_m)


def shape_blur(log: RobotLog, records: RobotLog, grid: Grid) -> float | None:
    """The blur of the true edges in the score, for the best-estimate shapes: the log's own
    records' (:func:`~swarmtopo.probability.blur_sigma`) when the score integrates path segments
    (`records` is not `log`: a segment's spread along the path follows the robot, it does not
    blur its edge); else None (the keep-out shapes are the estimate)."""
    if records is log or len(log) == 0:
        return None
    return blur_sigma(log.cov, grid.resolution)


def evidence_hidden(pmap: ProbabilityMap, boot: FeatureBootstrap, seg: Segmentation, coverage: Coverage,
                    params: BuildParams) -> HiddenObstacles | None:
    """Phase 4b: :func:`~swarmtopo.confidence.hidden_obstacles` over the free cells of `seg`
    (``state`` 0), with the map's noise and count threshold and the roadmap's risk; None when the
    score is all zero (``pmap.scale == 0``: there is nothing to test against)."""
    if pmap.scale <= 0:
        return None
    cp, topo = params.confidence, params.topology
    return hidden_obstacles(pmap.score, seg.state == 0, seg.state == 1, resolution=pmap.grid.resolution,
                            sigma_eff_m=coverage.sigma_eff_m, width_m=cp.smallest_obstacle_m, scale=pmap.scale,
                            C=pmap.C, sigma_p=boot.sigma_p, pi_star=boot.pi_star, confidence=cp.confidence,
                            risk=cp.risk, delta_min=topo.delta_min, delta_max=topo.delta_max,
                            thickness_m=cp.thinnest_obstacle_m)


def log_duration(log: RobotLog) -> float | None:
    """The log's duration in seconds: the simulated ``duration`` of its metadata, else the time
    its records span; None when neither is positive."""
    given = (log.metadata.get("parameters") or {}).get("duration") if isinstance(log.metadata, dict) else None
    if isinstance(given, (int, float)) and not isinstance(given, bool) and np.isfinite(given) and given > 0:
        return float(given)
    span = float(np.max(log.t) - np.min(log.t)) if len(log) else 0.0
    return span if span > 0 else None


def evidence_assessment(boot: FeatureBootstrap, seg: Segmentation, coverage: Coverage, pmap: ProbabilityMap,
                        params: BuildParams, *, duration_s: float | None,
                        hidden: HiddenObstacles | None = None) -> Assessment:
    """Phase 5: the count's distribution and confidence, the verdict, and each obstacle's confidence.

    Each obstacle takes the ``q`` of its own feature (``Segmentation.feature_index``); the other
    candidates are placed by their death cells (:func:`~swarmtopo.confidence.evidence_from_maps`);
    the unknown regions are the segmentation's. The advice names the extra time each poorly
    covered region needs, from `duration_s` (:func:`log_duration`). The verdict also asks whether
    an obstacle of ``smallest_obstacle_m`` would have been counted
    (:func:`~swarmtopo.confidence.detection_power` over the free cells covered at ``level``).
    `hidden` (:func:`evidence_hidden`, made from `seg` before its cells are added to the
    candidates) is reported under ``hidden_obstacle_*`` and, when it marks cells, in the reason.
    """
    grid = pmap.grid
    cp, topo = params.confidence, params.topology
    evidence = evidence_from_segmentation(boot, seg, grid)
    blur = FWHM_PER_SIGMA * coverage.sigma_eff_m
    explored_free = (seg.state == 0) & (coverage.coverage >= cp.level)
    detection = detection_power(pmap.score, explored_free, scale=pmap.scale, C=pmap.C,
                                sigma_eff_m=coverage.sigma_eff_m, width_m=cp.smallest_obstacle_m,
                                sigma_p=boot.sigma_p, pi_star=boot.pi_star, delta_min=topo.delta_min,
                                delta_max=topo.delta_max, thickness_m=cp.thinnest_obstacle_m) if pmap.scale > 0 else None
    power = None if detection is None else detection.power
    v = verdict(evidence, seg.unknown_regions, duration_s=duration_s, params=cp, sigma_p=boot.sigma_p,
                blur_fwhm_m=blur, detection=power)
    best = np.bincount(np.maximum(seg.estimate, 0).ravel(), minlength=seg.n_obstacles + 1) * grid.resolution ** 2
    obstacles = tuple(ObstacleReport(o.label, o.centroid, o.area_m2, float(o.q), float(best[o.label]))
                      for o in v.obstacles)
    model: dict[str, Any] = {
        "sigma_p": boot.sigma_p,
        "persistence_threshold": boot.pi_star,
        "sigma_eff_m": coverage.sigma_eff_m,
        "blur_fwhm_m": blur,
        "smallest_obstacle_m": params.confidence.smallest_obstacle_m,
        "smallest_obstacle_detection": power,
        "coverage_scale_m": coverage.scale_m,
        "n_bootstrap": boot.n_bootstrap,
        "level": params.confidence.level,
        "n_candidates": len(boot.candidates()),
        "roadmap_risk": params.confidence.risk,
        "candidate_holes_m2": float(np.count_nonzero(seg.candidates)) * grid.resolution ** 2,
        "hidden_obstacle_m2": 0.0 if hidden is None else hidden.area_m2(grid.resolution),
        "hidden_obstacle_ratio": None if hidden is None else hidden.rho,
        "hidden_obstacle_threshold": None if hidden is None or hidden.tested == 0 else hidden.threshold,
        "thinnest_obstacle_m": cp.thinnest_obstacle_m,
        "hidden_bar_ratio": None if hidden is None or not np.isfinite(hidden.bar_rho) else hidden.bar_rho,
    }
    reason = v.reason
    if hidden is not None and (hidden.centres or hidden.bar_centres):
        free_m2 = float(np.count_nonzero(seg.state == 0)) * grid.resolution ** 2
        reason += (f"; the roadmap keeps out of {model['hidden_obstacle_m2']:.3g} m^2 "
                   f"({100.0 * model['hidden_obstacle_m2'] / free_m2:.0f} % of the free space), where an obstacle of "
                   f"{cp.obstacle_text} could be hidden without being counted")
    return Assessment(v.distribution, v.confidence, v.verdict, reason, v.advice, obstacles,
                      tuple(u.to_dict() for u in seg.unknown_regions), model)


def not_assessed(labels: np.ndarray, grid: Grid, source: str) -> Assessment:
    """The assessment of a build without a confidence model (``"paper"`` or ``"occupancy"``)."""
    obstacles = obstacle_reports(labels, grid)
    return Assessment({}, None, "not assessed", NOT_ASSESSED[source], "", obstacles)
