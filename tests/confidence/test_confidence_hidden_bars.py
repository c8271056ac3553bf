"""The hidden-obstacle scan's thin-obstacle (bar) test.

References independent of the scan's arithmetic: a supersampled bar blurred numerically
(``scipy.ndimage.gaussian_filter``), the Gaussian mass of a rectangle by 2-D quadrature
(``scipy.integrate.dblquad`` of ``scipy.stats.norm.pdf``), and histograms of random robot
positions outside a thin bar obstacle, blurred numerically.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, ndimage
from scipy.stats import norm

from swarmtopo.confidence import ConfidenceParams, hidden_obstacles
from swarmtopo.confidence._hidden import BAR_ORIENTATIONS, bar_fraction, bar_kernels, bar_ratio
from swarmtopo.errors import ParameterError

H = 0.01
N = 160
LN10 = math.log(10.0)


def _frame(shape, cy, cx, angle):
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    c, s = math.cos(angle), math.sin(angle)
    return -s * (xx - cx) + c * (yy - cy), c * (xx - cx) + s * (yy - cy)


@pytest.mark.parametrize(("t", "length", "flank", "sigma", "deg"),
                         [(10.0, 20.0, 8.0, 4.0, 0.0), (10.0, 20.0, 8.0, 4.0, 30.0), (6.0, 24.0, 6.0, 3.0, 67.5)])
def test_bar_ratio_is_the_ratio_a_numerically_blurred_bar_leaves(t, length, flank, sigma, deg):
    angle = math.radians(deg)
    n = int(math.hypot(length / 2, t / 2 + flank) + 6 * sigma) + 2
    k = 5  # supersampling: every fifth fine point, from the first, is a cell centre
    fine = np.arange(-n, n + 0.5, 1.0 / k)
    fy, fx = np.meshgrid(fine, fine, indexing="ij")
    c, s = math.cos(angle), math.sin(angle)
    u, v = -s * fx + c * fy, c * fx + s * fy
    inside = (np.abs(u) <= t / 2) & (np.abs(v) <= length / 2)
    blurred = 1.0 - ndimage.gaussian_filter(inside.astype(float), k * sigma, mode="constant")[::k, ::k]
    bar, flanks = bar_kernels(t, length, flank, angle)
    m = bar.shape[0] // 2
    crop = blurred[n - m:n + m + 1, n - m:n + m + 1]
    expected = crop[bar > 0].mean() / crop[flanks > 0].mean()
    assert bar_ratio(t, length, flank, sigma, angle) == pytest.approx(expected, abs=0.003)


@pytest.mark.parametrize(("t", "length", "sigma"), [(0.1, 0.2, 0.045), (0.1, 0.2, 0.1), (0.05, 0.4, 0.03)])
def test_bar_fraction_is_one_minus_the_gaussian_mass_of_the_bar(t, length, sigma):
    mass = integrate.dblquad(lambda y, x: norm.pdf(x, scale=sigma) * norm.pdf(y, scale=sigma),
                             -t / 2, t / 2, -length / 2, length / 2)[0]
    assert bar_fraction(t, length, sigma) == pytest.approx(1.0 - mass, abs=1e-7)
    assert bar_fraction(t, length, 0.0) == 0.0
    assert bar_fraction(t, length, sigma) > math.exp(-((length / 2) ** 2) / (2 * sigma ** 2))  # shallower than a disc


def test_bar_kernels_turn_with_their_angle_and_keep_the_flanks_apart():
    # sizes off the half-integers, so that no cell centre lies on an edge (rounding would decide it)
    bar, flank = bar_kernels(4.3, 12.3, 3.1, 0.0)
    bar90, flank90 = bar_kernels(4.3, 12.3, 3.1, math.pi / 2)
    np.testing.assert_array_equal(np.rot90(bar) > 0, bar90 > 0)
    np.testing.assert_array_equal(np.rot90(flank) > 0, flank90 > 0)
    for deg in range(0, 180, 180 // BAR_ORIENTATIONS):
        b, f = bar_kernels(4.3, 12.3, 3.1, math.radians(deg))
        assert not np.any((b > 0) & (f > 0))
        np.testing.assert_array_equal(b, b[::-1, ::-1])  # point-symmetric: correlation is convolution
        n = b.shape[0] // 2
        u, v = _frame(b.shape, n, n, math.radians(deg))
        np.testing.assert_array_equal(b > 0, (np.abs(u) <= 2.15) & (np.abs(v) <= 6.15))
        np.testing.assert_array_equal(f > 0, (np.abs(u) > 2.15) & (np.abs(u) <= 5.25) & (np.abs(v) <= 6.15))


def _map(rng, *, obstacle, sigma_cells, deg=30.0):
    """Score of random robot positions outside a bar 10 cells thick and 30 long at the centre of
    a walled box, blurred by `sigma_cells` (a histogram, then a Gaussian filter)."""
    border = np.zeros((N, N), bool)
    border[:5], border[-5:], border[:, :5], border[:, -5:] = True, True, True, True
    pts = rng.uniform(5, N - 5, size=(N * N, 2))
    angle = math.radians(deg)
    c, s = math.cos(angle), math.sin(angle)
    u = -s * (pts[:, 1] - N / 2) + c * (pts[:, 0] - N / 2)
    v = c * (pts[:, 1] - N / 2) + s * (pts[:, 0] - N / 2)
    if obstacle:
        pts = pts[~((np.abs(u) <= 5) & (np.abs(v) <= 15))]
    hist = np.histogram2d(pts[:, 0], pts[:, 1], bins=N, range=[[0, N], [0, N]])[0]
    bu, bv = _frame((N, N), N / 2 - 0.5, N / 2 - 0.5, angle)
    return ndimage.gaussian_filter(hist, sigma_cells, mode="constant"), border, (np.abs(bu) <= 5) & (np.abs(bv) <= 15)


def _scan(score, border, sigma_cells, thickness):
    return hidden_obstacles(score, ~border, border, resolution=H, sigma_eff_m=sigma_cells * H, width_m=0.2,
                            scale=float(np.percentile(score[~border], 50)), C=LN10, sigma_p=0.3, pi_star=0.5,
                            confidence=0.9, risk=0.1, thickness_m=thickness)


@pytest.mark.parametrize("sigma", [3.0, 5.0])
def test_a_thin_obstacle_the_disc_misses_is_marked_by_the_bars(sigma):
    score, border, bar = _map(np.random.default_rng(21), obstacle=True, sigma_cells=sigma)
    disc_only = _scan(score, border, sigma, None)
    with_bars = _scan(score, border, sigma, 0.1)
    assert disc_only.cells[bar].mean() < 0.5  # a 0.2 m disc over a 0.1 m bar takes in free space
    assert with_bars.cells[bar].all() and with_bars.bar_centres > 0
    assert np.all(with_bars.cells >= disc_only.cells)  # the bars only add
    assert with_bars.cells[~border & ~bar].mean() < 0.05
    assert 0.0 < with_bars.rho < with_bars.bar_rho < 1.0  # a thin bar leaves a shallower dip


@pytest.mark.parametrize("sigma", [3.0, 5.0])
def test_without_an_obstacle_the_bars_mark_almost_nothing(sigma):
    score, border, _ = _map(np.random.default_rng(22), obstacle=False, sigma_cells=sigma)
    assert _scan(score, border, sigma, 0.1).cells[~border].mean() < 0.02


def test_a_thickness_of_the_width_or_more_tests_the_disc_alone():
    score, border, _ = _map(np.random.default_rng(21), obstacle=True, sigma_cells=3.0)
    disc = _scan(score, border, 3.0, None)
    for t in (0.2, 0.3):
        same = _scan(score, border, 3.0, t)
        np.testing.assert_array_equal(same.cells, disc.cells)
        assert same.bar_centres == 0 and math.isnan(same.bar_rho)
    with pytest.raises(ParameterError, match="thickness_m"):
        _scan(score, border, 3.0, 0.0)


def test_the_thickness_is_checked_and_off_by_default():
    assert ConfidenceParams().thinnest_obstacle_m is None
    assert ConfidenceParams(thinnest_obstacle_m=0.05).thinnest_obstacle_m == 0.05
    assert ConfidenceParams(smallest_obstacle_m=0.2).obstacle_text == "0.2 m"
    assert ConfidenceParams(smallest_obstacle_m=0.2, thinnest_obstacle_m=0.1).obstacle_text == "0.2 m (or 0.1 m thick)"
    assert ConfidenceParams(smallest_obstacle_m=0.2, thinnest_obstacle_m=0.3).obstacle_text == "0.2 m"  # discs only
    with pytest.raises(ParameterError, match="thinnest_obstacle_m"):
        ConfidenceParams(thinnest_obstacle_m=-1.0)


def test_the_detection_power_of_a_thin_obstacle_is_the_harder_shapes():
    from swarmtopo.confidence import detection_power

    s = np.linspace(0.2, 3.0, 60).reshape(6, 10)
    kw = dict(scale=2.0, C=LN10, sigma_eff_m=0.05, width_m=0.2, sigma_p=0.05, pi_star=0.12)
    disc = detection_power(s, np.ones(s.shape, bool), **kw)
    thin = detection_power(s, np.ones(s.shape, bool), thickness_m=0.1, **kw)
    assert disc.centre_fraction == pytest.approx(math.exp(-0.5 * (0.1 / 0.05) ** 2))
    assert thin.centre_fraction == pytest.approx(bar_fraction(0.1, 0.2, 0.05))
    assert thin.centre_fraction > disc.centre_fraction and thin.power < disc.power
    # a thickness of the width or more is the disc again
    assert detection_power(s, np.ones(s.shape, bool), thickness_m=0.2, **kw) == disc
