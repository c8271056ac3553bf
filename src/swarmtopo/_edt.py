"""Exact Euclidean feature transform of a 2-D mask, bit for bit scipy's, on all cores.

:func:`feature_transform` and :func:`distance_and_feature_transform` return exactly what
``scipy.ndimage.distance_transform_edt(mask, return_indices=True)`` returns for a 2-D mask: for
every cell the ``(row, column)`` of its nearest zero cell (int32) and the distance to it (float64,
cells), including *which* of several equally near zero cells is chosen. They port scipy's own
algorithm (``scipy/ndimage/src/ni_morphology.c``: ``NI_EuclideanFeatureTransform``,
``_ComputeFT``, ``_VoronoiFT``; Maurer, Qi & Raghavan 2003), one axis after the other:

1. **Columns** (scipy's ``d = 0`` pass). Along a column every site lies on the line itself, so
   ``_VoronoiFT`` never pops a site (its test reduces to ``-a*b*c <= 0`` with ``a, b > 0``) and
   its final sweep keeps the lower row of two equally near zero cells (it only steps on while
   ``delta1 > delta2``). That is computed by one downward and one upward sweep over row-major
   blocks of columns: the nearest zero cell of the column, the lower row on a tie, ``-1`` when
   the column has none. The column of the feature is the cell's own column.
2. **Rows** (scipy's ``d = 1`` pass). ``_VoronoiFT`` on each row, with scipy's float64
   arithmetic, comparisons and loop order kept operation for operation.

The lines of a pass are independent, and each is computed whole by one thread with the same
operations, so the result does not depend on the number of threads (``numba.set_num_threads``).
The float64 arithmetic is exact (integer values) while ``nx * ny**2 < 2**53``, as in scipy.

A mask without any zero cell gets scipy's answer too: row ``-1`` and column ``0`` everywhere
(and the distance from there); callers that need a real feature must make sure there is a zero.

Examples
--------
>>> import numpy as np
>>> from scipy import ndimage
>>> mask = np.ones((3, 3), bool); mask[0, 0] = mask[2, 2] = False
>>> ind = feature_transform(mask)
>>> ind[:, 1, 2].tolist(), ind[:, 0, 2].tolist()  # (0, 2) is as near (0, 0) as (2, 2): scipy's pick
([2, 2], [0, 0])
>>> np.array_equal(ind, ndimage.distance_transform_edt(mask, return_distances=False, return_indices=True))
True
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._validate import check_array

__all__ = ["distance_and_feature_transform", "feature_transform"]

#: Columns per block of the column pass (row-major sweeps over a block stay in cache).
_COLUMN_BLOCK = 128
#: Rows per block of the row pass (one scratch allocation per block).
_ROW_BLOCK = 16


@njit(cache=True, parallel=True)
def _column_pass(m: np.ndarray, ft0: np.ndarray) -> None:  # pragma: no cover - numba
    """``ft0[i, x]``: row of the nearest zero of ``m[:, x]`` to row ``i``, the lower on a tie, -1 if none."""
    ny, nx = m.shape
    nblocks = (nx + _COLUMN_BLOCK - 1) // _COLUMN_BLOCK
    for b in prange(nblocks):
        x0 = b * _COLUMN_BLOCK
        x1 = min(nx, x0 + _COLUMN_BLOCK)
        last = np.full(x1 - x0, -1, dtype=np.int64)
        for i in range(ny):
            for x in range(x0, x1):
                if m[i, x] == 0:
                    last[x - x0] = i
                ft0[i, x] = last[x - x0]
        last[:] = -1
        for i in range(ny - 1, -1, -1):
            for x in range(x0, x1):
                if m[i, x] == 0:
                    last[x - x0] = i
                nxt = last[x - x0]
                above = ft0[i, x]
                if nxt >= 0 and (above < 0 or nxt - i < i - above):
                    ft0[i, x] = nxt


@njit(cache=True)
def _voronoi_row(y: int, row0: np.ndarray, row1: np.ndarray, f0: np.ndarray,
                 g: np.ndarray) -> None:  # pragma: no cover - numba
    """scipy's ``_VoronoiFT`` (rank 2, ``d = 1``, no sampling) on row `y`, in place.

    ``row0`` holds the column pass's feature rows (-1: none); a cell with a feature has its own
    column as the feature's column (``f[ii][1] == ii`` in scipy's terms), which is used below.
    On return ``row0, row1`` hold the feature's row and column; a row without any feature is left
    as it is (scipy's: ``row1`` keeps its initial 0).
    """
    n = row0.shape[0]
    for ii in range(n):
        f0[ii] = row0[ii]
    cc = float(y)
    l = -1  # scipy's name
    for ii in range(n):
        if f0[ii] >= 0:
            fd = float(ii)
            tw = float(f0[ii] - y)
            wR = tw * tw
            while l >= 1:
                idx1 = g[l]
                f1 = float(idx1)
                idx2 = g[l - 1]
                a = f1 - float(idx2)
                b = fd - f1
                c = a + b
                tu = float(f0[idx2]) - cc
                tv = float(f0[idx1]) - cc
                uR = tu * tu
                vR = tv * tv
                if c * vR - b * uR - a * wR - a * b * c <= 0.0:
                    break
                l -= 1
            l += 1
            g[l] = ii
    maxl = l
    if maxl < 0:
        return
    l = 0
    for ii in range(n):
        t0 = float(f0[g[l]] - y)
        t1 = float(g[l] - ii)
        delta1 = t0 * t0 + t1 * t1
        while l < maxl:
            t0 = float(f0[g[l + 1]] - y)
            t1 = float(g[l + 1] - ii)
            delta2 = t0 * t0 + t1 * t1
            if delta1 <= delta2:
                break
            delta1 = delta2
            l += 1
        row0[ii] = f0[g[l]]
        row1[ii] = g[l]


@njit(cache=True, parallel=True)
def _row_pass(ft: np.ndarray, dist: np.ndarray) -> None:  # pragma: no cover - numba
    """The row pass on every row of ``ft`` (2, ny, nx) int32, in place; then, when `dist` is
    (ny, nx) (not (0, 0)), scipy's distances from the features: ``sqrt(float(fy - y)**2 +
    float(fx - x)**2)`` (float64, as ``np.sqrt`` of scipy's ``dy*dy + dx*dx``)."""
    ny = ft.shape[1]
    nx = ft.shape[2]
    with_dist = dist.shape[0] == ny and ny > 0
    nblocks = (ny + _ROW_BLOCK - 1) // _ROW_BLOCK
    for b in prange(nblocks):
        f0 = np.empty(nx, dtype=np.int64)
        g = np.empty(nx, dtype=np.int64)
        for y in range(b * _ROW_BLOCK, min(ny, (b + 1) * _ROW_BLOCK)):
            _voronoi_row(y, ft[0, y], ft[1, y], f0, g)
            if with_dist:
                for x in range(nx):
                    dy = float(ft[0, y, x] - y)
                    dx = float(ft[1, y, x] - x)
                    dist[y, x] = math.sqrt(dy * dy + dx * dx)


def _zero_mask(mask: np.ndarray) -> np.ndarray:
    """`mask` checked as 2-D, as a C-contiguous (ny, nx) uint8 view of its truth (0: a zero cell)."""
    a = check_array(mask, "mask", ndim=2)
    return np.ascontiguousarray(a, dtype=bool).view(np.uint8)


def _transform(mask: np.ndarray, *, with_dist: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(dist, ft)``: distances ((ny, nx) float64, or (0, 0) without `with_dist`) and features."""
    m = _zero_mask(mask)
    ny, nx = m.shape
    ft = np.zeros((2, ny, nx), dtype=np.int32)
    dist = np.empty((ny, nx) if with_dist else (0, 0), dtype=np.float64)
    if ny and nx:
        _column_pass(m, ft[0])
        _row_pass(ft, dist)
    return dist, ft


def feature_transform(mask: np.ndarray) -> np.ndarray:
    """The nearest zero cell of every cell of a 2-D mask, exactly as scipy chooses it.

    Same result as ``scipy.ndimage.distance_transform_edt(mask, return_distances=False,
    return_indices=True)``, computed in parallel (see the module docstring).

    Parameters
    ----------
    mask : (ny, nx) array_like
        Cells; the zero (False) ones are the features. Any dtype; nonzero means not a feature.

    Returns
    -------
    (2, ny, nx) ndarray of int32
        Row (``[0]``) and column (``[1]``) of each cell's nearest zero cell; a zero cell is its own.
        Of several equally near zero cells, scipy's choice. Without any zero cell in `mask`, -1
        and 0 everywhere (as scipy).

    Raises
    ------
    ParameterError
        `mask` is not a 2-D array.

    Examples
    --------
    >>> feature_transform([[1, 0, 1]]).tolist()
    [[[0, 0, 0]], [[1, 1, 1]]]
    """
    return _transform(mask, with_dist=False)[1]


def distance_and_feature_transform(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance to and indices of the nearest zero cell, exactly as scipy's.

    Same result as ``scipy.ndimage.distance_transform_edt(mask, return_indices=True)`` (unit
    sampling), computed in parallel.

    Parameters
    ----------
    mask : (ny, nx) array_like
        Cells; the zero (False) ones are the features.

    Returns
    -------
    dist : (ny, nx) ndarray of float64
        Euclidean distance (cells) from each cell to its nearest zero cell.
    indices : (2, ny, nx) ndarray of int32
        :func:`feature_transform` of `mask`.

    Raises
    ------
    ParameterError
        `mask` is not a 2-D array.

    Examples
    --------
    >>> dist, ind = distance_and_feature_transform([[0, 1, 1]])
    >>> dist.tolist(), ind[1].tolist()
    ([[0.0, 1.0, 2.0]], [[0, 0, 0]])
    """
    return _transform(mask, with_dist=True)
