"""Coverage: how well the records constrain each cell, from a Poisson model of localised visits.

Eq. 2 counts a stale, drifted record as much as a fresh one, and a cell that got no record looks
the same whether it lies next to well-visited space (then it is likely an obstacle) or far from
any data (then nothing is known about it). :func:`coverage_map` gives every cell the probability
that, were it free and visited at the local rate of well-localised records, at least one record's
kernel would have covered it. The derivation is in the docstring of :func:`coverage_map`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .._validate import check_array
from ..errors import ParameterError
from ..grid import Grid
from ._checks import check_grid, check_score, sample_parameters
from ._tiles import _robot_ids

__all__ = ["Coverage", "blur_sigma", "coverage_map", "median_step"]

#: Kernel truncation of the smoothing, in standard deviations (scipy's default).
_TRUNCATE = 4.0


@dataclass(frozen=True, eq=False)
class Coverage:
    """The coverage map and the scales it was computed with.

    Attributes
    ----------
    coverage : numpy.ndarray
        (ny, nx) float64 in ``[0, 1]``: ``1 - exp(-expected)``, the probability that a free cell
        here would have been covered by at least one well-localised record. Read-only.
    sigma_eff_m : float
        ``sigma_eff = sqrt(2) * median_k sigma_k`` (at least ``h / sqrt(2 pi)``), metres.
    scale_m : float
        The coverage scale ``L = max(2 sigma_eff, median step)``, metres.
    expected : numpy.ndarray
        (ny, nx) float64 ``lam_loc * A``: the expected number of well-localised records whose kernel
        covers the cell. Read-only.
    footprint_cells : float
        ``A = 2 pi (sigma_eff / h)^2``, the effective number of cells one record's kernel covers.
    """

    coverage: np.ndarray
    sigma_eff_m: float
    scale_m: float
    expected: np.ndarray
    footprint_cells: float


def _blur(sig: np.ndarray, h: float) -> float:
    """``max(sqrt(2) median(sig), h / sqrt(2 pi))`` (just the floor for no records)."""
    return max(math.sqrt(2.0) * float(np.median(sig)) if sig.size else 0.0, h / math.sqrt(2.0 * math.pi))


def blur_sigma(covs: np.ndarray, resolution: float) -> float:
    """The blur ``sqrt(2) * median_k sigma_k`` of records of covariances `covs`, metres.

    ``sigma_k = sqrt((Sxx + Syy) / 2)`` is record ``k``'s axis-averaged standard deviation. A
    record's mean is off the true position by an error of about its own covariance, and its
    kernel spreads it by the same again: the score of records at the true positions ``x_k`` is on
    average ``sum_k N(x; x_k, 2 Sigma_k)``, so its edges are the true edges blurred by a Gaussian of
    about ``sqrt(2) sigma`` (at least ``h / sqrt(2 pi)``, a cell's own spread). This is
    ``Coverage.sigma_eff_m`` of the same records (:func:`coverage_map`).

    Parameters
    ----------
    covs : (K, 2, 2) ndarray of float64
        Covariances, square metres (checked: symmetric PSD).
    resolution : float
        Cell size ``h``, metres.

    Returns
    -------
    float
        Metres.

    Examples
    --------
    >>> covs = np.array([np.eye(2) * 0.01 ** 2] * 3)
    >>> round(blur_sigma(covs, 0.002), 5)
    0.01414
    """
    c = np.asarray(covs, dtype=np.float64)
    _, _, sx, sy, _ = sample_parameters(np.zeros((c.shape[0] if c.ndim == 3 else 0, 2)), c)
    return _blur(np.sqrt(0.5 * (sx * sx + sy * sy)), float(resolution))


def median_step(means: np.ndarray, robot: np.ndarray, t: np.ndarray) -> float:
    """Median distance between consecutive records (in time) of the same robot, metres; 0 if none.

    Parameters
    ----------
    means : array_like, shape (K, 2)
        Means, metres.
    robot : array_like, shape (K,)
        Integer robot ids.
    t : array_like, shape (K,)
        Record times, seconds (any order; records are sorted by robot, then time).

    Examples
    --------
    >>> median_step([[0, 0], [0.1, 0], [0.3, 0], [5, 5]], [0, 0, 0, 1], [0.0, 1.0, 2.0, 0.0])
    0.15...
    """
    m = check_array(means, "means", ndim=2, dtype="float64", finite=True)
    rid = _robot_ids(robot, m.shape[0])
    tt = check_array(t, "t", shape=(m.shape[0],), dtype="float64", finite=True)
    order = np.lexsort((tt, rid))
    same = rid[order][1:] == rid[order][:-1]
    if not np.any(same):
        return 0.0
    d = np.diff(m[order], axis=0)[same]
    return float(np.median(np.hypot(d[:, 0], d[:, 1])))


def _weighted_counts(mx: np.ndarray, my: np.ndarray, w: np.ndarray, grid: Grid) -> np.ndarray:
    """(ny, nx) sum of the weights of the records whose mean lies in each cell (others dropped)."""
    iy, ix = grid.index_of(mx, my)
    inside = grid.contains_index(iy, ix)
    flat = iy[inside] * grid.nx + ix[inside]
    counts: np.ndarray = np.bincount(flat, weights=w[inside], minlength=grid.ny * grid.nx).reshape(grid.shape)
    return counts


def _local_rate(counts: np.ndarray, sigma_cells: float) -> np.ndarray:
    """Nadaraya-Watson rate: Gaussian-smoothed counts over the smoothed domain indicator."""
    num = ndimage.gaussian_filter(counts, sigma=sigma_cells, mode="constant", cval=0.0, truncate=_TRUNCATE)
    den = ndimage.gaussian_filter(np.ones_like(counts), sigma=sigma_cells, mode="constant", cval=0.0,
                                  truncate=_TRUNCATE)
    rate: np.ndarray = np.maximum(num, 0.0) / den
    return rate


def coverage_map(score: np.ndarray, means: np.ndarray, covs: np.ndarray, robot: np.ndarray, t: np.ndarray,
                 grid: Grid) -> Coverage:
    r"""Coverage of every cell: ``1 - exp(-lam_loc * A)`` under Poisson visits of localised records.

    Parameters
    ----------
    score : array_like, shape (ny, nx)
        The Eq. 2 score of the same records on `grid` (for example ``ScoreTiles.total()``); it
        fixes and checks the raster the coverage is computed on. Its values are not used: they
        count a stale record as much as a fresh one, which is what coverage must not do.
    means : array_like, shape (K, 2)
        Means of all position records, metres.
    covs : array_like, shape (K, 2, 2)
        Their covariances, square metres.
    robot : array_like, shape (K,)
        Integer robot id of each record.
    t : array_like, shape (K,)
        Record times, seconds.
    grid : Grid
        The raster (the known domain box).

    Returns
    -------
    Coverage
        ``coverage`` and ``expected`` (ny, nx) float64, ``sigma_eff_m``, ``scale_m`` and
        ``footprint_cells``.

    Raises
    ------
    ParameterError
        For a score whose shape is not ``grid.shape`` or invalid records, ids or times.

    Notes
    -----
    *Question.* Would a free cell ``c`` have received evidence, given how densely the robots
    sampled the space around it? Coverage is the probability of at least one record whose kernel
    covers ``c`` when well-localised records fall around ``c`` as a Poisson process at the local
    rate ``lam_loc`` (records per cell).

    *Record quality.* Record ``k`` says the robot was at ``mu_k`` up to an error of isotropic
    standard deviation ``sigma_k = sqrt(tr(Sigma_k) / 2)``. The probability that it puts the robot
    within the coverage scale ``L`` of its mean is the Rayleigh CDF
    ``w_k = P(|X - mu_k| <= L) = 1 - exp(-L^2 / (2 sigma_k^2))``. Keeping each record with
    probability ``w_k`` (independent thinning) leaves a Poisson process of records localised to
    ``L``, whose rate is the ``w_k``-weighted count: a stale record (``sigma_k >> L``) counts only
    ``~ L^2 / (2 sigma_k^2)``, so many stale records do not pass for coverage.

    *Local rate.* ``lam_loc`` is the kernel (Nadaraya-Watson) estimate at scale ``L``: the
    ``w_k``, binned at each record's mean cell, smoothed with a Gaussian of standard deviation
    ``L`` (``scipy.ndimage.gaussian_filter``, ``mode="constant"``, truncated at 4 ``L``) and
    divided by the same smoothing of the domain indicator (the Gaussian's mass inside the grid),
    so that no wall looks less visited than the open space. ``L = max(2 sigma_eff, median step)``:
    the rate is averaged over at least a kernel width on either side of a cell and over a robot's
    step between consecutive records (records sample continuous paths). Because the rate is
    borrowed from up to about ``2 L`` around a cell, an unvisited patch inside well-visited space
    keeps a high coverage (it would have been visited, were it free: evidence of an obstacle),
    while a patch far from any record gets coverage near 0 (unknown).

    *Footprint.* One record spreads its cell probabilities over an effective area
    ``1 / sum_i p_i^2 = 4 pi sigma^2`` (for a 2-D Gaussian ``int phi^2 = 1 / (4 pi sigma^2)``). With
    the typical record, ``sigma = median_k sigma_k = sigma_eff / sqrt(2)``, that is
    ``A = 2 pi (sigma_eff / h)^2`` cells, at least one cell (``sigma_eff >= h / sqrt(2 pi)``: a
    point-mass record still covers its own cell). The number of localised records whose kernel
    covers ``c`` is then Poisson with mean ``expected = lam_loc A``, and

    .. math:: \mathrm{coverage} = P(N \ge 1) = 1 - e^{-\lambda_{loc} A}.

    Examples
    --------
    >>> grid = Grid(0.01, (0.0, 0.0), (20, 20))
    >>> xy = np.stack(np.meshgrid(np.arange(20) * 0.01 + 0.005, np.arange(20) * 0.01 + 0.005), -1).reshape(-1, 2)
    >>> covs = np.tile(np.eye(2) * 1e-4, (400, 1, 1))
    >>> cov = coverage_map(np.zeros((20, 20)), xy, covs, np.arange(400), np.zeros(400), grid)
    >>> round(cov.sigma_eff_m, 4), bool(cov.coverage.min() > 0.99)
    (0.0141, True)
    """
    grid = check_grid(grid)
    s = check_score(score)
    if s.shape != grid.shape:
        raise ParameterError(f"score: expected shape {grid.shape} (the grid), got {s.shape}")
    mx, my, sx, sy, _ = sample_parameters(means, covs)
    K = mx.shape[0]
    rid = _robot_ids(robot, K)
    tt = check_array(t, "t", shape=(K,), dtype="float64", finite=True)
    h = grid.resolution
    sig = np.sqrt(0.5 * (sx * sx + sy * sy))
    sigma_eff = _blur(sig, h)
    step = median_step(np.stack([mx, my], axis=1), rid, tt) if K else 0.0
    L = max(2.0 * sigma_eff, step)
    with np.errstate(divide="ignore", over="ignore"):
        w = np.where(sig > 0.0, -np.expm1(-(L * L) / (2.0 * np.maximum(sig, 1e-300) ** 2)), 1.0)
    rate = _local_rate(_weighted_counts(mx, my, w, grid), L / h)
    A = 2.0 * math.pi * (sigma_eff / h) ** 2
    expected = rate * A
    coverage = -np.expm1(-expected)
    expected.flags.writeable = False
    coverage.flags.writeable = False
    return Coverage(coverage=coverage, sigma_eff_m=float(sigma_eff), scale_m=float(L), expected=expected,
                    footprint_cells=float(A))
