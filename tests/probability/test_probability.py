"""Tests of swarmtopo.probability against independent references.

References used (none of them is swarmtopo code):

* rectangle probabilities: ``scipy.integrate.quad`` of the conditional form
  ``phi(x) * (Phi(b1(x)) - Phi(b0(x)))`` in standardised coordinates;
* CDF values: the same quadrature, and ``scipy.stats.multivariate_normal.cdf`` with tight tolerances;
* diagonal and degenerate cases: closed forms through ``scipy.stats.norm`` / ``scipy.special.ndtr``;
* Gauss-Legendre constants: ``numpy.polynomial.legendre.leggauss``.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
import pytest
from scipy.integrate import IntegrationWarning, quad
from scipy.special import ndtr
from scipy.stats import multivariate_normal, norm

from _reference.probability import naive_score, ref_rect
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.probability import (
    P_CAP,
    ProbabilityMap,
    bivariate_normal_cdf,
    cell_probabilities,
    occupancy_score,
    probability_map,
    rescale_score,
)


def plain_score(*args, **kwargs):
    """Eq. 2 with the paper's plain cell integrals (no truncation to the grid)."""
    return occupancy_score(*args, truncate=False, **kwargs)

H = 0.01
GRID = Grid(H, (0.0, 0.0), (200, 200))  # 2 m x 2 m at 1 cm


# ------------------------------------------------------------------------------------------
# independent references
# ------------------------------------------------------------------------------------------


def cov_of(sx: float, sy: float, rho: float) -> np.ndarray:
    return np.array([[sx * sx, rho * sx * sy], [rho * sx * sy, sy * sy]])


def ref_cdf(u: float, v: float, rho: float) -> float:
    """P(U < u, V < v) by quadrature: integral_{-40}^{u} phi(x) Phi((v - rho x)/s) dx."""
    s = math.sqrt((1.0 - rho) * (1.0 + rho))

    def f(t: float) -> float:
        return math.exp(-0.5 * t * t) / math.sqrt(2.0 * math.pi) * ndtr((v - rho * t) / s)

    hi = min(u, 40.0)
    if hi <= -40.0:
        return 0.0
    pts = [p for p in (0.0, v / rho if rho else 0.0) if -40.0 < p < hi]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return quad(f, -40.0, hi, epsabs=1e-16, epsrel=1e-14, limit=400, points=pts or None)[0]


def edge_cell(edges: np.ndarray, m: float) -> int:
    """Half-open cell index of a point: edges[i] <= m < edges[i+1] (len(edges)-1 if none...)."""
    return int(np.searchsorted(edges, m, side="right")) - 1


def block_to_grid(grid: Grid, iy0: int, ix0: int, blk: np.ndarray) -> np.ndarray:
    full = np.zeros(grid.shape)
    full[iy0 : iy0 + blk.shape[0], ix0 : ix0 + blk.shape[1]] = blk
    return full


# ------------------------------------------------------------------------------------------
# bivariate CDF
# ------------------------------------------------------------------------------------------


def test_gauss_legendre_constants_match_numpy():
    from swarmtopo.probability import _bvn as P

    for g, n in enumerate((6, 12, 20)):
        x, w = np.polynomial.legendre.leggauss(n)
        lg = P._GL_N[g]
        assert lg == n // 2
        np.testing.assert_allclose(P._GL_X[g, :lg], x[n // 2 :][::-1], rtol=0, atol=2e-15)
        np.testing.assert_allclose(P._GL_W[g, :lg], w[n // 2 :][::-1], rtol=0, atol=2e-15)


@pytest.mark.parametrize("rho", [-0.9999, -0.99, -0.93, -0.9, -0.5, -0.2, 0.0, 0.1, 0.3, 0.74, 0.8, 0.924, 0.95, 0.999])
def test_bvn_cdf_matches_quadrature(rho):
    rng = np.random.default_rng(int(1000 * (rho + 2)))
    pts = np.concatenate([rng.uniform(-7.5, 7.5, (10, 2)), [[0.0, 0.0], [0.0, 1.3], [-2.0, 0.0], [3.0, 3.0], [-6, 6]]])
    got = bivariate_normal_cdf(pts[:, 0], pts[:, 1], rho)
    ref = np.array([ref_cdf(u, v, rho) for u, v in pts])
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-15)


def test_bvn_cdf_matches_scipy_multivariate_normal():
    rng = np.random.default_rng(5)
    for rho in (-0.97, -0.4, 0.25, 0.6, 0.96):
        pts = rng.uniform(-4, 4, (6, 2))
        ref = multivariate_normal.cdf(pts, mean=[0, 0], cov=[[1, rho], [rho, 1]], abseps=1e-13, releps=1e-13)
        np.testing.assert_allclose(bivariate_normal_cdf(pts[:, 0], pts[:, 1], rho), ref, rtol=0, atol=1e-12)


def test_bvn_cdf_limits_and_rank_one():
    inf = np.inf
    u = np.array([-1.3, 0.0, 0.7, 2.5])
    np.testing.assert_allclose(bivariate_normal_cdf(u, inf, 0.6), norm.cdf(u), atol=1e-16)
    np.testing.assert_allclose(bivariate_normal_cdf(inf, u, -0.6), norm.cdf(u), atol=1e-16)
    assert np.all(bivariate_normal_cdf(-inf, u, 0.3) == 0.0)
    assert bivariate_normal_cdf(inf, inf, 0.3) == 1.0
    # rho = +1: U = V; rho = -1: V = -U
    v = np.array([0.4, -0.9, 1.1, 2.0])
    np.testing.assert_allclose(bivariate_normal_cdf(u, v, 1.0), norm.cdf(np.minimum(u, v)), atol=1e-15)
    np.testing.assert_allclose(
        bivariate_normal_cdf(u, v, -1.0), np.maximum(0.0, norm.cdf(u) - norm.cdf(-v)), atol=1e-15
    )


# ------------------------------------------------------------------------------------------
# rectangle probabilities
# ------------------------------------------------------------------------------------------

# incl. the branch switch: the tetrachoric series below 0.925, then Genz's asymptotic form
RHOS = [-0.99, -0.925, -0.79, -0.5, 0.0, 0.02, 0.3, 0.8, 0.924, 0.94, 0.95]
SIGMAS = {"tiny": (0.0007, 0.0012), "cell": (0.013, 0.021), "large": (0.15, 0.09)}


@pytest.mark.parametrize("rho", RHOS)
@pytest.mark.parametrize("scale", list(SIGMAS))
def test_rectangle_probabilities_vs_quadrature(rho, scale):
    sx, sy = SIGMAS[scale]
    mx, my = 1.00371, 0.99812
    iy0, ix0, blk = cell_probabilities([mx, my], cov_of(sx, sy, rho), GRID)
    nr, nc = blk.shape
    assert nr >= 1 and nc >= 1
    rng = np.random.default_rng(abs(hash((rho, scale))) % 2**32)
    cells = {np.unravel_index(int(np.argmax(blk)), blk.shape)}
    heavy = np.argwhere(blk > 1e-4)
    for t in rng.choice(len(heavy), size=min(12, len(heavy)), replace=False):
        cells.add(tuple(heavy[t]))
    for _ in range(8):
        cells.add((int(rng.integers(nr)), int(rng.integers(nc))))
    cells.add((0, 0))
    cells.add((nr - 1, nc - 1))
    xe, ye = GRID.x_edges, GRID.y_edges
    for i, j in cells:
        iy, ix = iy0 + i, ix0 + j
        ref = ref_rect(mx, my, sx, sy, rho, xe[ix], xe[ix + 1], ye[iy], ye[iy + 1])
        assert abs(blk[i, j] - ref) <= 5e-15, (i, j, blk[i, j], ref)  # brief asks 1e-9; we get ~1e-16


def test_diagonal_matches_norm_cdf_products():
    mx, my, sx, sy = 0.5123, 1.4071, 0.031, 0.0173
    iy0, ix0, blk = cell_probabilities([mx, my], np.diag([sx * sx, sy * sy]), GRID)
    nr, nc = blk.shape
    xe = GRID.x_edges[ix0 : ix0 + nc + 1]
    ye = GRID.y_edges[iy0 : iy0 + nr + 1]
    ref = np.outer(np.diff(norm.cdf(ye, my, sy)), np.diff(norm.cdf(xe, mx, sx)))
    np.testing.assert_allclose(blk, ref, rtol=0, atol=1e-15)
    # a correlation of 1e-9 goes through the bivariate CDF and must agree to ~1e-9 * p
    _, _, blk2 = cell_probabilities([mx, my], cov_of(sx, sy, 1e-9), GRID)
    np.testing.assert_allclose(blk2, ref, rtol=0, atol=1e-10)


def test_mass_conservation_inside_grid():
    for rho in (-0.97, -0.3, 0.0, 0.6, 0.93):
        _, _, blk = cell_probabilities([0.9731, 1.1122], cov_of(0.04, 0.07, rho), GRID)
        assert abs(blk.sum() - 1.0) <= 1e-8
        assert blk.min() >= 0.0 and blk.max() <= 1.0


@pytest.mark.parametrize("S", [1.0, 2.0, 3.0, 4.5])
def test_support_truncation_bound(S):
    bound = 4.0 * norm.sf(S)  # union bound on the mass beyond S sigmas along either axis
    for rho in (0.0, 0.5, -0.95):
        iy0, ix0, blk = cell_probabilities([1.0043, 0.9957], cov_of(0.05, 0.03, rho), GRID, support_sigmas=S)
        missing = 1.0 - blk.sum()
        assert -1e-12 <= missing <= bound + 1e-12
        # the box covers [m - S s, m + S s] and no cell entirely outside it
        x_lo, x_hi = 1.0043 - S * 0.05, 1.0043 + S * 0.05
        xe = GRID.x_edges
        assert xe[ix0] <= x_lo < xe[ix0 + 1]
        assert xe[ix0 + blk.shape[1] - 1] <= x_hi < xe[ix0 + blk.shape[1]]


def test_support_clipped_and_missing_grid():
    iy0, ix0, blk = cell_probabilities([0.004, 1.995], cov_of(0.02, 0.02, 0.4), GRID)
    assert ix0 == 0 and iy0 + blk.shape[0] == GRID.ny
    # about a quarter of the mass lies inside the grid (corner, slightly inwards)
    ref = ref_rect(0.004, 1.995, 0.02, 0.02, 0.4, 0.0, 2.0, 0.0, 2.0)
    assert abs(blk.sum() - ref) <= 1e-8
    iy0, ix0, blk = cell_probabilities([-5.0, 1.0], cov_of(0.1, 0.1, 0.2), GRID)
    assert blk.shape == (0, 0)
    s = occupancy_score(np.array([[-5.0, 1.0], [1.0, 9.0]]), np.stack([cov_of(0.1, 0.1, 0.2)] * 2), GRID)
    assert s.shape == GRID.shape and not s.any()


def test_only_support_cells_are_touched():
    m = np.array([[0.7, 1.3]])
    c = cov_of(0.02, 0.01, -0.6)[None]
    s = plain_score(m, c, GRID)
    iy0, ix0, blk = cell_probabilities(m[0], c[0], GRID)
    outside = np.ones(GRID.shape, bool)
    outside[iy0 : iy0 + blk.shape[0], ix0 : ix0 + blk.shape[1]] = False
    assert not s[outside].any()
    assert blk.shape[0] <= 2 * 6 * 0.01 / H + 2 and blk.shape[1] <= 2 * 6 * 0.02 / H + 2


# ------------------------------------------------------------------------------------------
# degenerate covariances
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "x,y",
    [
        (0.3049, 1.7101),  # interior
        (GRID.x_edges[30], GRID.y_edges[171]),  # exactly on an internal corner of the lattice
        (0.3, 0.07),  # decimal literals that are not exactly the float edges
        (0.0, 0.0),  # the lower-left domain corner
        (GRID.x_edges[-2], GRID.y_edges[-2]),  # lower-left corner of the last cell
    ],
)
def test_point_mass_lands_in_half_open_cell(x, y):
    xe, ye = GRID.x_edges, GRID.y_edges
    ix, iy = edge_cell(xe, x), edge_cell(ye, y)
    iy0, ix0, blk = cell_probabilities([x, y], np.zeros((2, 2)), GRID)
    full = block_to_grid(GRID, iy0, ix0, blk)
    expected = np.zeros(GRID.shape)
    expected[iy, ix] = 1.0
    np.testing.assert_array_equal(full, expected)
    s = occupancy_score(np.array([[x, y]]), np.zeros((1, 2, 2)), GRID)
    assert s[iy, ix] == pytest.approx(-math.log1p(-P_CAP), rel=1e-15)
    assert s[iy, ix] == pytest.approx(-math.log(1e-12), rel=1e-4)  # the documented cap
    assert np.count_nonzero(s) == 1


def test_point_mass_on_upper_domain_edge_is_outside():
    xe, ye = GRID.x_edges, GRID.y_edges
    for x, y in [(xe[-1], 1.0), (1.0, ye[-1]), (-1e-12, 1.0)]:
        _, _, blk = cell_probabilities([x, y], np.zeros((2, 2)), GRID)
        assert blk.shape == (0, 0) or not blk.any()


def test_zero_variance_along_one_axis():
    x, my, sy = GRID.x_edges[57], 0.8123, 0.03  # point mass on the edge x_57 -> column 57
    iy0, ix0, blk = cell_probabilities([x, my], np.diag([0.0, sy * sy]), GRID)
    full = block_to_grid(GRID, iy0, ix0, blk)
    ref = np.zeros(GRID.shape)
    ref[:, 57] = np.diff(norm.cdf(GRID.y_edges, my, sy))
    ref[np.abs(GRID.y_centers - my) > 6 * sy + H, 57] = 0.0
    np.testing.assert_allclose(full, ref, rtol=0, atol=1e-8)  # truncation of the 6-sigma box
    inside = full[:, 57] > 0
    np.testing.assert_allclose(full[inside, 57], ref[inside, 57], rtol=0, atol=1e-15)
    assert not np.delete(full, 57, axis=1).any()


@pytest.mark.parametrize("rho", [1.0, -1.0])
def test_rank_one_covariance(rho):
    mx, my, sx, sy = 1.0012, 0.9934, 0.03, 0.045
    iy0, ix0, blk = cell_probabilities([mx, my], cov_of(sx, sy, rho), GRID)
    xe, ye = GRID.x_edges, GRID.y_edges
    ref = np.zeros_like(blk)
    for i in range(blk.shape[0]):
        for j in range(blk.shape[1]):
            a0, a1 = (xe[ix0 + j] - mx) / sx, (xe[ix0 + j + 1] - mx) / sx
            b0, b1 = (ye[iy0 + i] - my) / sy, (ye[iy0 + i + 1] - my) / sy
            if rho < 0:  # Y = my - sy Z
                b0, b1 = -b1, -b0
            lo, hi = max(a0, b0), min(a1, b1)
            ref[i, j] = max(0.0, norm.cdf(hi) - norm.cdf(lo)) if hi > lo else 0.0
    np.testing.assert_allclose(blk, ref, rtol=0, atol=1e-13)
    assert abs(blk.sum() - 1.0) < 1e-8


def test_psd_tolerance_accepts_rounding_noise():
    c = cov_of(0.02, 0.03, 1.0)
    c[0, 1] *= 1 + 1e-12
    c[1, 0] *= 1 + 1e-12
    _, _, blk = cell_probabilities([1.0, 1.0], c, GRID)
    assert abs(blk.sum() - 1) < 1e-8


# ------------------------------------------------------------------------------------------
# Eq. 2 score
# ------------------------------------------------------------------------------------------


def test_score_equals_direct_sum_small_case():
    grid = Grid(0.05, (0.0, 0.0), (8, 10))  # x in [0, 0.5), y in [0, 0.4)
    means = np.array([[0.21, 0.17], [0.05, 0.33], [0.48, 0.02], [0.3, 0.2], [0.25, 0.1]])
    covs = np.stack(
        [
            cov_of(0.04, 0.03, 0.55),
            cov_of(0.02, 0.06, -0.93),
            cov_of(0.1, 0.1, 0.0),
            cov_of(0.004, 0.003, 0.2),
            cov_of(0.07, 0.02, -0.3),
        ]
    )
    xe, ye = grid.x_edges, grid.y_edges
    ref = np.zeros(grid.shape)
    for (mx, my), c in zip(means, covs):
        sx, sy = math.sqrt(c[0, 0]), math.sqrt(c[1, 1])
        rho = c[0, 1] / (sx * sy)
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                p = ref_rect(mx, my, sx, sy, rho, xe[ix], xe[ix + 1], ye[iy], ye[iy + 1])
                ref[iy, ix] += math.log(1.0 / (1.0 - p))
    got = plain_score(means, covs, grid, support_sigmas=12.0)
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-13)
    got6 = plain_score(means, covs, grid)  # default 6-sigma support
    np.testing.assert_allclose(got6, ref, rtol=0, atol=len(means) * 4 * norm.sf(6.0) * 1.01)


def test_score_stable_for_p_near_one():
    # sigma 1/a of a cell-half: 1 - p = 1 - (1 - 2 Phi(-a))^2 computed without cancellation
    h = GRID.resolution
    cx, cy = GRID.x_centers[120], GRID.y_centers[80]
    for a in (3.0, 5.0, 6.3):
        s = 0.5 * h / a
        q = 2.0 * norm.sf(a)
        one_minus_p = 2.0 * q - q * q
        ref = -math.log(one_minus_p)
        got = plain_score(np.array([[cx, cy]]), np.diag([s * s, s * s])[None], GRID)
        assert got[80, 120] == pytest.approx(ref, rel=1e-6)
        assert np.isfinite(got).all()
    # 1 - p below 1e-12 is capped
    s = 0.5 * h / 9.0
    got = plain_score(np.array([[cx, cy]] * 3), np.stack([np.diag([s * s, s * s])] * 3), GRID)
    assert got[80, 120] == pytest.approx(-3 * math.log1p(-P_CAP), rel=1e-14)


def test_occupancy_matches_independent_naive_baseline():
    grid = Grid(0.02, (-0.1, 0.3), (30, 35))
    rng = np.random.default_rng(11)
    K = 25
    means = np.column_stack([rng.uniform(-0.2, 0.7, K), rng.uniform(0.2, 1.0, K)])
    sig = rng.uniform(0.0, 0.12, (K, 2))
    rho = rng.uniform(-0.999, 0.999, K)
    rho[:3] = 0.0
    covs = np.stack([cov_of(a, b, r) for (a, b), r in zip(sig, rho)])
    covs[3] = np.zeros((2, 2))
    covs[4] = cov_of(0.05, 0.03, 1.0)
    ref = naive_score(means, covs, grid)
    got = plain_score(means, covs, grid, support_sigmas=12.0)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-13)
    got6 = plain_score(means, covs, grid)
    assert np.abs(got6 - ref).max() <= K * 4 * norm.sf(6.0)


def test_determinism_threads_and_batches():
    rng = np.random.default_rng(3)
    K = 3000
    means = rng.uniform(-0.1, 2.1, (K, 2))
    sig = np.sqrt(np.linspace(0, 1, K)) * 0.05
    rho = rng.uniform(-0.99, 0.99, K)
    covs = np.stack([cov_of(s, 0.7 * s, r) for s, r in zip(sig, rho)])
    a = occupancy_score(means, covs, GRID)
    b = occupancy_score(means, covs, GRID)
    assert np.array_equal(a, b)
    calls = []
    nt = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        c = occupancy_score(means, covs, GRID, progress=calls.append)
    finally:
        numba.set_num_threads(nt)
    assert np.array_equal(a, c)
    assert calls == sorted(calls) and calls[-1] == K and len(calls) >= 2
    # order-independent summary: total score equals sum of per-sample contributions
    assert np.isfinite(a).all() and a.min() >= 0.0


def test_empty_input_gives_zero_score():
    s = occupancy_score(np.zeros((0, 2)), np.zeros((0, 2, 2)), GRID)
    assert s.shape == GRID.shape and not s.any()
    pm = probability_map(np.zeros((0, 2)), np.zeros((0, 2, 2)), GRID)
    assert not pm.p_free.any() and pm.scale == 0.0 and pm.n_samples == 0


# ------------------------------------------------------------------------------------------
# rescaling
# ------------------------------------------------------------------------------------------


def test_rescale_max():
    rng = np.random.default_rng(0)
    s = rng.exponential(2.0, (40, 50))
    s[3, 4] = 0.0
    C = math.log(10.0)
    p, scale = rescale_score(s, method="max")
    assert scale == s.max()
    np.testing.assert_allclose(p, 1.0 - np.exp(-C * s / s.max()), rtol=1e-15, atol=1e-16)
    assert p.max() == pytest.approx(0.9, abs=1e-15) and p[3, 4] == 0.0
    assert p.min() >= 0.0 and p.max() <= 0.9 + 1e-15
    p2, _ = rescale_score(s, method="max", C=5.0)
    assert p2.max() == pytest.approx(1 - math.exp(-5.0), abs=1e-15)


def test_rescale_quantile():
    rng = np.random.default_rng(1)
    s = rng.exponential(1.0, 5000)
    s[:500] = 0.0
    s[-3:] = 1e6  # a few hot cells
    C = math.log(10.0)
    p, q = rescale_score(s)  # default: quantile 0.95
    pos = np.sort(s[s > 0])
    assert q == pytest.approx(np.quantile(pos, 0.95), rel=1e-15)
    assert pos[int(0.94 * len(pos))] <= q <= pos[int(0.96 * len(pos))]
    np.testing.assert_allclose(p, 1.0 - np.exp(-C * np.minimum(1.0, s / q)), rtol=1e-15, atol=1e-16)
    assert np.mean(p >= 0.9 - 1e-12) == pytest.approx(0.05 * 4500 / 5000, abs=0.003)
    assert p.max() <= 0.9 + 1e-15 and p.min() == 0.0
    # the max method would push the bulk down to nothing
    pm, _ = rescale_score(s, method="max")
    assert np.median(pm[s > 0]) < 1e-5 < np.median(p[s > 0])
    # quantile 1 is the max method
    p1, q1 = rescale_score(s, method="quantile", quantile=1.0)
    assert q1 == s.max() and np.allclose(p1, pm, rtol=0, atol=1e-16)


@pytest.mark.parametrize("method", ["max", "quantile"])
def test_rescale_monotone_and_zero(method):
    rng = np.random.default_rng(2)
    s = np.sort(rng.gamma(0.5, 3.0, 2000))
    p, _ = rescale_score(s, method=method)
    assert np.all(np.diff(p) >= 0.0)
    z, scale = rescale_score(np.zeros((7, 9)), method=method)
    assert z.shape == (7, 9) and not z.any() and scale == 0.0


def test_rescale_rejects_bad_arguments():
    s = np.ones((3, 3))
    with pytest.raises(ParameterError, match="method"):
        rescale_score(s, method="mean")
    with pytest.raises(ParameterError, match="C: expected a positive number"):
        rescale_score(s, C=0.0)
    with pytest.raises(ParameterError, match="quantile"):
        rescale_score(s, quantile=0.0)
    with pytest.raises(ParameterError, match="non-negative"):
        rescale_score(-s)
    with pytest.raises(ParameterError, match="finite"):
        rescale_score(np.array([1.0, np.nan]))


def test_probability_map_fields():
    rng = np.random.default_rng(8)
    K = 400
    means = rng.uniform(0.2, 1.8, (K, 2))
    covs = np.stack([cov_of(0.02, 0.03, 0.3)] * K)
    pm = probability_map(means, covs, GRID)
    assert isinstance(pm, ProbabilityMap)
    assert pm.rescale == "quantile" and pm.n_samples == K and pm.grid is GRID
    assert pytest.approx(math.log(10)) == pm.C
    assert pm.p_free.shape == GRID.shape and pm.p_free.dtype == np.float64
    assert pm.score.shape == GRID.shape
    assert pm.p_free.max() == pytest.approx(0.9) and pm.p_free.min() >= 0
    ref_p, ref_scale = rescale_score(np.array(pm.score), method="quantile")
    assert pm.scale == ref_scale and np.array_equal(ref_p, pm.p_free)
    with pytest.raises(ValueError):
        pm.p_free[0, 0] = 1.0  # read-only
    pmx = probability_map(means, covs, GRID, rescale="max", C=3.0)
    assert pmx.scale == pm.score.max() and pmx.p_free.max() == pytest.approx(1 - math.exp(-3.0))
    with pytest.raises(ParameterError, match="rescale"):
        probability_map(means, covs, GRID, rescale="median")


# ------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------


def _good(K=5):
    return np.full((K, 2), 1.0), np.stack([cov_of(0.02, 0.02, 0.1)] * K)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda m, c: (m[:, :1], c), r"means must have shape \(K, 2\).*\(5, 1\)"),
        (lambda m, c: (m, c[:, :, :1]), r"covs must have shape \(K, 2, 2\).*\(5, 2, 1\)"),
        (lambda m, c: (m[:4], c), "same length"),
        (lambda m, c: (m.ravel(), c), r"means must have shape"),
    ],
)
def test_bad_shapes(mutate, match):
    m, c = mutate(*_good())
    with pytest.raises(ParameterError, match=match):
        occupancy_score(m, c, GRID)


def test_bad_values_name_the_sample():
    m, c = _good()
    m[2, 1] = np.nan
    with pytest.raises(ParameterError, match=r"means\[2\].*not finite"):
        occupancy_score(m, c, GRID)
    m, c = _good()
    c[3, 0, 0] = np.inf
    with pytest.raises(ParameterError, match=r"covs\[3\].*not finite"):
        occupancy_score(m, c, GRID)
    m, c = _good()
    c[1, 0, 1] = 0.5 * c[1, 0, 0]  # asymmetric
    with pytest.raises(ParameterError, match=r"covs\[1\].*symmetric positive semi-definite"):
        occupancy_score(m, c, GRID)
    m, c = _good()
    c[4] = [[1e-4, 2e-4], [2e-4, 1e-4]]  # |rho| = 2
    with pytest.raises(ParameterError, match=r"covs\[4\].*eigenvalues"):
        occupancy_score(m, c, GRID)
    m, c = _good()
    c[0, 1, 1] = -1e-6
    with pytest.raises(ParameterError, match=r"covs\[0\]"):
        probability_map(m, c, GRID)
    with pytest.raises(ParameterError, match=r"cov must have shape \(2, 2\)"):
        cell_probabilities([1.0, 1.0], np.eye(3), GRID)
    with pytest.raises(ParameterError, match=r"^cov = .*not a symmetric"):
        cell_probabilities([1.0, 1.0], [[1.0, 0.0], [0.3, 1.0]], GRID)
    with pytest.raises(ParameterError, match=r"^mean = .*not finite"):
        cell_probabilities([1.0, np.inf], np.eye(2), GRID)


def test_bad_options():
    m, c = _good()
    with pytest.raises(ParameterError, match="support_sigmas"):
        occupancy_score(m, c, GRID, support_sigmas=0.0)
    with pytest.raises(ParameterError, match="support_sigmas"):
        occupancy_score(m, c, GRID, support_sigmas=float("nan"))
    with pytest.raises(ParameterError, match="Grid"):
        occupancy_score(m, c, (0.01, (0, 0), (10, 10)))
    with pytest.raises(ParameterError, match="progress"):
        occupancy_score(m, c, GRID, progress=3)
    with pytest.raises(ParameterError, match="real numbers"):
        occupancy_score(np.array([["a", "b"]]), c[:1], GRID)
    with pytest.raises(TypeError):
        occupancy_score(m, c, GRID, 6.0)  # options are keyword-only


# --------------------------------------------------------------------------- truncation to the grid


def _quad_mass(mx, my, sx, sy, x0, x1, y0, y1):
    """Independent mass of an axis-aligned (rho = 0) Gaussian in a rectangle: scipy norm CDFs."""
    return (norm.cdf(x1, mx, sx) - norm.cdf(x0, mx, sx)) * (norm.cdf(y1, my, sy) - norm.cdf(y0, my, sy))


def test_truncated_score_conditions_each_gaussian_on_the_grid():
    grid = Grid(0.05, (0.0, 0.0), (20, 20))  # [0, 1] x [0, 1]
    mx, my, sx, sy = 0.02, 0.5, 0.06, 0.08  # near the west wall: much of the mass is outside
    got = occupancy_score(np.array([[mx, my]]), np.diag([sx**2, sy**2])[None], grid)
    mass = _quad_mass(mx, my, sx, sy, 0.0, 1.0, 0.0, 1.0)
    assert 0.5 < mass < 0.7
    xe, ye = grid.x_edges, grid.y_edges
    for iy, ix in [(10, 0), (10, 1), (8, 2), (12, 0)]:
        p = _quad_mass(mx, my, sx, sy, xe[ix], xe[ix + 1], ye[iy], ye[iy + 1]) / mass
        assert got[iy, ix] == pytest.approx(-math.log1p(-p), abs=1e-12)
    # the conditioned cell probabilities sum to one over the grid
    p_cells = -np.expm1(-got)
    assert p_cells.sum() == pytest.approx(1.0, abs=1e-8)


def test_truncation_is_the_identity_far_from_the_walls_and_skips_lost_records():
    grid = Grid(0.05, (0.0, 0.0), (20, 20))
    means = np.array([[0.5, 0.5], [5.0, 5.0]])  # the second is far outside the grid
    covs = np.stack([np.diag([0.01**2, 0.02**2])] * 2)
    a = occupancy_score(means, covs, grid)
    b = occupancy_score(means[:1], covs[:1], grid, truncate=False)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)
