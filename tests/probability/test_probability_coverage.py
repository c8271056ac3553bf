"""Coverage map: Poisson visits of localised records, against a brute-force reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.probability import Coverage, blur_sigma, coverage_map, median_step


def iso(sigmas) -> np.ndarray:
    s = np.asarray(sigmas, dtype=np.float64)
    return s[:, None, None] ** 2 * np.eye(2)[None]


def walks(n_robots: int, grid: Grid, *, step=0.02, sigma=0.01, n_steps=None, seed=0):
    """Robots walking straight rows (one row of cells each) at a fixed step, all with the same sigma."""
    rng = np.random.default_rng(seed)
    width = grid.nx * grid.resolution
    n_steps = n_steps or int(width / step)
    means, robot, t = [], [], []
    for r in range(n_robots):
        y = grid.origin[1] + (rng.integers(grid.ny) + 0.5) * grid.resolution
        x = grid.origin[0] + 0.5 * step + step * np.arange(n_steps)
        means.append(np.c_[x, np.full(n_steps, y)])
        robot.append(np.full(n_steps, r))
        t.append(np.arange(n_steps, dtype=float))
    m = np.concatenate(means)
    return m, iso(np.full(len(m), sigma)), np.concatenate(robot), np.concatenate(t)


def run(grid, means, covs, robot, t) -> Coverage:
    return coverage_map(np.zeros(grid.shape), means, covs, robot, t, grid)


def brute_force_expected(grid, means, covs, robot, t) -> tuple[np.ndarray, float, float]:
    """The model written out cell by cell: sigma_eff, L, weights, counts and a direct convolution."""
    h = grid.resolution
    sig = np.sqrt(0.5 * (covs[:, 0, 0] + covs[:, 1, 1]))
    sigma_eff = max(math.sqrt(2.0) * float(np.median(sig)), h / math.sqrt(2.0 * math.pi))
    steps = []
    for r in np.unique(robot):
        idx = np.flatnonzero(robot == r)
        idx = idx[np.argsort(t[idx], kind="stable")]
        steps += [math.dist(means[a], means[b]) for a, b in zip(idx[:-1], idx[1:])]
    L = max(2.0 * sigma_eff, float(np.median(steps)) if steps else 0.0)
    counts = np.zeros(grid.shape)
    for (x, y), s in zip(means, sig):
        w = 1.0 if s == 0 else 1.0 - math.exp(-L * L / (2.0 * s * s))
        counts[int((y - grid.origin[1]) // h), int((x - grid.origin[0]) // h)] += w
    s = L / h
    r = int(4.0 * s + 0.5)  # the kernel's truncation radius, cells (per axis)
    ny, nx = grid.shape
    out = np.zeros(grid.shape)
    for iy in range(ny):
        for ix in range(nx):
            num = den = 0.0
            for jy in range(max(0, iy - r), min(ny, iy + r + 1)):
                for jx in range(max(0, ix - r), min(nx, ix + r + 1)):
                    k = math.exp(-((jy - iy) ** 2 + (jx - ix) ** 2) / (2.0 * s * s))
                    num += k * counts[jy, jx]
                    den += k
            out[iy, ix] = num / den
    return out * 2.0 * math.pi * (sigma_eff / h) ** 2, sigma_eff, L


@pytest.mark.parametrize("seed", [0, 1])
def test_smoothing_matches_a_brute_force_convolution(seed):
    grid = Grid(0.01, (0.3, -0.2), (9, 13))
    rng = np.random.default_rng(seed)
    K = 40
    means = np.c_[rng.uniform(0.3, 0.43, K), rng.uniform(-0.2, -0.11, K)]
    covs = iso(rng.uniform(0.0, 0.03, K))
    covs[:5] = 0.0
    robot = rng.integers(0, 4, K)
    t = rng.uniform(0, 10, K)
    cov = run(grid, means, covs, robot, t)
    ref, sigma_eff, L = brute_force_expected(grid, means, covs, robot, t)
    assert cov.sigma_eff_m == pytest.approx(sigma_eff, rel=1e-12)
    assert cov.scale_m == pytest.approx(L, rel=1e-12)
    assert cov.footprint_cells == pytest.approx(2 * math.pi * (sigma_eff / grid.resolution) ** 2, rel=1e-12)
    np.testing.assert_allclose(cov.expected, ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(cov.coverage, 1.0 - np.exp(-ref), rtol=1e-10, atol=1e-14)


def test_densely_and_freshly_visited_area_is_covered():
    grid = Grid(0.01, (0.0, 0.0), (40, 40))
    c = grid.centers()
    xy = np.c_[c[0].ravel(), c[1].ravel()]
    means = np.tile(xy, (3, 1))
    K = len(means)
    cov = run(grid, means, iso(np.full(K, 0.005)), np.arange(K), np.zeros(K))
    assert cov.coverage.min() > 0.99
    assert cov.coverage.max() <= 1.0 and not cov.coverage.flags.writeable and not cov.expected.flags.writeable


def test_far_from_any_record_coverage_is_zero_and_a_hole_in_visited_space_is_not():
    grid = Grid(0.01, (0.0, 0.0), (40, 300))
    c = grid.centers()
    near = (c[0] < 0.6) & ~((np.abs(c[0] - 0.3) < 0.02) & (np.abs(c[1] - 0.2) < 0.02))  # a 4 cm unvisited patch (~ L)
    means = np.c_[c[0][near], c[1][near]]
    K = len(means)
    cov = run(grid, means, iso(np.full(K, 0.01)), np.arange(K), np.zeros(K))
    assert cov.coverage[:, c[0][0] > 1.5].max() < 1e-6  # far from any data: unknown
    assert cov.coverage[20, 30] > 0.99  # the unvisited patch inside visited space: would have been visited


def test_coverage_grows_with_the_number_of_records():
    grid = Grid(0.01, (0.0, 0.0), (30, 50))
    means, covs, robot, t = walks(12, grid)
    prev = np.zeros(grid.shape)
    for k in range(1, 13):
        sel = robot < k
        cov = run(grid, means[sel], covs[sel], robot[sel], t[sel])
        assert np.all(cov.coverage >= prev - 1e-15)
        assert cov.coverage.sum() > prev.sum()
        prev = cov.coverage


def test_stale_records_give_less_coverage_than_fresh_ones():
    grid = Grid(0.01, (0.0, 0.0), (50, 50))
    rng = np.random.default_rng(4)
    bg = rng.uniform(0.0, 0.5, (300, 2))  # background: fresh records everywhere (they fix the medians)
    spot = np.tile([[0.25, 0.25]], (40, 1))

    def cov_with(sigma_spot):
        means = np.r_[bg, spot]
        covs = iso(np.r_[np.full(300, 0.01), np.full(40, sigma_spot)])
        K = len(means)
        return run(grid, means, covs, np.arange(K), np.zeros(K))

    fresh, stale = cov_with(0.01), cov_with(0.5)
    assert fresh.sigma_eff_m == stale.sigma_eff_m and fresh.scale_m == stale.scale_m
    assert stale.expected[25, 25] < 0.5 * fresh.expected[25, 25]
    assert np.all(stale.expected <= fresh.expected + 1e-12)


def test_median_step_against_explicit_pairs():
    means = np.array([[0.0, 0.0], [3.0, 4.0], [0.1, 0.0], [9.0, 9.0], [0.1, 0.3]])
    robot = np.array([0, 1, 0, 2, 0])
    t = np.array([0.0, 0.0, 1.0, 0.0, 2.0])
    assert median_step(means, robot, t) == pytest.approx(np.median([0.1, 0.3]))
    assert median_step(means[::-1], robot[::-1], t[::-1]) == pytest.approx(0.2)  # order of the rows does not matter
    assert median_step(means[:2], robot[:2], t[:2]) == 0.0


@pytest.mark.parametrize(
    "kw, needle",
    [
        ({"score": np.zeros((3, 3))}, "score: expected shape (4, 5)"),
        ({"t": np.zeros(2)}, "t: expected shape (3)"),
        ({"t": np.array([0.0, np.nan, 1.0])}, "t: expected finite"),
        ({"robot": np.zeros(2, dtype=int)}, "one id per record"),
        ({"covs": np.ones((3, 2, 2)) * [[1, 2], [2, 1]]}, "positive semi-definite"),
        ({"grid": "grid"}, "grid: expected a swarmtopo.grid.Grid"),
    ],
)
def test_invalid_arguments_raise_and_say_what_arrived(kw, needle):
    grid = Grid(0.1, (0.0, 0.0), (4, 5))
    args = {"score": np.zeros((4, 5)), "means": np.full((3, 2), 0.2), "covs": iso([0.01] * 3),
            "robot": np.arange(3), "t": np.zeros(3), "grid": grid, **kw}
    with pytest.raises(ParameterError) as exc:
        coverage_map(args["score"], args["means"], args["covs"], args["robot"], args["t"], args["grid"])
    assert needle in str(exc.value)


@pytest.mark.parametrize("seed", [0, 1])
def test_blur_sigma_is_the_coverage_maps_sigma_eff_and_the_explicit_median(seed):
    rng = np.random.default_rng(seed)
    K = 101
    a = rng.normal(scale=0.03, size=(K, 2, 2))
    covs = a @ np.transpose(a, (0, 2, 1)) + 1e-6 * np.eye(2)
    means = rng.uniform(0.2, 0.8, size=(K, 2))
    grid = Grid(0.01, (0.0, 0.0), (100, 100))
    want = math.sqrt(2.0) * float(np.median([math.sqrt(0.5 * (c[0, 0] + c[1, 1])) for c in covs]))
    got = blur_sigma(covs, grid.resolution)
    assert got == pytest.approx(want, rel=1e-12)
    cov = coverage_map(np.ones(grid.shape), means, covs, np.arange(K) % 5, np.arange(K, dtype=float), grid)
    assert got == cov.sigma_eff_m


def test_blur_sigma_floor_and_bad_covariances():
    h = 0.05
    assert blur_sigma(np.zeros((3, 2, 2)), h) == pytest.approx(h / math.sqrt(2.0 * math.pi))
    assert blur_sigma(np.zeros((0, 2, 2)), h) == pytest.approx(h / math.sqrt(2.0 * math.pi))
    with pytest.raises(ParameterError, match="covs"):
        blur_sigma(np.array([[[1.0, 2.0], [2.0, 1.0]]]), h)  # not PSD
    with pytest.raises(ParameterError, match="covs"):
        blur_sigma(np.full((1, 2, 2), np.nan), h)
