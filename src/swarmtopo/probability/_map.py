"""The public functions of the probability stage: cell integrals, the Eq. 2 score, rescaling.

Every position record ``d = (mu, Sigma)`` is a bivariate Gaussian; the probability ``p_ijk``
that the robot was in cell ``m_i`` is the exact integral of that Gaussian over the cell, the cell
score is ``s_i = -sum log1p(-p_ijk)`` (Eq. 2), rescaled to ``s_c in [0, C]`` and turned into
``p_f = 1 - exp(-s_c)`` (paper Sec. IV-A1). The numerics live in
:mod:`swarmtopo.probability._kernels` and :mod:`swarmtopo.probability._bvn`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..grid import Grid
from ._checks import as_float_array, check_grid, check_progress, check_score, sample_parameters
from ._kernels import SERIES_RHO, _single_block, _support_boxes
from ._params import ProbabilityParams, check_C, check_quantile, check_rescale, check_support
from ._records import accumulate_score, prepare_records

__all__ = ["ProbabilityMap", "cell_probabilities", "occupancy_score", "probability_map", "rescale_score", "scaled_probability"]

_BATCH = 2048  # samples per kernel call (progress granularity)


@dataclass(frozen=True)
class ProbabilityMap:
    """The free-space probability map of Section IV-A1.

    Attributes
    ----------
    p_free : numpy.ndarray
        (ny, nx) float64 probability that each cell is free, in ``[0, 1 - exp(-C)]``; row 0 is
        the lowest y. Read-only.
    score : numpy.ndarray
        (ny, nx) float64 raw Eq. 2 score ``s_i >= 0`` (dimensionless). Read-only.
    grid : Grid
        The grid the maps live on.
    rescale : str
        ``"max"`` or ``"quantile"``, the rescaling used.
    C : float
        The upper end of the rescaled score, ``p_free <= 1 - exp(-C)``.
    scale : float
        The score value mapped to ``C`` (the maximum or the quantile); 0 if the score is all zero.
    n_samples : int
        Number of Gaussian records that were accumulated.
    """

    p_free: np.ndarray
    score: np.ndarray
    grid: Grid
    rescale: str
    C: float
    scale: float
    n_samples: int




def cell_probabilities(
    mean: np.ndarray, cov: np.ndarray, grid: Grid, *, support_sigmas: float = ProbabilityParams.support_sigmas
) -> tuple[int, int, np.ndarray]:
    """Exact cell probabilities of one Gaussian over its support box.

    Parameters
    ----------
    mean : array_like, shape (2,)
        Mean ``(x, y)`` in metres.
    cov : array_like, shape (2, 2)
        Covariance in square metres (symmetric PSD; zero variances allowed).
    grid : Grid
        The raster.
    support_sigmas : float, keyword-only
        Half-width of the support box in marginal standard deviations (default 6).

    Returns
    -------
    iy0, ix0 : int
        Index of the lower-left cell of the box.
    block : numpy.ndarray
        (nr, nc) float64; ``block[iy - iy0, ix - ix0]`` is the probability that a draw of the
        Gaussian lies in cell ``(iy, ix)``. Shape ``(0, 0)`` (and ``iy0 = ix0 = 0``) if the support
        misses the grid.

    Raises
    ------
    ParameterError
        For a wrong shape, non-finite values or a covariance that is not symmetric PSD.

    Examples
    --------
    >>> grid = Grid(0.1, (0.0, 0.0), (4, 4))
    >>> iy0, ix0, block = cell_probabilities([0.2, 0.2], [[1e-4, 0.0], [0.0, 1e-4]], grid)
    >>> (iy0, ix0), block.shape, round(float(block.sum()), 12)
    ((1, 1), (2, 2), 1.0)
    """
    grid = check_grid(grid)
    S = check_support(support_sigmas)
    m = as_float_array(mean, "mean")
    c = as_float_array(cov, "cov")
    if m.shape != (2,):
        raise ParameterError(f"mean must have shape (2,) (metres), got shape {m.shape}")
    if c.shape != (2, 2):
        raise ParameterError(f"cov must have shape (2, 2) (square metres), got shape {c.shape}")
    mx, my, sx, sy, rho = sample_parameters(m[None, :], c[None, :, :], single=True)
    xe = np.ascontiguousarray(grid.x_edges)
    ye = np.ascontiguousarray(grid.y_edges)
    boxes = np.empty((1, 4), dtype=np.int64)
    _support_boxes(mx, my, sx, sy, xe, ye, S, boxes)
    iy0, iy1, ix0, ix1 = (int(t) for t in boxes[0])
    if iy0 > iy1:
        return 0, 0, np.zeros((0, 0), dtype=np.float64)
    blk = _single_block(mx[0], my[0], sx[0], sy[0], rho[0], xe, ye, ix0, ix1, iy0, iy1, SERIES_RHO)
    return iy0, ix0, blk


def occupancy_score(
    means: np.ndarray,
    covs: np.ndarray,
    grid: Grid,
    *,
    support_sigmas: float = ProbabilityParams.support_sigmas,
    truncate: bool = ProbabilityParams.truncate,
    progress: Callable[[int], object] | None = None,
) -> np.ndarray:
    """Raw Eq. 2 score ``s_i = sum_k -log1p(-min(p_ik, P_CAP))`` over all Gaussian records.

    Parameters
    ----------
    means : array_like, shape (K, 2)
        Means in metres.
    covs : array_like, shape (K, 2, 2)
        Covariances in square metres (symmetric PSD; zero variances allowed).
    grid : Grid
        The raster.
    support_sigmas : float, keyword-only
        Each Gaussian only touches cells within this many marginal standard deviations of its
        mean (default 6, leaving out at most ``4 Phi(-6) ~ 3.9e-9`` of its mass).
    truncate : bool, keyword-only
        If True (default), each Gaussian is conditioned on the robot being inside the mapped
        region: ``p_ik`` is its integral over the cell divided by its integral over the whole
        grid (the known domain box, rounded up to whole cells). Without it, the mass an estimate
        near a wall puts outside the domain is lost, and the free space along the walls looks
        less visited than it is. Records with less than :data:`MIN_MASS` inside are skipped.
        False gives the paper's plain cell integrals.
    progress : callable, optional, keyword-only
        Called as ``progress(n_done)`` after each batch of samples.

    Returns
    -------
    numpy.ndarray
        (ny, nx) float64 score, row 0 = lowest y. Bitwise deterministic for a given input.

    Raises
    ------
    ParameterError
        For wrong shapes, non-finite values or covariances that are not symmetric PSD.
    """
    rec = prepare_records(means, covs, grid, support_sigmas=support_sigmas, truncate=truncate)
    check_progress(progress)
    score = np.zeros(rec.grid.shape, dtype=np.float64)
    K = rec.mx.shape[0]
    for start in range(0, K, _BATCH):
        accumulate_score(rec, np.arange(start, min(K, start + _BATCH)), score)
        if progress is not None:
            progress(min(K, start + _BATCH))
    return score


def rescale_score(
    score: np.ndarray, *, method: str = ProbabilityParams.rescale, C: float = ProbabilityParams.C,
    quantile: float = ProbabilityParams.quantile,
) -> tuple[np.ndarray, float]:
    """Rescale a score to ``s_c in [0, C]`` and return ``p_f = 1 - exp(-s_c)``.

    Parameters
    ----------
    score : array_like
        Non-negative finite scores (any shape, typically (ny, nx)).
    method : {"quantile", "max"}, keyword-only
        ``"max"`` (the paper): ``s_c = C s / max(s)``. ``"quantile"`` (robust, default):
        ``s_c = C min(1, s / q)`` with ``q`` the `quantile` of the strictly positive scores, so a few
        hot cells (robots lingering at walls or each other, early low-covariance records) cannot
        push most of the free space to low ``p_f``.
    C : float, keyword-only
        Upper end of the rescaled score (default ``ln 10``, so ``p_f`` spans ``[0, 0.9]``).
    quantile : float, keyword-only
        Quantile in ``(0, 1]`` for ``method="quantile"`` (default 0.95); checked but unused for
        ``"max"``. ``quantile=1`` reproduces ``"max"``.

    Returns
    -------
    p_free : numpy.ndarray
        float64 array of the shape of `score`, in ``[0, 1 - exp(-C)]``, non-decreasing in the score.
    scale : float
        The score value mapped to ``C``; 0.0 when the score is all zero (then ``p_free`` is zero).

    Examples
    --------
    >>> p, scale = rescale_score(np.array([0.0, 1.0, 2.0]), method="max")
    >>> scale, bool(np.isclose(p[2], 0.9))
    (2.0, True)
    """
    s = check_score(score)
    method = check_rescale(method, "method")
    Cf = check_C(C)
    qf = check_quantile(quantile)
    pos = s[s > 0.0]
    if pos.size == 0:
        return np.zeros(s.shape, dtype=np.float64), 0.0
    if method == "max":
        scale = float(pos.max())
    else:
        scale = float(np.quantile(pos, qf))
    return scaled_probability(s, scale, C=Cf), scale


def scaled_probability(score: np.ndarray, scale: float, *, C: float) -> np.ndarray:
    """``p_f = 1 - exp(-C min(1, s / scale))``: a score rescaled with a given `scale` (``> 0``).

    This is :func:`rescale_score` once its scale is known, for scores that were not part of the
    map it was read from (the detection power's model of an obstacle's centre, for one).

    Examples
    --------
    >>> scaled_probability(np.array([0.0, 1.0, 4.0]), 2.0, C=float(np.log(10))).round(4).tolist()
    [0.0, 0.6838, 0.9]
    """
    out: np.ndarray = -np.expm1(-C * np.minimum(1.0, np.asarray(score, dtype=np.float64) / scale))
    return out


def probability_map(
    means: np.ndarray,
    covs: np.ndarray,
    grid: Grid,
    *,
    rescale: str = ProbabilityParams.rescale,
    C: float = ProbabilityParams.C,
    quantile: float = ProbabilityParams.quantile,
    support_sigmas: float = ProbabilityParams.support_sigmas,
    truncate: bool = ProbabilityParams.truncate,
    progress: Callable[[int], object] | None = None,
) -> ProbabilityMap:
    """Free-space probability map from Gaussian position records (Section IV-A1, Eq. 2).

    Parameters
    ----------
    means : array_like, shape (K, 2)
        Means of all robots' position records, metres (all robots and times stacked).
    covs : array_like, shape (K, 2, 2)
        The matching covariances, square metres.
    grid : Grid
        The raster.
    rescale : {"quantile", "max"}, keyword-only
        Rescaling method, see :func:`rescale_score`.
    C : float, keyword-only
        Upper end of the rescaled score (default ``ln 10``: ``p_free`` spans ``[0, 0.9]``).
    quantile : float, keyword-only
        Quantile for ``rescale="quantile"`` (default 0.95).
    support_sigmas : float, keyword-only
        Support half-width in marginal standard deviations (default 6).
    truncate : bool, keyword-only
        Condition each Gaussian on lying inside the grid (default True); see
        :func:`occupancy_score`.
    progress : callable, optional, keyword-only
        ``progress(n_done)`` is called after each batch of samples.

    Returns
    -------
    ProbabilityMap
        With read-only ``p_free`` and ``score`` arrays.

    Raises
    ------
    ParameterError
        For an invalid option (checked by :class:`ProbabilityParams` before any work) or invalid
        records.
    """
    opts = ProbabilityParams(support_sigmas=support_sigmas, truncate=truncate, rescale=rescale,
                             quantile=quantile, C=C)
    score = occupancy_score(means, covs, grid, support_sigmas=opts.support_sigmas, truncate=opts.truncate,
                            progress=progress)
    p_free, scale = rescale_score(score, method=opts.rescale, C=opts.C, quantile=opts.quantile)
    score.flags.writeable = False
    p_free.flags.writeable = False
    return ProbabilityMap(
        p_free=p_free,
        score=score,
        grid=grid,
        rescale=opts.rescale,
        C=opts.C,
        scale=scale,
        n_samples=int(np.shape(means)[0]),
    )
