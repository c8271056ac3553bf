"""The build end to end with both scores: the summary's trust keys, the three-state map, the paper's maps.

The references are independent of the pipeline: the paper's maps come from the stage functions
called one after the other, an obstacle's centroid and area from its cells in ``maps.npz``, and
the unknown space from the ``state`` map itself.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from swarmtopo.confidence import DISTRIBUTION_MIN, ConfidenceParams
from swarmtopo.domain import domain_grid, load_domain
from swarmtopo.errors import ParameterError
from swarmtopo.gvd import wave_propagation
from swarmtopo.outputs import MAP_ARRAYS, load_maps, load_summary, state_map
from swarmtopo.pipeline import Assessment, BuildParams, build_map, write_outputs
from swarmtopo.probability import ProbabilityParams, path_segments, probability_map
from swarmtopo.segmentation import segment_obstacles
from swarmtopo.swarm import SimulationParams, simulate
from swarmtopo.topology import persistent_homology

RESOLUTION = 0.02
TRUST_KEYS = {
    "n_obstacles_distribution": dict,
    "n_obstacles_confidence": float,
    "verdict": str,
    "reason": str,
    "advice": str,
    "obstacles": list,
    "unknown_regions": list,
}


#: (robots, duration): the paper's swarm, which covers square-1, and a smaller one that leaves
#: unknown space (on seed 4 the centre around the obstacle is unknown).
SWARMS = {"paper-swarm": (50, 160.0), "small-swarm": (30, 100.0)}


@pytest.fixture(scope="module", params=sorted(SWARMS))
def scene(request):
    robots, duration = SWARMS[request.param]
    domain = load_domain("square-1")
    log = simulate(domain, SimulationParams(n_robots=robots, duration=duration), rng=4)
    return domain, log


@pytest.fixture(scope="module")
def evidence(scene, tmp_path_factory):
    domain, log = scene
    params = BuildParams(resolution=RESOLUTION, confidence=ConfidenceParams(n_bootstrap=8))
    result = build_map(log, domain, params)
    out = write_outputs(result, tmp_path_factory.mktemp("evidence"), figures=False)
    return result, load_summary(out), load_maps(out)


@pytest.fixture(scope="module")
def paper(scene, tmp_path_factory):
    domain, log = scene
    result = build_map(log, domain, BuildParams(resolution=RESOLUTION, score="paper"))
    out = write_outputs(result, tmp_path_factory.mktemp("paper"), figures=False)
    return result, load_summary(out), load_maps(out)


def test_summary_has_every_trust_key_with_its_type(evidence):
    _, summary, _ = evidence
    for key, kind in TRUST_KEYS.items():
        assert isinstance(summary[key], kind), (key, summary[key])
    assert summary["verdict"] in ("confident", "uncertain")
    assert summary["parameters"]["score"] == "evidence"
    assert summary["parameters"]["n_bootstrap"] == 8
    for key in ("confidence", "confidence_level", "bootstrap_seed"):
        assert key in summary["parameters"]
    if summary["verdict"] == "uncertain":
        assert summary["reason"] and summary["advice"]
    else:
        assert summary["n_obstacles_confidence"] >= summary["parameters"]["confidence"]


def test_count_distribution_is_a_probability_distribution(evidence):
    _, summary, _ = evidence
    dist = {int(k): v for k, v in summary["n_obstacles_distribution"].items()}
    assert all(str(k) == s for k, s in zip(dist, summary["n_obstacles_distribution"]))
    assert all(k >= 0 and isinstance(v, float) and DISTRIBUTION_MIN <= v <= 1.0 for k, v in dist.items())
    # counts below DISTRIBUTION_MIN are left out; a Poisson-binomial over n candidates has n + 1 counts
    n_candidates = summary["confidence_model"]["n_candidates"]
    dropped = n_candidates + 1 - len(dist)
    total = math.fsum(dist.values())
    assert 1.0 - dropped * DISTRIBUTION_MIN - 1e-9 <= total <= 1.0 + 1e-9
    n = summary["n_obstacles"]
    assert summary["n_obstacles_confidence"] == pytest.approx(dist.get(n, 0.0), abs=DISTRIBUTION_MIN)
    assert 0.0 <= summary["n_obstacles_confidence"] <= 1.0


def test_obstacles_match_their_cells(evidence):
    result, summary, maps = evidence
    grid = result.grid
    labels = maps["obstacles"]
    assert [o["label"] for o in summary["obstacles"]] == list(range(1, summary["n_obstacles"] + 1))
    assert summary["n_obstacles"] == int(labels.max(initial=0))
    for o in summary["obstacles"]:
        assert isinstance(o["confidence"], float) and 0.0 <= o["confidence"] <= 1.0
        iy, ix = np.nonzero(labels == o["label"])
        assert o["area_m2"] == pytest.approx(iy.size * RESOLUTION ** 2, rel=1e-12)
        x = grid.origin[0] + (ix + 0.5) * RESOLUTION
        y = grid.origin[1] + (iy + 0.5) * RESOLUTION
        assert o["centroid"] == pytest.approx([x.mean(), y.mean()], abs=1e-12)


def test_state_is_three_valued_and_consistent_with_the_obstacles(evidence):
    result, summary, maps = evidence
    state, labels = maps["state"], maps["obstacles"]
    assert state.dtype == np.int8 and set(np.unique(state).tolist()) <= {0, 1, 2}
    np.testing.assert_array_equal(state == 1, labels != 0)
    np.testing.assert_array_equal(state_map(maps), state)
    coverage = maps["coverage"]
    assert coverage.dtype == np.float64 and coverage.min() >= 0.0 and coverage.max() <= 1.0
    area = sum(r["area_m2"] for r in summary["unknown_regions"])  # the unknown regions, the candidate holes
    area += summary["confidence_model"]["candidate_holes_m2"]  # and the cells an uncounted obstacle may cover
    area += summary["confidence_model"]["hidden_obstacle_m2"]
    assert area == pytest.approx(np.count_nonzero(state == 2) * RESOLUTION ** 2, rel=1e-9)


def test_no_agvd_cell_outside_free_space(evidence, request):
    _, summary, maps = evidence
    if "small-swarm" in request.node.callspec.id:
        assert (maps["state"] == 2).any()  # the scene leaves unknown space, so the test can fail
    assert maps["agvd"].any()
    assert not np.any(maps["agvd"] & (maps["state"] != 0))
    # every roadmap cell clears the blocked cells (and the frame outside the grid) by more than sigma_eff
    from scipy import ndimage

    blocked = np.pad(maps["state"] != 0, 1, constant_values=True)
    dist = ndimage.distance_transform_edt(~blocked)[1:-1, 1:-1] * RESOLUTION
    margin = summary["confidence_model"]["sigma_eff_m"]
    assert margin > 0 and np.all(dist[maps["agvd"]] - RESOLUTION / 2 > margin)


def test_every_map_array_is_written(evidence, paper):
    for _, _, maps in (evidence, paper):
        assert set(MAP_ARRAYS) <= set(maps)


def test_paper_score_gives_the_paper_pipeline_maps(scene, paper):
    domain, log = scene
    result, summary, maps = paper
    grid = domain_grid(domain, RESOLUTION)
    pmap = probability_map(log.mean, log.cov, grid)
    bc = persistent_homology(pmap.p_free)
    seg = segment_obstacles(pmap.p_free, alpha=bc.alpha_opt, n_obstacles=bc.n_obstacles)
    agvd = wave_propagation(seg.labels, seg.boundary, grid)
    np.testing.assert_array_equal(maps["p_free"], pmap.p_free)
    np.testing.assert_array_equal(maps["obstacles"], seg.labels)
    np.testing.assert_array_equal(maps["agvd"], agvd.mask)
    np.testing.assert_array_equal(maps["state"], (seg.labels != 0).astype(np.int8))
    assert summary["barcode"] == json.loads(json.dumps(bc.to_list()))
    assert summary["n_obstacles"] == bc.n_obstacles
    assert summary["verdict"] == "not assessed" and "paper" in summary["reason"]
    assert summary["n_obstacles_distribution"] == {} and summary["n_obstacles_confidence"] is None
    assert [o["confidence"] for o in summary["obstacles"]] == [None] * bc.n_obstacles
    assert summary["parameters"]["score"] == "paper"


def test_old_folders_without_coverage_and_state_still_load(paper, tmp_path):
    result, _, _ = paper
    out = write_outputs(result, tmp_path / "old", figures=False)
    with np.load(out / "maps.npz") as z:
        old = {k: z[k] for k in z.files if k not in ("coverage", "state")}
    np.savez_compressed(out / "maps.npz", **old)
    maps = load_maps(out)
    assert "state" not in maps
    np.testing.assert_array_equal(state_map(maps), (maps["obstacles"] != 0).astype(np.int8))


def test_flat_parameters_round_trip_and_name_the_flat_key():
    p = BuildParams.from_flat({"score": "paper", "n_bootstrap": 7, "confidence": 0.8, "confidence_level": 0.95,
                               "bootstrap_seed": 3})
    assert (p.score, p.confidence.n_bootstrap, p.confidence.confidence, p.confidence.level, p.confidence.seed) == (
        "paper", 7, 0.8, 0.95, 3)
    assert BuildParams.from_flat(p.flat()) == p
    assert list(BuildParams().flat())[-8:] == ["score", "n_bootstrap", "confidence", "confidence_level",
                                               "bootstrap_seed", "smallest_obstacle", "roadmap_risk",
                                               "thinnest_obstacle"]
    with pytest.raises(ParameterError, match=r"^score: expected one of 'evidence', 'paper'"):
        BuildParams.from_flat({"score": "bayes"})
    with pytest.raises(ParameterError, match=r"^confidence_level: expected a number in \(0, 1\)"):
        BuildParams.from_flat({"confidence_level": 1.0})
    with pytest.raises(ParameterError, match=r"^n_bootstrap: "):
        BuildParams.from_flat({"n_bootstrap": 1})


@pytest.mark.parametrize(("assessment", "line"), [
    (Assessment({2: 0.97}, 0.97, "confident", "r", "", ()), "verdict: confident (0.97): 0 obstacles"),
    (Assessment({1: 0.6}, 0.62, "uncertain", "P(N_O = 1) = 0.62 < 0.9", "more records", ()),
     "verdict: uncertain (0.62): P(N_O = 1) = 0.62 < 0.9; more records"),
    (Assessment({}, None, "not assessed", "no model", "", ()), "verdict: not assessed: no model"),
])
def test_verdict_line(assessment, line):
    assert assessment.line() == line


def test_a_blurred_log_is_uncertain_and_names_the_blur():
    # the paper's swarm on square-1 with every covariance 16x larger: a blur 4x wider
    domain = load_domain("square-1")
    log = simulate(domain, SimulationParams(n_robots=50, duration=160.0), rng=4)
    # the point kernel: the blur is then the records' own (the segment kernel adds the path's)
    params = BuildParams(resolution=RESOLUTION, confidence=ConfidenceParams(n_bootstrap=8),
                         probability=ProbabilityParams(kernel="point"))
    clean_result = build_map(log, domain, params)
    clean = clean_result.summary()
    sigma = np.sqrt(0.5 * (log.cov[:, 0, 0] + log.cov[:, 1, 1]))
    expected = 2 * math.sqrt(2 * math.log(2)) * math.sqrt(2) * float(np.median(sigma))
    assert clean["confidence_model"]["blur_fwhm_m"] == pytest.approx(expected, rel=1e-9)
    assert expected < 0.3 and "blur" not in clean["reason"]
    blurred_log = type(log)(log.robot, log.t, log.mean, 16.0 * log.cov, log.true_pos, log.metadata)
    blurred_result = build_map(blurred_log, domain, params)
    blurred = blurred_result.summary()
    assert blurred["confidence_model"]["blur_fwhm_m"] == pytest.approx(4 * expected, rel=1e-9) and 4 * expected > 0.3
    assert blurred["verdict"] == "uncertain" and "positional blur" in blurred["reason"]
    assert "less position uncertainty" in blurred["advice"]
    # the smallest obstacle's detection power: over the free cells covered at the level, and lost to the blur
    from swarmtopo.confidence import detection_power

    cm = clean["confidence_model"]
    pm = clean_result.probability
    assert cm["hidden_obstacle_m2"] == 0.0  # nothing hidden here, so the free cells are those of the state map
    explored_free = (clean_result.state == 0) & (clean_result.coverage >= cm["level"])
    again = detection_power(pm.score, explored_free, scale=pm.scale, C=pm.C, sigma_eff_m=cm["sigma_eff_m"],
                            width_m=cm["smallest_obstacle_m"], sigma_p=cm["sigma_p"],
                            pi_star=cm["persistence_threshold"])
    assert cm["smallest_obstacle_detection"] == pytest.approx(again.power, rel=1e-12)
    assert cm["smallest_obstacle_detection"] >= 0.9 and "would be counted" not in clean["reason"]
    assert blurred["confidence_model"]["smallest_obstacle_detection"] < 0.5
    # with the segment kernel (the default) the blur is that of the path-segment records
    seg = path_segments(log.mean, log.cov, log.robot, log.t, max_gap_s=2.0)
    seg_sigma = np.sqrt(0.5 * (seg.cov[:, 0, 0] + seg.cov[:, 1, 1]))
    default = build_map(log, domain, BuildParams(resolution=RESOLUTION, confidence=ConfidenceParams(n_bootstrap=8)))
    assert default.summary()["confidence_model"]["blur_fwhm_m"] == pytest.approx(
        2 * math.sqrt(2 * math.log(2)) * math.sqrt(2) * float(np.median(seg_sigma)), rel=1e-9)
    assert "would be counted with probability" in blurred["reason"]
    # where such an obstacle could hide uncounted, the roadmap keeps out (and the reason says how much)
    hidden = blurred["confidence_model"]["hidden_obstacle_m2"]
    seg = blurred_result.segmentation
    assert hidden > 0.0 and "could be hidden" in blurred["reason"]
    assert hidden <= np.count_nonzero(seg.candidates) * RESOLUTION ** 2 + 1e-12
    assert not np.any(blurred_result.agvd.mask & seg.candidates)
    # a blur of 0.18 m leaves no roadmap cell whose clearance lower bound (distance - sigma_eff) is positive
    assert blurred["confidence_model"]["sigma_eff_m"] > 0.17 and not blurred_result.agvd.mask.any()
    unblocked = build_map(blurred_log, domain, BuildParams(
        resolution=RESOLUTION, confidence=ConfidenceParams(n_bootstrap=8, roadmap_risk=1.0))).summary()
    assert unblocked["confidence_model"]["hidden_obstacle_m2"] == 0.0 and "could be hidden" not in unblocked["reason"]


def test_candidate_holes_are_the_uncounted_finite_holes_at_or_above_the_risk():
    from types import SimpleNamespace

    from swarmtopo.confidence import Q_MIN
    from swarmtopo.pipeline._evidence import candidate_holes

    def feat(significant, death):
        return SimpleNamespace(significant=significant, death_clipped=death)

    features = (feat(True, 0.9), feat(False, 0.5), feat(False, 0.5), feat(False, 0.9), feat(False, 0.6))
    q = np.array([0.99, 0.02, 0.005, 0.5, 1.0])
    boot = SimpleNamespace(features=features, q=q, candidates=lambda: tuple(np.flatnonzero(q > Q_MIN).tolist()))
    # not the counted hole (0), not the arrow (3, unknown space already), not q below the risk (2)
    assert candidate_holes(boot, 0.9, 0.01) == (1, 4)
    assert candidate_holes(boot, 0.9, 0.001) == (1, 2, 4)
    assert candidate_holes(boot, 0.9, 0.5) == (4,)
    assert candidate_holes(boot, 0.9, 1.0) == ()  # 1 blocks none, not even q = 1


def test_the_thin_obstacle_scan_only_adds_unknown_cells_and_says_so(scene, evidence):
    domain, log = scene
    result, summary, _ = evidence
    thin = build_map(log, domain, BuildParams(resolution=RESOLUTION, confidence=ConfidenceParams(
        n_bootstrap=8, thinnest_obstacle_m=0.1)))
    model, base = thin.summary()["confidence_model"], summary["confidence_model"]
    assert base["thinnest_obstacle_m"] is None and base["hidden_bar_ratio"] is None
    assert model["thinnest_obstacle_m"] == 0.1
    # a bar leaves a shallower dip than a disc of the smallest width (0.3 m here)
    assert base["hidden_obstacle_ratio"] < model["hidden_bar_ratio"] < 1.0
    st, st0 = thin.segmentation.state, result.segmentation.state
    assert np.array_equal(st == 1, st0 == 1)  # the obstacles are the same
    assert np.all((st == 2) >= (st0 == 2))  # the bars add unknown cells, and take none away
    assert model["hidden_obstacle_m2"] >= base["hidden_obstacle_m2"]
    assert thin.summary()["n_obstacles"] == summary["n_obstacles"]
    assert not np.any(thin.agvd.mask & (st != 0))
    # the verdict must also see the thin obstacle: its detection power can only be lower
    assert model["smallest_obstacle_detection"] <= base["smallest_obstacle_detection"] + 1e-12
    if summary["verdict"] == "uncertain":
        assert thin.summary()["verdict"] == "uncertain"


def test_the_estimate_lies_inside_the_keep_out_shapes_with_their_labels(evidence):
    """The best-estimate shapes (``maps.npz["estimate"]``): each inside its keep-out obstacle,
    holding its core, no bigger; walls as in ``obstacles``."""
    result, summary, maps = evidence
    est, keep = maps["estimate"], maps["obstacles"]
    assert est.dtype == np.int32 and est.shape == keep.shape
    np.testing.assert_array_equal(est, result.segmentation.estimate)
    assert not ((est != 0) & (est != keep)).any()
    core = result.segmentation.core
    assert core is not None and not ((core > 0) & (est != core)).any()
    assert sorted(set(np.unique(est[est > 0]).tolist())) == list(range(1, summary["n_obstacles"] + 1))
    # path segments blur the fit more than the records do, so the keep-out shapes hold the estimate
    assert np.count_nonzero(est > 0) <= np.count_nonzero(keep > 0)


def test_paper_build_estimate_is_its_obstacles(paper):
    _, _, maps = paper
    np.testing.assert_array_equal(maps["estimate"], maps["obstacles"])


def test_an_estimate_labelling_too_many_obstacles_is_refused(evidence, tmp_path):
    result, summary, _ = evidence
    out = write_outputs(result, tmp_path / "damaged", figures=False)
    with np.load(out / "maps.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["estimate"] = arrays["estimate"].copy()
    arrays["estimate"][0, 0] = summary["n_obstacles"] + 1
    np.savez_compressed(out / "maps.npz", **arrays)
    with pytest.raises(ParameterError, match="'estimate' labels obstacle"):
        load_maps(out)


def test_each_obstacle_reports_the_area_of_its_estimate(evidence, paper):
    result, summary, maps = evidence
    h2 = result.grid.resolution ** 2
    for o in summary["obstacles"]:
        cells = np.count_nonzero(maps["estimate"] == o["label"])
        assert o["estimate_area_m2"] == pytest.approx(cells * h2, rel=1e-12)
        assert 0.0 < o["estimate_area_m2"] <= o["area_m2"]
    assert all("estimate_area_m2" not in o for o in paper[1]["obstacles"])
