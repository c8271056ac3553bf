"""Gaussian records checked once and accumulated into Eq. 2 scores (whole maps or per-group tiles).

:func:`prepare_records` validates the records and the options and computes, once, every record's
support box and truncation weight; :func:`accumulate_score` adds the Eq. 2 terms of any subset of
the records, in their order, to a score array. :func:`~swarmtopo.probability.occupancy_score`
adds all of them in batches; :func:`~swarmtopo.probability.robot_score_tiles` adds each robot
group's records to its own tile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .._validate import check_bool, check_number
from ..grid import Grid
from ._checks import check_grid, sample_parameters
from ._kernels import BAND_ROWS, MIN_MASS, SERIES_RHO, _grid_mass, _support_boxes, _tile_kernel
from ._params import check_support

__all__ = ["PreparedRecords", "accumulate_score", "accumulate_tiles", "prepare_records"]


@dataclass(frozen=True, eq=False)
class PreparedRecords:
    """Checked Gaussian records ready for the score kernel (see :func:`prepare_records`).

    Attributes
    ----------
    grid : Grid
    mx, my, sx, sy, rho : numpy.ndarray
        (K,) float64 means (m), marginal standard deviations (m) and correlations.
    boxes : numpy.ndarray
        (K, 4) int64 support boxes ``(iy0, iy1, ix0, ix1)`` (empty when ``iy0 > iy1``).
    weight : numpy.ndarray
        (K,) float64 factor of each cell probability (1, or the inverse of the mass inside the grid
        when truncated; 0 skips the record).
    xe, ye : numpy.ndarray
        The grid's cell edges, metres.
    """

    grid: Grid
    mx: np.ndarray
    my: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    rho: np.ndarray
    boxes: np.ndarray
    weight: np.ndarray
    xe: np.ndarray
    ye: np.ndarray


def prepare_records(
    means: np.ndarray, covs: np.ndarray, grid: Grid, *, support_sigmas: float, truncate: bool
) -> PreparedRecords:
    """Check the records and options once; compute support boxes and truncation weights."""
    grid = check_grid(grid)
    S = check_support(support_sigmas)
    truncate = check_bool(truncate, "truncate")
    mx, my, sx, sy, rho = sample_parameters(means, covs)
    K = mx.shape[0]
    xe = np.ascontiguousarray(grid.x_edges)
    ye = np.ascontiguousarray(grid.y_edges)
    boxes = np.empty((K, 4), dtype=np.int64)
    weight = np.ones(K)
    if K:
        _support_boxes(mx, my, sx, sy, xe, ye, S, boxes)
        if truncate:
            mass = np.empty(K)
            _grid_mass(mx, my, sx, sy, rho, xe, ye, mass)
            weight = np.where(mass >= MIN_MASS, 1.0 / np.maximum(mass, MIN_MASS), 0.0)
    return PreparedRecords(grid, mx, my, sx, sy, rho, boxes, weight, xe, ye)


def accumulate_score(rec: PreparedRecords, index: np.ndarray, score: np.ndarray, *,
                     series_rho: float = SERIES_RHO) -> None:
    """Add the Eq. 2 terms of the records ``rec[index]`` (in that order) to `score` in place.

    `score` is a C-contiguous (ny, nx) float64 array (a tile of a stack is fine). Correlations
    ``|rho|`` below `series_rho` (at most the default, :data:`~._kernels.SERIES_RHO`) use the
    tetrachoric series, the others Gauss-Legendre; 0 gives the Gauss-Legendre rule alone (the
    kernel of version 0.8, which the benchmarks time as the baseline).
    """
    sr = check_number(series_rho, "series_rho", low=0.0, high=SERIES_RHO)
    if index.size == 0:
        return
    nslots = max(1, int(numba.get_num_threads()))
    i = np.asarray(index, dtype=np.int64)
    one = np.zeros(i.size, dtype=np.int64)  # a single tile: the score itself
    _tile_kernel(rec.mx[i], rec.my[i], rec.sx[i], rec.sy[i], rec.rho[i], rec.weight[i], rec.boxes[i], one,
                 rec.xe, rec.ye, score.reshape(1, *score.shape), BAND_ROWS, nslots, sr)


def accumulate_tiles(rec: PreparedRecords, group: np.ndarray, tiles: np.ndarray, *,
                     series_rho: float = SERIES_RHO) -> None:
    """Add the Eq. 2 terms of every record ``k`` to ``tiles[group[k]]`` in place, in record order.

    `tiles` is a C-contiguous (G, ny, nx) float64 array and `group` (K,) int64 in ``[0, G)``; each
    tile is bitwise what :func:`accumulate_score` of its group's records alone would give (with
    the same `series_rho`).
    """
    sr = check_number(series_rho, "series_rho", low=0.0, high=SERIES_RHO)
    if rec.mx.shape[0] == 0:
        return
    nslots = max(1, int(numba.get_num_threads()))
    _tile_kernel(rec.mx, rec.my, rec.sx, rec.sy, rec.rho, rec.weight, rec.boxes,
                 np.ascontiguousarray(group, dtype=np.int64), rec.xe, rec.ye, tiles, BAND_ROWS, nslots, sr)
