"""The verdict, its reason and advice; from the segmentation's maps to the verdict's inputs."""

from __future__ import annotations

import json
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from swarmtopo.confidence import (
    ConfidenceParams,
    FeatureBootstrap,
    ObstacleEvidence,
    count_distribution,
    evidence_from_maps,
    evidence_from_segmentation,
    verdict,
)
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.topology import Feature


def obstacle(label, q, area=0.1, xy=(0.5, 0.5)):
    return ObstacleEvidence(label, xy, area, q, True)


def candidate(q, explored=True, xy=(1.0, 1.0)):
    return ObstacleEvidence(0, xy, 0.0, q, explored)


@dataclass(frozen=True)
class Region:
    """An unknown region as the verdict reads it (the segmentation's UnknownRegion has these fields)."""

    bbox: tuple[float, float, float, float]
    area_m2: float
    mean_coverage: float


def region(area, coverage, bbox=(0.0, 0.4, 1.6, 2.0)):
    return Region(bbox, area, coverage)


def test_confident_when_the_count_is_probable_and_nothing_large_is_unknown():
    ev = [obstacle(1, 0.999), obstacle(2, 0.99, area=0.02), candidate(0.01), candidate(0.0005)]
    fine = ConfidenceParams(smallest_obstacle_m=0.15)  # resolves 0.0177 m^2: the 0.02 m^2 obstacle too
    v = verdict(ev, [region(0.015, 0.3)], params=fine)
    assert v.verdict == "confident" and v.n_obstacles == 2 and v.advice == ""
    assert v.confidence == pytest.approx(count_distribution([0.999, 0.99, 0.01])[2])
    assert [o.label for o in v.obstacles] == [1, 2]


def test_low_confidence_names_the_least_certain_features():
    ev = [obstacle(1, 0.98), obstacle(2, 0.62, xy=(1.25, 0.4)), candidate(0.3, xy=(0.7, 1.9))]
    v = verdict(ev, [])
    assert v.verdict == "uncertain"
    a, b, c = 0.98, 0.62, 0.3  # P(exactly two of three)
    assert v.confidence == pytest.approx(a * b * (1 - c) + a * (1 - b) * c + (1 - a) * b * c)
    assert "P(N_O = 2) = 0.54 < 0.9" in v.reason
    assert "obstacle at (1.25, 0.40) m with q = 0.62" in v.reason and "candidate at (0.70, 1.90) m with q = 0.30" in v.reason
    assert "more records around (1.25, 0.40) m" in v.advice


def test_a_large_unknown_region_makes_it_uncertain_and_asks_for_time():
    ev = [obstacle(1, 0.999)]
    big = region(0.2, 0.25, bbox=(0.0, 0.4, 1.5, 2.0))
    v = verdict(ev, [big, region(0.01, 0.9)], duration_s=160.0)
    assert v.verdict == "uncertain" and v.confidence > 0.99
    assert "x in [0.00, 0.40], y in [1.50, 2.00] (0.2 m^2, coverage 0.25)" in v.reason
    # coverage 1 - exp(-lambda A) with lambda proportional to time: 160 (ln(0.01) / ln(0.75) - 1) = 2401
    more = 160.0 * (np.log(0.01) / np.log(0.75) - 1.0)
    assert f"about {float(f'{more:.2g}'):.0f} more seconds" in v.advice and "2400" in v.advice
    assert "more records there" in verdict(ev, [big]).advice  # duration unknown
    assert "hardly reached" in verdict(ev, [region(0.2, 0.001)], duration_s=100.0).advice


def test_without_obstacles_the_area_threshold_is_one_hundredth_of_a_square_metre():
    assert verdict([candidate(0.01)], [region(0.009, 0.2)]).verdict == "confident"
    v = verdict([candidate(0.01)], [region(0.011, 0.2)])
    assert v.verdict == "uncertain" and v.n_obstacles == 0


def test_confidence_threshold_and_unexplored_candidates():
    ev = [obstacle(1, 0.85), candidate(0.9, explored=False)]
    assert verdict(ev, []).verdict == "uncertain"
    v = verdict(ev, [], params=ConfidenceParams(confidence=0.8))
    assert v.verdict == "confident" and v.confidence == pytest.approx(0.85)  # the unexplored one is not counted


def test_summary_fields_are_json():
    ev = [obstacle(1, 0.999), candidate(0.5)]
    s = verdict(ev, []).to_summary()
    assert set(s) == {"n_obstacles_distribution", "n_obstacles_confidence", "verdict", "reason", "advice", "obstacles"}
    assert s["n_obstacles_distribution"] == {"0": pytest.approx(5e-4), "1": pytest.approx(0.5), "2": pytest.approx(0.4995)}
    assert s["obstacles"] == [{"label": 1, "centroid": [0.5, 0.5], "area_m2": 0.1, "confidence": 0.999}]
    json.dumps(s)
    tiny = verdict([obstacle(1, 0.99999)], []).to_summary()["n_obstacles_distribution"]
    assert list(tiny) == ["1"]  # P(K = 0) = 1e-5 < 1e-4 is left out


def test_inconsistent_evidence_is_refused():
    with pytest.raises(ParameterError, match="explored: expected True for counted obstacle 1"):
        ObstacleEvidence(1, (0.0, 0.0), 0.1, 0.9, False)
    with pytest.raises(ParameterError, match="q: expected a number in"):
        candidate(1.5)
    with pytest.raises(ParameterError, match="label: expected an integer >= 0"):
        ObstacleEvidence(-1, (0.0, 0.0), 0.1, 0.9, True)
    with pytest.raises(ParameterError, match="each obstacle label once"):
        verdict([obstacle(1, 0.9), obstacle(1, 0.8)], [])
    with pytest.raises(ParameterError, match="duration_s: expected a positive number"):
        verdict([], [], duration_s=0.0)


def boot_with(cells_q) -> FeatureBootstrap:
    feats = tuple(Feature(0.1, 0.9, 0.8, c, c, q > 0.5) for c, q in cells_q)
    q = np.array([q for _, q in cells_q])
    return FeatureBootstrap(feats, 0.1, 0.36, np.full(len(q), 0.1), q, np.zeros((1, 1)), 50, 3.0)


def test_evidence_from_segmentation():
    grid = Grid(0.1, (1.0, 2.0), (6, 8))
    labels = np.zeros((6, 8), np.int32)
    labels[1:3, 1:3] = 1
    labels[4, 5:7] = 2
    labels[0, 7] = -1
    state = np.zeros((6, 8), np.int8)
    state[labels != 0] = 1
    state[3:, :2] = 2
    boot = boot_with([((1, 1), 0.97), ((2, 2), 0.6), ((0, 5), 0.2), ((4, 0), 0.7), ((5, 7), 0.0005), ((4, 6), 0.55)])
    held = np.zeros((6, 8), bool)
    held[0, 4:6] = True  # a candidate hole the roadmap avoids: unknown in state, explored all the same
    state[held] = 2
    seg = SimpleNamespace(labels=labels, state=state, feature_index=(0, 5),
                          explored_state=np.where(held, 0, state).astype(np.int8))
    ev = evidence_from_segmentation(boot, seg, grid)
    assert [e.label for e in ev] == [1, 2, 0, 0]  # feature 1 lies in obstacle 1: the same obstacle
    one, two, free, unknown = ev
    assert one.q == 0.97 and one.area_m2 == pytest.approx(0.04) and one.centroid == pytest.approx((1.2, 2.2))
    assert two.q == 0.55 and two.area_m2 == pytest.approx(0.02) and two.centroid == pytest.approx((1.6, 2.45))
    assert free.explored and free.q == 0.2 and free.centroid == pytest.approx((1.55, 2.05))
    assert not unknown.explored and unknown.q == 0.7
    a, b, c = 0.97, 0.55, 0.2  # P(K = 2) over the two obstacles and the explored candidate
    assert verdict(ev, []).confidence == pytest.approx(a * b * (1 - c) + a * (1 - b) * c + (1 - a) * b * c)


def test_inconsistent_segmentation_is_refused():
    grid = Grid(0.1, (0.0, 0.0), (3, 3))
    labels = np.zeros((3, 3), np.int32)
    labels[1, 1] = 1
    boot = boot_with([((1, 1), 0.9)])
    for index in ((), (3,), (0, 0)):
        with pytest.raises(ParameterError, match="feature_index: expected one index"):
            evidence_from_segmentation(boot, SimpleNamespace(labels=labels, state=labels, explored_state=labels, feature_index=index), grid)
    with pytest.raises(ParameterError, match="labels: expected shape"):
        evidence_from_segmentation(boot, SimpleNamespace(labels=labels[:2], state=labels, explored_state=labels, feature_index=(0,)), grid)
    with pytest.raises(ParameterError, match="state: expected an integer array"):
        bad = SimpleNamespace(labels=labels, state=labels * 1.0, explored_state=labels * 1.0, feature_index=(0,))
        evidence_from_segmentation(boot, bad, grid)


def test_evidence_from_maps_without_feature_index_uses_death_cells():
    grid = Grid(0.1, (1.0, 2.0), (6, 8))
    labels = np.zeros((6, 8), np.int32)
    labels[1:3, 1:3] = 1
    labels[4, 5:7] = 2  # no feature falls in obstacle 2
    state = (labels != 0).astype(np.int8)
    boot = boot_with([((1, 1), 0.97), ((2, 2), 0.6), ((0, 5), 0.2), ((5, 7), 0.0005)])
    ev = evidence_from_maps(boot, labels, state, grid)
    assert [(e.label, e.q) for e in ev] == [(1, 0.97), (2, 0.0), (0, 0.2)]
    by_index = evidence_from_maps(boot, labels, state, grid, feature_index=(1, 3))
    assert [(e.label, e.q) for e in by_index] == [(1, 0.6), (2, 0.0005), (0, 0.2)]


def test_a_noisy_map_is_never_confident():
    # the same clear evidence: confident at the calibrated noise, uncertain above it
    from swarmtopo.confidence import SIGMA_P_CALIBRATED

    ev = [obstacle(1, 0.999)]
    assert verdict(ev, [], sigma_p=SIGMA_P_CALIBRATED).verdict == "confident"
    noisy = verdict(ev, [], sigma_p=2 * SIGMA_P_CALIBRATED, duration_s=100.0)
    assert noisy.verdict == "uncertain" and noisy.confidence > 0.99
    assert "too noisy" in noisy.reason and f"{2 * SIGMA_P_CALIBRATED:.3f}" in noisy.reason
    # sigma_p falls as 1/sqrt(records): twice the noise needs four times the data, 300 s more
    assert "about 300 more seconds" in noisy.advice


def test_fwhm_per_sigma_is_where_a_gaussian_falls_to_half():
    from scipy.stats import norm

    from swarmtopo.confidence import FWHM_PER_SIGMA

    assert norm.pdf(FWHM_PER_SIGMA / 2) / norm.pdf(0.0) == pytest.approx(0.5, rel=1e-12)


def test_a_blur_wider_than_the_smallest_obstacle_is_never_confident():
    ev = [obstacle(1, 0.999, area=0.25)]  # larger than the 0.5 m disc below (0.196 m^2)
    assert verdict(ev, [], blur_fwhm_m=0.3).verdict == "confident"  # at the default 0.3 m: resolved
    wide = verdict(ev, [], blur_fwhm_m=0.45)
    assert wide.verdict == "uncertain" and wide.confidence > 0.99 and wide.n_obstacles == 1
    assert "blur (FWHM 0.45 m)" in wide.reason and "(0.3 m)" in wide.reason
    # the blur's width goes with the records' standard deviation: (0.45 / 0.3)^2 = 2.25 times smaller covariances
    assert "2.2 times smaller" in wide.advice or "2.3 times smaller" in wide.advice
    finer = verdict(ev, [], blur_fwhm_m=0.45, params=ConfidenceParams(smallest_obstacle_m=0.5))
    assert finer.verdict == "confident"


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan"), "0.3"])
def test_smallest_obstacle_must_be_a_positive_width(bad):
    with pytest.raises(ParameterError, match="smallest_obstacle_m"):
        ConfidenceParams(smallest_obstacle_m=bad)


def test_the_roadmap_risk_defaults_to_the_doubt_the_verdict_allows():
    assert ConfidenceParams().risk == pytest.approx(0.1)
    assert ConfidenceParams(confidence=0.8).risk == pytest.approx(0.2)
    assert ConfidenceParams(confidence=0.8, roadmap_risk=0.01).risk == 0.01
    assert ConfidenceParams(roadmap_risk=1.0).risk == 1.0  # blocks none


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5, float("nan"), "0.1"])
def test_the_roadmap_risk_must_be_a_probability(bad):
    with pytest.raises(ParameterError, match="roadmap_risk"):
        ConfidenceParams(roadmap_risk=bad)


def test_a_map_that_would_miss_its_smallest_obstacle_is_never_confident():
    ev = [obstacle(1, 0.999)]
    assert verdict(ev, [], detection=0.9).verdict == "confident"  # at the confidence: enough
    faint = verdict(ev, [], detection=0.63)
    assert faint.verdict == "uncertain" and faint.confidence > 0.99 and faint.n_obstacles == 1
    assert "would be counted with probability 0.63 < 0.9" in faint.reason and "0.3 m" in faint.reason
    assert "less position uncertainty" in faint.advice
    assert verdict(ev, [], detection=0.63, params=ConfidenceParams(confidence=0.6)).verdict == "confident"
    # with the blur too wide as well, the advice is given once
    both = verdict(ev, [], detection=0.2, blur_fwhm_m=0.5)
    assert both.advice.count("less position uncertainty") == 1 and "blur" in both.reason
    with pytest.raises(ParameterError, match="detection"):
        verdict(ev, [], detection=1.5)


def test_a_counted_obstacle_below_the_resolved_size_is_never_confident():
    """The verdict vouches for obstacles of the smallest width; a counted hole smaller than that
    disc (pi w^2 / 4) is below the resolution: it may be a patch the robots missed."""
    import math

    w = ConfidenceParams().smallest_obstacle_m
    disc = math.pi * w * w / 4.0
    assert ConfidenceParams().smallest_area_m2 == pytest.approx(disc)
    just = [obstacle(1, 0.999), obstacle(2, 0.999, area=disc * 1.001, xy=(1.4, 0.6))]
    assert verdict(just, []).verdict == "confident"
    tiny = [obstacle(1, 0.999), obstacle(2, 0.999, area=0.014, xy=(1.4, 0.61))]
    v = verdict(tiny, [])
    assert v.verdict == "uncertain" and v.n_obstacles == 2 and v.confidence > 0.99
    assert "(1.40, 0.61) m (0.014 m^2)" in v.reason and f"{disc:.3g} m^2" in v.reason
    assert "more records around (1.40, 0.61) m" in v.advice
    # a bar of the thinnest obstacle is smaller than the disc: t x w
    thin = ConfidenceParams(thinnest_obstacle_m=0.04)
    assert thin.smallest_area_m2 == pytest.approx(0.04 * w)
    assert verdict(tiny, [], params=thin).verdict == "confident"  # 0.014 m^2 > 0.012 m^2
    assert verdict(tiny, [], params=ConfidenceParams(smallest_obstacle_m=0.12)).verdict == "confident"
