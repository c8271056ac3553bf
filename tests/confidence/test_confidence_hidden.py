"""The hidden-obstacle scan: where may an obstacle the count missed hide?

The references are independent of the scan's own arithmetic: the ratio an obstacle leaves is
checked against a disc blurred numerically (``scipy.ndimage.gaussian_filter``) and against the
continuous radial integral (``scipy.integrate.quad``); the maps are histograms of random robot
positions outside a disc obstacle, blurred numerically, not the scan's convolutions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, ndimage
from scipy.stats import ncx2

from swarmtopo.confidence import counted_chance, detection_power, dip_ratio, hidden_obstacles
from swarmtopo.confidence._hidden import disc_kernels
from swarmtopo.errors import ParameterError

H = 0.01
N = 140
LN10 = math.log(10.0)


@pytest.mark.parametrize(("radius", "outer", "sigma"), [(10.0, 18.0, 4.0), (15.0, 25.0, 5.0), (8.0, 12.0, 2.0)])
def test_dip_ratio_is_the_ratio_a_numerically_blurred_disc_leaves(radius, outer, sigma):
    n = int(outer + 6 * sigma) + 2
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1]
    # supersampled disc (5 x 5 per cell) so that the blurred indicator is the continuous one; every
    # fifth fine point, from the first, is a cell centre (-n, -n + 1, ...)
    fine = np.hypot(*np.mgrid[-n:n + 0.5:0.2, -n:n + 0.5:0.2]) <= radius
    blurred = 1.0 - ndimage.gaussian_filter(fine.astype(float), 5 * sigma, mode="constant")[::5, ::5]
    assert blurred.shape == yy.shape
    r = np.hypot(yy, xx)
    expected = blurred[r <= radius].mean() / blurred[(r > radius) & (r <= outer)].mean()
    assert dip_ratio(radius, outer, sigma) == pytest.approx(expected, abs=0.002)


def test_dip_ratio_approaches_the_continuous_radial_integral_for_large_discs():
    R, Ra, s = 40.0, 60.0, 12.0

    def f(r):
        return ncx2.sf((R / s) ** 2, 2, (r / s) ** 2) * r

    inside = integrate.quad(f, 0.0, R)[0] / (R ** 2 / 2)
    ring = integrate.quad(f, R, Ra)[0] / ((Ra ** 2 - R ** 2) / 2)
    assert dip_ratio(R, Ra, s) == pytest.approx(inside / ring, abs=0.005)


@settings(max_examples=30, deadline=None)
@given(st.floats(3.0, 20.0), st.floats(0.5, 6.0), st.floats(1.05, 2.0))
def test_more_blur_leaves_a_shallower_dip(radius, sigma, widen):
    outer = radius + 2 * sigma + 2
    a, b = dip_ratio(radius, outer, sigma), dip_ratio(radius, outer, sigma * widen)
    assert 0.0 <= a <= b + 1e-12 <= 1.0 + 1e-12
    assert dip_ratio(radius, outer, 0.0) == 0.0


def test_disc_kernels_are_the_cells_within_and_beyond_the_radius():
    disc, ring = disc_kernels(3.0, 5.5)
    n = disc.shape[0] // 2
    r = np.hypot(*np.mgrid[-n:n + 1, -n:n + 1])
    np.testing.assert_array_equal(disc > 0, r <= 3.0)
    np.testing.assert_array_equal(ring > 0, (r > 3.0) & (r <= 5.5))
    assert not np.any((disc > 0) & (ring > 0))


def _map(rng, *, obstacle, sigma_cells, per_cell=1.0):
    """Score of random robot positions outside a disc of radius 10 cells at the centre of a
    walled box, each record blurred by `sigma_cells` (a histogram, then a Gaussian filter)."""
    border = np.zeros((N, N), bool)
    border[:5], border[-5:], border[:, :5], border[:, -5:] = True, True, True, True
    n = int(per_cell * N * N)
    pts = rng.uniform(5, N - 5, size=(n, 2))
    if obstacle:
        pts = pts[np.hypot(pts[:, 0] - N / 2, pts[:, 1] - N / 2) > 10.0]
    hist = np.histogram2d(pts[:, 0], pts[:, 1], bins=N, range=[[0, N], [0, N]])[0]
    score = ndimage.gaussian_filter(hist, sigma_cells, mode="constant")
    return score, border


def _scan(score, border, *, sigma_cells, sigma_p=0.3, pi_star=0.5, risk=0.1, confidence=0.9):
    return hidden_obstacles(score, ~border, border, resolution=H, sigma_eff_m=sigma_cells * H, width_m=0.2,
                            scale=float(np.percentile(score[~border], 50)), C=LN10, sigma_p=sigma_p,
                            pi_star=pi_star, confidence=confidence, risk=risk)


@pytest.mark.parametrize("sigma", [4.0, 8.0])
def test_an_obstacle_the_count_would_miss_is_marked_and_far_free_space_is_not(sigma):
    rng = np.random.default_rng(11)
    score, border = _map(rng, obstacle=True, sigma_cells=sigma)
    h = _scan(score, border, sigma_cells=sigma)  # noise so high that nothing would be counted
    r = np.hypot(*(np.mgrid[0:N, 0:N] - N / 2 + 0.5))
    assert h.cells[r <= 10].all()  # every cell of the true obstacle
    far = ~border & (r > 10 + 3 * sigma + 10)
    assert h.cells[far].mean() < 0.05
    assert not np.any(h.cells & border)
    assert 0.0 < h.rho < h.threshold < 1.0


@pytest.mark.parametrize("sigma", [4.0, 8.0])
def test_without_an_obstacle_almost_nothing_is_marked(sigma):
    rng = np.random.default_rng(12)
    score, border = _map(rng, obstacle=False, sigma_cells=sigma)
    h = _scan(score, border, sigma_cells=sigma)
    assert h.tested > 0 and h.cells[~border].mean() < 0.02


def test_where_the_count_would_have_seen_it_nothing_is_marked():
    rng = np.random.default_rng(11)
    score, border = _map(rng, obstacle=True, sigma_cells=4.0)
    # low noise and threshold: the detection model counts the obstacle everywhere
    scale = float(np.percentile(score[~border], 50))
    chance = counted_chance(np.array([scale]), math.exp(-0.5 * (10 / 4.0) ** 2), scale=scale, C=LN10,
                            sigma_p=0.005, pi_star=0.02)
    assert chance[0] > 0.99
    h = _scan(score, border, sigma_cells=4.0, sigma_p=0.005, pi_star=0.02)
    assert h.centres == 0 and not h.cells.any()


def test_a_risk_of_one_marks_nothing_and_the_scan_does_not_touch_its_inputs():
    rng = np.random.default_rng(11)
    score, border = _map(rng, obstacle=True, sigma_cells=4.0)
    before = score.copy()
    assert not _scan(score, border, sigma_cells=4.0, risk=1.0).cells.any()
    again = _scan(score, border, sigma_cells=4.0)
    np.testing.assert_array_equal(again.cells, _scan(score, border, sigma_cells=4.0).cells)
    np.testing.assert_array_equal(score, before)
    assert not again.cells.flags.writeable


def test_centres_near_the_map_obstacles_are_not_tested():
    rng = np.random.default_rng(11)
    score, border = _map(rng, obstacle=True, sigma_cells=4.0)
    r = np.hypot(*(np.mgrid[0:N, 0:N] - N / 2 + 0.5))
    blocked = border | (r <= 10)  # the obstacle segmented: an obstacle touching it is its growth's business
    h = hidden_obstacles(score, ~blocked, blocked, resolution=H, sigma_eff_m=0.04, width_m=0.2,
                         scale=float(np.percentile(score[~blocked], 50)), C=LN10, sigma_p=0.3, pi_star=0.5,
                         confidence=0.9, risk=0.1)
    clear = ndimage.distance_transform_edt(np.pad(~blocked, 1))[1:-1, 1:-1] > 10
    assert 0 < h.tested <= int(clear.sum())
    assert not np.any(h.cells & blocked)
    assert h.cells[~blocked].mean() < 0.05


def test_counted_chance_is_the_detection_power_per_cell():
    s = np.linspace(0.2, 3.0, 50).reshape(5, 10)
    kw = dict(scale=2.0, C=LN10, sigma_p=0.05, pi_star=0.12)
    g = math.exp(-0.5 * (0.1 / 0.05) ** 2)
    power = detection_power(s, np.ones(s.shape, bool), sigma_eff_m=0.05, width_m=0.2, **kw).power
    assert float(np.mean(counted_chance(s, g, **kw))) == pytest.approx(power, rel=1e-12)
    step = counted_chance(s, g, scale=2.0, C=LN10, sigma_p=0.0, pi_star=0.12)
    assert set(np.unique(step).tolist()) <= {0.0, 1.0}


@pytest.mark.parametrize(("kw", "field"), [
    (dict(free=np.ones((3, 3), bool)), "free"),
    (dict(risk=0.0), "risk"),
    (dict(confidence=1.5), "confidence"),
    (dict(width_m=-0.1), "width_m"),
    (dict(scale=0.0), "scale"),
])
def test_hidden_obstacles_checks_its_arguments(kw, field):
    args = dict(score=np.ones((8, 8)), free=np.ones((8, 8), bool), blocked=np.zeros((8, 8), bool),
                resolution=H, sigma_eff_m=0.02, width_m=0.2, scale=1.0, C=LN10, sigma_p=0.1, pi_star=0.2,
                confidence=0.9, risk=0.1)
    args.update(kw)
    with pytest.raises(ParameterError, match=field):
        hidden_obstacles(**args)
