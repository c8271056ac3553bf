"""Detection power: would the map have counted its smallest obstacle?

The model is checked against independent references: the Gaussian mass of a disc against
scipy's chi-square distribution, other shapes of the same width against scipy's normal CDF, and
the predicted persistence against the barcode that persistent homology computes on a map blurred
numerically (``scipy.ndimage.gaussian_filter``) around a disc obstacle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage
from scipy.special import ndtr
from scipy.stats import chi2, norm

from swarmtopo.confidence import centre_fraction, detection_power
from swarmtopo.errors import ParameterError
from swarmtopo.topology import feature_threshold, persistent_homology

LN10 = math.log(10.0)


def p_of(s, scale, C=LN10):
    return -np.expm1(-C * np.minimum(1.0, np.asarray(s, dtype=float) / scale))


@given(st.floats(0.05, 1.0), st.floats(0.01, 0.5))
def test_centre_fraction_is_the_gaussian_mass_outside_the_disc(width, sigma):
    # |X|^2 / sigma^2 of a 2-D standard Gaussian is chi-square with 2 degrees of freedom
    outside = chi2.sf((0.5 * width / sigma) ** 2, df=2)
    assert centre_fraction(width, sigma) == pytest.approx(outside, rel=1e-9, abs=1e-300)


@given(st.floats(0.05, 1.0), st.floats(0.01, 0.5), st.floats(1.0, 10.0))
def test_the_disc_is_the_hardest_obstacle_of_its_width(width, sigma, aspect):
    # a square of side w and a w x (aspect w) rectangle centred on the cell block more mass
    inside_x = norm.cdf(0.5 * width / sigma) - norm.cdf(-0.5 * width / sigma)
    inside_y = norm.cdf(0.5 * aspect * width / sigma) - norm.cdf(-0.5 * aspect * width / sigma)
    assert 1.0 - inside_x * inside_y <= centre_fraction(width, sigma) + 1e-12


def test_centre_fraction_checks_its_arguments():
    assert centre_fraction(0.3, 0.0) == 0.0
    with pytest.raises(ParameterError, match="width_m"):
        centre_fraction(0.0, 0.1)
    with pytest.raises(ParameterError, match="sigma_eff_m"):
        centre_fraction(0.3, -0.1)


def blurred_disc_map(width_m, sigma_m, level, h=0.005, n=201):
    """A free level `level` x `scale` around a disc obstacle, convolved numerically with the blur."""
    yy, xx = (np.mgrid[0:n, 0:n] - n // 2) * h
    free = (np.hypot(xx, yy) > 0.5 * width_m).astype(float)
    blurred = ndimage.gaussian_filter(free, sigma=sigma_m / h, mode="nearest", truncate=6.0)
    return level * blurred


@pytest.mark.parametrize(("width", "sigma", "level"), [(0.2, 0.073, 0.8), (0.2, 0.05, 0.6), (0.3, 0.1, 1.0),
                                                       (0.2, 0.1, 0.5)])
def test_predicted_depth_is_the_barcode_of_a_numerically_blurred_obstacle(width, sigma, level):
    scale = 1.0
    score = blurred_disc_map(width, sigma, level)
    p = p_of(score, scale)
    bc = persistent_homology(p, delta_min=0.1, delta_max=0.9)
    h1 = [b for b in bc.bars if b.dim == 1]
    assert len(h1) == 1  # one hole: the obstacle
    # delta = 1 - p_free: the ring enters at 1 - p(s), the centre at 1 - p(g s) (never, for an arrow)
    death = 0.9 if h1[0].death is None else min(h1[0].death, 0.9)
    measured = death - max(h1[0].birth, 0.1)
    # the model: born at the free level p(s), dies at p(g s)
    g = centre_fraction(width, sigma)
    predicted = min(float(p_of(level, scale)), 0.9) - max(float(p_of(g * level, scale)), 0.1)
    assert measured == pytest.approx(predicted, abs=0.02)
    # and the detection power of a noise-free map is whether that depth beats the threshold
    sp, ps = 0.02, 0.07
    d = detection_power(np.full((3, 3), level * scale), np.ones((3, 3), bool), scale=scale, C=LN10,
                        sigma_eff_m=sigma, width_m=width, sigma_p=sp, pi_star=ps)
    centre = float(p_of(g * level, scale))
    thr = feature_threshold(ps, sp, arrow=centre < 0.1)
    assert d.power == pytest.approx(float(ndtr((predicted - thr) / (math.sqrt(2) * sp))), rel=1e-9)
    assert d.centre_fraction == pytest.approx(g) and d.cells == 9


def test_power_is_the_mean_chance_over_the_explored_free_cells_only():
    score = np.array([[1.0, 0.5], [0.2, 5.0]])
    mask = np.array([[True, True], [True, False]])
    kw = dict(scale=1.0, C=LN10, sigma_eff_m=0.07, width_m=0.2, sigma_p=0.05, pi_star=0.18)
    d = detection_power(score, mask, **kw)
    singles = [detection_power(np.array([[s]]), np.ones((1, 1), bool), **kw).power for s in (1.0, 0.5, 0.2)]
    assert d.power == pytest.approx(np.mean(singles), rel=1e-12) and d.cells == 3
    assert detection_power(score, np.zeros((2, 2), bool), **kw).power == 0.0


@settings(max_examples=40)
@given(st.floats(0.01, 0.2), st.floats(0.01, 0.2), st.floats(0.2, 1.5))
def test_more_blur_or_more_noise_never_helps(sigma, sigma_p, level):
    kw = dict(scale=1.0, C=LN10, width_m=0.25, pi_star=2.58 * math.sqrt(2) * sigma_p)
    s, m = np.full((2, 2), level), np.ones((2, 2), bool)
    base = detection_power(s, m, sigma_eff_m=sigma, sigma_p=sigma_p, **kw).power
    assert detection_power(s, m, sigma_eff_m=1.5 * sigma, sigma_p=sigma_p, **kw).power <= base + 1e-12
    noisier = dict(kw, pi_star=2.58 * math.sqrt(2) * 1.5 * sigma_p)
    assert detection_power(s, m, sigma_eff_m=sigma, sigma_p=1.5 * sigma_p, **noisier).power <= base + 1e-12


def test_a_saturated_map_loses_a_faint_obstacle():
    # far above the scale, the centre's score g s saturates too: p_free's clip hides the obstacle
    kw = dict(scale=1.0, C=LN10, sigma_eff_m=0.073, width_m=0.2, sigma_p=0.06, pi_star=0.22)
    m = np.ones((1, 1), bool)
    assert detection_power(np.full((1, 1), 0.8), m, **kw).power > detection_power(np.full((1, 1), 3.0), m, **kw).power


@pytest.mark.parametrize(("kw", "field"), [
    (dict(scale=0.0), "scale"), (dict(C=-1.0), "C"), (dict(sigma_p=-0.1), "sigma_p"),
    (dict(pi_star=float("nan")), "pi_star"), (dict(width_m=0.0), "width_m"),
])
def test_detection_power_checks_its_arguments(kw, field):
    args = dict(scale=1.0, C=LN10, sigma_eff_m=0.07, width_m=0.2, sigma_p=0.05, pi_star=0.18)
    args.update(kw)
    with pytest.raises(ParameterError, match=field):
        detection_power(np.ones((2, 2)), np.ones((2, 2), bool), **args)


def test_the_mask_must_match_the_score():
    args = dict(scale=1.0, C=LN10, sigma_eff_m=0.07, width_m=0.2, sigma_p=0.05, pi_star=0.18)
    with pytest.raises(ParameterError, match="explored_free"):
        detection_power(np.ones((2, 2)), np.ones((3, 2), bool), **args)
