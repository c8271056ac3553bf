"""The tetrachoric series of the correlated cell probabilities against independent references.

* Cramér's bound on the normalised Hermite functions, which sets where the series is cut: scipy's
  ``eval_hermitenorm`` and ``gammaln``;
* the series itself: the bivariate normal density's Mehler expansion is checked through the cell
  probabilities, against ``scipy.integrate.quad`` (in ``test_probability.py``) and here against
  Genz's Gauss-Legendre rule, the other branch of the same kernel, over random Gaussians.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import eval_hermitenorm, gammaln

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.probability import occupancy_score
from swarmtopo.probability._kernels import _CRAMER, _NMAX, SERIES_RHO, _series_terms, _single_block
from swarmtopo.probability._records import accumulate_score, prepare_records


def test_cramer_bound_holds_for_every_term_the_series_uses():
    z = np.linspace(-12.0, 12.0, 2401)
    worst = 0.0
    checked = 0
    top = min(_NMAX, 300)  # beyond, scipy's He_n overflows everywhere; Cramer's inequality holds for all n
    for n in range(top):  # h_{n+1} = phi He_n / sqrt(n!), in logs (He_n overflows before h_{n+1} does)
        with np.errstate(over="ignore", divide="ignore"):
            he = eval_hermitenorm(n, z)
        ok = np.isfinite(he) & (he != 0.0)
        if not ok.any():
            continue
        log_h = np.log(np.abs(he[ok])) - 0.5 * z[ok] ** 2 - 0.5 * np.log(2.0 * np.pi) - 0.5 * gammaln(n + 1.0)
        worst = max(worst, float(np.exp(log_h.max())))
        checked += int(ok.sum())
    assert checked > 0.9 * top * z.size
    assert 0.3 < worst <= np.sqrt(_CRAMER) / 2.0  # |h| <= k / sqrt(2 pi): a cell difference's product <= _CRAMER


@pytest.mark.parametrize("ar", [1e-6, 0.02, 0.32, 0.5, 0.73, SERIES_RHO])
def test_term_count_is_the_smallest_meeting_the_tail_bound(ar):
    n = _series_terms(ar)
    tail = lambda m: _CRAMER * ar ** (m + 1) / ((m + 1) * (1.0 - ar))  # noqa: E731
    assert tail(n) <= 1e-17 < (tail(n - 1) if n > 1 else np.inf)
    assert n <= _NMAX


def _random_gaussians(rng, k, rho_max):
    mx = rng.uniform(0.3, 0.7, k)
    my = rng.uniform(0.3, 0.7, k)
    sx = rng.uniform(0.004, 0.06, k)
    sy = rng.uniform(0.004, 0.06, k)
    rho = rng.uniform(-rho_max, rho_max, k)
    return mx, my, sx, sy, rho


def test_series_cells_match_gauss_legendre_cells():
    rng = np.random.default_rng(20261224)
    xe = np.linspace(0.0, 1.0, 101)
    worst = 0.0
    for mx, my, sx, sy, rho in zip(*_random_gaussians(rng, 60, SERIES_RHO), strict=True):
        a = _single_block(mx, my, sx, sy, rho, xe, xe, 0, 99, 0, 99, SERIES_RHO)  # series (|rho| < 0.8)
        b = _single_block(mx, my, sx, sy, rho, xe, xe, 0, 99, 0, 99, 0.0)  # Gauss-Legendre alone
        worst = max(worst, float(np.abs(a - b).max()))
        assert abs(a.sum() - b.sum()) <= 1e-13
    assert worst <= 1e-15


def test_scores_with_and_without_the_series_agree():
    rng = np.random.default_rng(7)
    grid = Grid(0.01, (0.0, 0.0), (100, 100))
    mx, my, sx, sy, rho = _random_gaussians(rng, 300, 0.99)  # both branches
    means = np.column_stack([mx, my])
    covs = np.empty((300, 2, 2))
    covs[:, 0, 0] = sx * sx
    covs[:, 1, 1] = sy * sy
    covs[:, 0, 1] = covs[:, 1, 0] = rho * sx * sy
    rec = prepare_records(means, covs, grid, support_sigmas=6.0, truncate=True)
    idx = np.arange(300)
    gl = np.zeros(grid.shape)
    accumulate_score(rec, idx, gl, series_rho=0.0)
    fast = occupancy_score(means, covs, grid)
    np.testing.assert_allclose(fast, gl, rtol=1e-13, atol=1e-15)
    with pytest.raises(ParameterError, match=r"series_rho: expected a number in \[0, 0.925\], got 0.95"):
        accumulate_score(rec, idx, gl, series_rho=0.95)
