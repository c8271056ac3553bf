"""The bootstrap over robot groups on synthetic tiles: clear holes, a hole at the threshold, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _confidence_helpers import CLEAR, build, synthetic_tiles
from hypothesis import given
from hypothesis import strategies as st
from scipy import ndimage

from swarmtopo.confidence import (
    SIGMA_P_NONE,
    ConfidenceParams,
    ObstacleEvidence,
    bootstrap_features,
    count_distribution,
    detection_probability,
    verdict,
)
from swarmtopo.confidence._bootstrap import noise_exceedance, noise_tail
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.probability import rescale_score, robot_score_tiles
from swarmtopo.topology import FINITE_SIGMA_FACTOR, feature_threshold, filtration_values, persistent_homology, significance_threshold

# the synthetic holes are 0.10-0.12 m across at 0.01 m cells: the verdict resolves 0.1 m here
PARAMS = ConfidenceParams(n_bootstrap=30, smallest_obstacle_m=0.1)


def counted_evidence(boot) -> list[ObstacleEvidence]:
    """Significant features counted (one label each), the rest as explored candidates."""
    out, label = [], 0
    for f, q in zip(boot.features, boot.q.tolist()):
        if f.significant:
            label += 1
        out.append(ObstacleEvidence(label if f.significant else 0, (f.death_cell[1] * 0.01, f.death_cell[0] * 0.01),
                                    0.01 if f.significant else 0.0, q, True))
    return out


@pytest.fixture(scope="module")
def clear():
    tiles = synthetic_tiles(CLEAR)
    p, bc = build(tiles)
    return tiles, p, bc, bootstrap_features(tiles, p, bc, params=PARAMS)


def test_two_clear_holes_are_counted_with_confidence(clear):
    _, _, _, boot = clear
    sig = [f for f in boot.features if f.significant]
    assert len(sig) == 2
    for cy, cx, r, _ in CLEAR:  # one significant feature in each hole
        assert sum((f.death_cell[0] - cy) ** 2 + (f.death_cell[1] - cx) ** 2 <= r * r for f in sig) == 1
    assert count_distribution(boot.q[boot.q > 1e-3])[2] > 0.9
    v = verdict(counted_evidence(boot), [], params=PARAMS)
    assert (v.verdict, v.n_obstacles) == ("confident", 2) and v.confidence > 0.9


def test_q_is_the_normal_probability_of_exceeding_pi_star(clear):
    _, _, _, boot = clear
    pers = np.array([f.persistence for f in boot.features])
    assert boot.pi_star == pytest.approx(significance_threshold(boot.sigma_p, level=PARAMS.level))
    sig = np.array([f.significant for f in boot.features])
    # each feature's own threshold: pi* for an arrow, max(pi*, 4.5 sigma_p) for a finite bar
    finite = max(boot.pi_star, FINITE_SIGMA_FACTOR * boot.sigma_p)
    thr = np.array([boot.pi_star if f.death_clipped >= 0.9 else finite for f in boot.features])
    normal = np.array([detection_probability(np.array([x]), pi_star=t, tau=np.array([s]))[0]
                       for x, t, s in zip(pers, thr, boot.tau)])
    # above it: the larger of the normal one and "not noise", the Gumbel tail of all the noise holes
    mu_all, beta_all = noise_tail(pers[~sig])
    real = np.exp(-np.exp(-(pers[sig] - mu_all) / beta_all))
    np.testing.assert_allclose(boot.q[sig], np.maximum(normal[sig], real), rtol=1e-12)
    # below the threshold: the noise-tail share (at most 1/2), or the normal one for an outlier of the tail
    tail = noise_exceedance(pers[~sig], pi_star=finite)
    mu, beta = noise_tail(np.sort(pers[~sig])[::-1][1:])
    expect = np.where(pers[~sig] > mu + 3 * beta, np.maximum(tail, normal[~sig]), tail)
    np.testing.assert_allclose(boot.q[~sig], expect, rtol=1e-12)
    assert np.all(boot.q[~sig] <= 0.5)
    assert np.all(boot.tau >= boot.sigma_p / 4.0)
    assert all((q > 0.5) == f.significant for f, q in zip(boot.features, boot.q))
    assert boot.candidates() == tuple(int(i) for i in np.flatnonzero(boot.q > 1e-3))
    assert boot.match_radius == 3.0 and boot.n_bootstrap == 30


def test_sigma_p_against_an_explicit_stack_of_resamples(clear):
    tiles, p, bc, boot = clear
    rng = np.random.default_rng(PARAMS.seed)
    G = tiles.shape[0]
    stack = []
    for _ in range(PARAMS.n_bootstrap):
        w = rng.multinomial(G, np.full(G, 1.0 / G))
        stack.append(rescale_score(np.tensordot(w.astype(float), tiles, axes=1))[0])
        persistent_homology(stack[-1], locations=True)
    sd = np.std(np.array(stack), axis=0)
    np.testing.assert_allclose(boot.p_sd, sd, rtol=1e-9, atol=1e-12)
    assert boot.sigma_p == pytest.approx(float(np.median(sd[p >= 0.5])), rel=1e-9)


def test_tau_against_brute_force_matching(clear):
    tiles, p, bc, boot = clear
    rng = np.random.default_rng(PARAMS.seed)
    G = tiles.shape[0]
    matched = {i: [] for i in range(len(boot.features))}
    # the 24 most persistent features are matched by their mid-life region (explicit labelling here)
    fv = filtration_values(p)
    top = set(np.argsort([-f.persistence for f in boot.features], kind="stable")[:24].tolist())
    regions = {}
    for i in top:
        f = boot.features[i]
        lab, _ = ndimage.label(fv > 0.5 * (f.birth + f.death_clipped), structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
        if lab[f.death_cell]:
            regions[i] = lab == lab[f.death_cell]
    for _ in range(PARAMS.n_bootstrap):
        w = rng.multinomial(G, np.full(G, 1.0 / G))
        bcs = persistent_homology(rescale_score(np.tensordot(w.astype(float), tiles, axes=1))[0], locations=True)
        for i, f in enumerate(boot.features):
            best, pers = None, 0.0
            for b in bcs.in_dim(1):
                bp = min(b.death if b.death is not None else 0.9, 0.9) - b.birth
                if i in regions:
                    if regions[i][b.death_cell] and bp > pers:
                        pers = bp
                    continue
                d = np.hypot(b.death_cell[0] - f.death_cell[0], b.death_cell[1] - f.death_cell[1])
                if d <= 3.0 and (best is None or d < best):
                    best, pers = d, bp
            matched[i].append(pers)
    spread = [0.5 * (np.quantile(v, 0.8413447460685429) - np.quantile(v, 0.15865525393145707)) for v in matched.values()]
    ref = np.maximum(spread, boot.sigma_p / 4.0)
    np.testing.assert_allclose(boot.tau, ref, rtol=1e-9, atol=1e-12)


def depth_at_threshold(pi_star: float) -> float:
    """Score factor of one disc whose bar's persistence equals pi* (bisection; persistence falls with it)."""
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        _, bc = build(synthetic_tiles([(30, 30, 6, mid)]))
        pers = max((min(b.death if b.death is not None else 0.9, 0.9) - b.birth for b in bc.in_dim(1)
                    if (b.death_cell[0] - 30) ** 2 + (b.death_cell[1] - 30) ** 2 <= 49), default=0.0)
        lo, hi = (mid, hi) if pers > pi_star else (lo, mid)
    return lo


def test_a_hole_at_the_threshold_far_above_the_noise_is_real_on_either_side(clear):
    # a finite bar (its core enters) at the finite-bar threshold max(pi*, 4.5 sigma_p)
    target = feature_threshold(clear[3].pi_star, clear[3].sigma_p, arrow=False)
    tiles = synthetic_tiles([(30, 30, 6, depth_at_threshold(target))])
    p, bc = build(tiles)
    boot = bootstrap_features(tiles, p, bc, params=PARAMS)
    i = int(np.argmax([f.persistence for f in boot.features]))
    own = feature_threshold(boot.pi_star, boot.sigma_p, arrow=boot.features[i].death_clipped >= 0.9)
    assert abs(boot.features[i].persistence - own) < 0.25 * boot.tau[i]
    tau_only = detection_probability(np.array([boot.features[i].persistence]), pi_star=own, tau=boot.tau[i:i + 1])[0]
    assert 0.2 < tau_only < 0.8  # a replicate lifts it above the threshold about half the time
    assert boot.q[i] >= 0.95  # but the noise holes do not reach it: it is real, counted or not
    v = verdict(counted_evidence(boot), [], params=PARAMS)
    if boot.features[i].significant:  # counted: the count of one is confident
        assert (v.verdict, v.n_obstacles) == ("confident", 1) and v.confidence >= 0.9
    else:  # not counted: the count of none is unlikely, and the verdict names it
        assert v.confidence < 0.9 and v.verdict == "uncertain"
        assert f"q = {boot.q[i]:.2f}" in v.reason


def test_a_faint_hole_that_the_noise_does_not_explain_makes_the_count_uncertain(clear):
    # a disc at 80 % of the finite-bar threshold: not counted, yet far above every noise hole
    # (beyond the 95th percentile of their Gumbel tail, fitted here from the top spacings)
    target = 0.8 * feature_threshold(clear[3].pi_star, clear[3].sigma_p, arrow=False)
    tiles = synthetic_tiles([(30, 30, 6, depth_at_threshold(target))])
    p, bc = build(tiles)
    boot = bootstrap_features(tiles, p, bc, params=PARAMS)
    i = int(np.argmax([f.persistence for f in boot.features]))
    assert not boot.features[i].significant
    noise = np.sort([f.persistence for j, f in enumerate(boot.features) if j != i])[::-1]
    k = min(10, noise.size - 1)
    beta = float(np.mean(noise[:k] - noise[k]))
    mu = float(noise[k]) + beta * math.log(k)
    x = boot.features[i].persistence
    assert x > mu + 3 * beta
    assert boot.q[i] >= math.exp(-math.exp(-(x - mu) / beta)) - 1e-12 >= 0.95
    v = verdict(counted_evidence(boot), [], params=PARAMS)
    assert v.n_obstacles == 0 and v.verdict == "uncertain"
    assert v.distribution.get(1, 0.0) > 0.9
    assert "candidate at" in v.reason


def test_bootstrap_is_deterministic_for_a_seed(clear):
    tiles, p, bc, boot = clear
    again = bootstrap_features(tiles, p, bc, params=PARAMS)
    assert again.sigma_p == boot.sigma_p and again.features == boot.features
    for name in ("q", "tau", "p_sd"):
        np.testing.assert_array_equal(getattr(again, name), getattr(boot, name))
    other = bootstrap_features(tiles, p, bc, params=ConfidenceParams(n_bootstrap=30, seed=1))
    assert not np.array_equal(other.p_sd, boot.p_sd)
    threaded = bootstrap_features(tiles, p, bc, params=PARAMS, n_threads=3)
    for name in ("q", "tau", "p_sd"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(boot, name))


def test_score_tiles_are_accepted_and_one_group_has_no_spread():
    grid = Grid(0.02, (0.0, 0.0), (20, 20))
    rng = np.random.default_rng(0)
    means = rng.uniform(0.0, 0.4, (200, 2))
    covs = np.tile(np.eye(2) * 4e-4, (200, 1, 1))
    for n_robots in (1, 5):
        st_ = robot_score_tiles(means, covs, np.arange(200) % n_robots, grid)
        p, bc = build(st_.tiles)
        boot = bootstrap_features(st_, p, bc, sigma_eff_cells=2.0, params=ConfidenceParams(n_bootstrap=5))
        assert boot.match_radius == 6.0
        if n_robots == 1:
            assert boot.sigma_p == SIGMA_P_NONE and not any(f.significant for f in boot.features)
            assert not boot.p_sd.any()


@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=20), st.floats(0.0, 1.0), st.floats(1e-3, 1.0))
def test_detection_probability_is_monotone_in_persistence(pers, pi_star, tau):
    x = np.sort(np.array(pers))
    q = detection_probability(x, pi_star=pi_star, tau=np.full(x.size, tau))
    assert np.all(np.diff(q) >= 0.0) and np.all((q >= 0.0) & (q <= 1.0))


@pytest.mark.parametrize("change, needle", [
    ({"p_free": np.zeros((3, 3))}, "p_free: expected shape (60, 60)"),
    ({"tiles": np.zeros((60, 60))}, "tiles: expected a 3-D array"),
    ({"barcode": None}, "barcode: expected a swarmtopo.topology.Barcode"),
    ({"params": {"n_bootstrap": 3}}, "params: expected a ConfidenceParams"),
    ({"sigma_eff_cells": -1.0}, "sigma_eff_cells: expected a non-negative number"),
    ({"rescale": "mean"}, "rescale: expected one of 'quantile', 'max'"),
    ({"n_threads": 0}, "n_threads: expected an integer >= 1"),
])
def test_invalid_arguments(clear, change, needle):
    tiles, p, bc, _ = clear
    args = {"tiles": tiles, "p_free": p, "barcode": bc, **change}
    kw = {k: v for k, v in args.items() if k not in ("tiles", "p_free", "barcode")}
    with pytest.raises(ParameterError) as exc:
        bootstrap_features(args["tiles"], args["p_free"], args["barcode"], **kw)
    assert needle in str(exc.value)


def test_a_barcode_without_cells_is_refused(clear):
    tiles, p, _, _ = clear
    with pytest.raises(ParameterError, match="locations=True"):
        bootstrap_features(tiles, p, persistent_homology(p), params=PARAMS)


def test_noise_tail_against_a_gumbel_sample():
    # maxima of many exponential(scale) values are Gumbel(scale ln n, scale): the top spacings
    # estimate the scale, and the expected number above a level u is exp(-(u - mu) / beta)
    rng = np.random.default_rng(3)
    x = rng.exponential(0.03, 2000)
    mu, beta = noise_tail(x)
    assert 0.015 < beta < 0.06
    assert abs(mu - 0.03 * np.log(2000)) < 0.05
    q = noise_exceedance(x, pi_star=float(np.sort(x)[-1]))  # at the observed maximum: about one exceedance
    assert 0.05 < q.sum() < 5.0  # exp(-G) for a standard Gumbel G: wide, but of order one
    far = noise_exceedance(x, pi_star=float(np.sort(x)[-1]) + 10 * beta)
    assert far.sum() < 1e-3


def test_an_isolated_feature_below_the_threshold_is_taken_for_real():
    # a faint hole standing far out of the noise tail is taken for real: the noise does not explain it
    x = np.concatenate([np.random.default_rng(1).exponential(0.02, 300), [0.3]])
    mu, beta = noise_tail(x[:-1])
    assert mu + 3 * beta < 0.3
    from swarmtopo.confidence._bootstrap import _feature_q

    q = _feature_q(x, np.zeros(x.size, dtype=bool), np.full(x.size, 0.32), np.full(x.size, 0.05), 0.32)
    measured = detection_probability(np.array([0.3]), pi_star=0.32, tau=np.array([0.05]))[0]
    unexplained = math.exp(-math.exp(-(0.3 - mu) / beta))  # P(the largest noise hole stays below it)
    assert 0.2 < measured < 0.5 < 0.95 < unexplained
    assert q[-1] == pytest.approx(max(measured, unexplained), rel=1e-12)
    assert q[:-1].max() < 0.05


def test_a_counted_feature_is_as_real_as_the_noise_tail_allows():
    from swarmtopo.confidence._bootstrap import _feature_q

    noise = np.random.default_rng(2).exponential(0.02, 300)
    mu, beta = noise_tail(noise)
    # at its threshold (0.32), far above the noise (mu + 3 beta < 0.2): real, whatever a replicate does
    x = np.concatenate([noise, [0.33]])
    sig = np.zeros(x.size, dtype=bool)
    sig[-1] = True
    q = _feature_q(x, sig, np.full(x.size, 0.32), np.full(x.size, 0.05), 0.32)
    normal = detection_probability(np.array([0.33]), pi_star=0.32, tau=np.array([0.05]))[0]
    assert 0.5 < normal < 0.6 and mu + 3 * beta < 0.2
    assert q[-1] == pytest.approx(math.exp(-math.exp(-(0.33 - mu) / beta)), rel=1e-12) and q[-1] > 0.99
    # amid noise that reaches it, the measurement model is the larger: the noise may have made it
    loud = np.random.default_rng(3).exponential(0.08, 300)
    y = np.concatenate([loud, [0.33]])
    q2 = _feature_q(y, sig, np.full(y.size, 0.32), np.full(y.size, 0.05), 0.32)
    m2, b2 = noise_tail(loud)
    assert math.exp(-math.exp(-(0.33 - m2) / b2)) < normal
    assert q2[-1] == pytest.approx(normal, rel=1e-12)
