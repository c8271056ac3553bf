"""Obstacle segmentation (paper Section IV-A2).

Obstacle cells are the cells with ``p_free < alpha`` (``alpha = alpha_opt`` from the barcode). The
comparison is made exactly as in :mod:`swarmtopo.topology`: a cell is an obstacle iff
``1.0 - p_free > delta`` with ``delta = 1.0 - alpha`` (or `delta` passed directly), on the same
``f = 1.0 - p_free`` array the filtration uses, so that ``alpha=barcode.alpha_opt`` (or
``delta=barcode.delta_opt``) selects exactly the complement of ``K_delta_opt``.

The obstacle graph joins 4-neighbouring obstacle cells. Instead of the paper's random-start
breadth-first searches, every 4-connected component is labelled at once
(:func:`scipy.ndimage.label` with a cross):

- components that do not touch the grid boundary are the obstacles ``1..N_O``, numbered in the
  order of their lowest flat (row-major, ``iy * nx + ix``) cell index;
- components that touch the grid boundary belong to the walls and get label ``-1``;
- free cells get ``0``.

By Alexander duality the interior components are the holes of the free-space complex, so their
number equals the number of H1 arrows of the barcode; when `n_obstacles` is given this is checked
and a :class:`~swarmtopo.errors.TopologyError` raised on a mismatch.

The boundary ``dO_i`` of a component is the set of its cells with fewer than four obstacle
4-neighbours (4-neighbours that are obstacle cells are always in the same component). Cells
outside the grid are not obstacle cells, so wall cells on the grid edge are boundary cells.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .errors import ParameterError, TopologyError
from .topology import obstacle_mask, unit_interval

__all__ = ["Segmentation", "segment_obstacles", "segment_occupancy", "obstacle_boundary"]

_CROSS = ndimage.generate_binary_structure(2, 1)

#: Label of low-probability cells attached to the grid boundary.
WALL = -1


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Labelled obstacles and their boundaries.

    Attributes
    ----------
    labels : ndarray, shape (ny, nx), int32
        ``0`` free, ``1..n_obstacles`` obstacle id, ``-1`` low-probability cells of a component
        touching the grid boundary (walls). Read-only.
    boundary : ndarray, shape (ny, nx), int32
        ``i`` on the cells of ``dO_i``, ``-1`` on the boundary cells of wall components, ``0``
        elsewhere. Read-only.
    n_obstacles : int
        Number of interior obstacle components ``N_O``.
    alpha : float
        Threshold used: obstacle cells have ``p_free < alpha``.
    """

    labels: np.ndarray
    boundary: np.ndarray
    n_obstacles: int
    alpha: float

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (int(self.labels.shape[0]), int(self.labels.shape[1]))

    @property
    def obstacle_cells(self) -> np.ndarray:
        """(ny, nx) bool: every low-probability cell (interior obstacles and walls)."""
        return self.labels != 0

    def obstacle(self, i: int) -> np.ndarray:
        """(ny, nx) bool mask of obstacle `i` (``1..n_obstacles``; ``-1`` for the walls)."""
        self._check_id(i)
        return self.labels == i

    def boundary_cells(self, i: int) -> np.ndarray:
        """(k, 2) int64 ``(iy, ix)`` indices of ``dO_i`` in row-major order (``-1``: walls)."""
        self._check_id(i)
        return np.argwhere(self.boundary == i)

    def _check_id(self, i: int) -> None:
        if not (i == WALL or 1 <= i <= self.n_obstacles):
            raise ParameterError(f"obstacle id must be -1 or in 1..{self.n_obstacles}, got {i!r}")


def obstacle_boundary(mask: np.ndarray) -> np.ndarray:
    """Cells of `mask` with fewer than four 4-neighbours in `mask` (outside the grid counts as not).

    Parameters
    ----------
    mask : ndarray, shape (ny, nx), bool

    Returns
    -------
    ndarray, shape (ny, nx), bool
    """
    m = np.asarray(mask, dtype=bool)
    padded = np.pad(m, 1, mode="constant", constant_values=False)
    interior = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
    return m & ~interior


def _label_components(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """Label 4-components of `mask`: interior ones 1..N by lowest flat index, boundary ones -1."""
    raw, n = ndimage.label(mask, structure=_CROSS)
    if n == 0:
        return np.zeros(mask.shape, dtype=np.int32), 0
    touching = np.zeros(n + 1, dtype=bool)
    for edge in (raw[0, :], raw[-1, :], raw[:, 0], raw[:, -1]):
        touching[edge] = True
    touching[0] = False
    nx = mask.shape[1]
    first = np.empty(n, dtype=np.int64)
    for k, sl in enumerate(ndimage.find_objects(raw)):
        # the lowest flat index of component k+1 lies in the first row of its bounding box
        r0 = sl[0].start
        cols = np.flatnonzero(raw[r0, sl[1]] == k + 1)
        first[k] = r0 * nx + sl[1].start + int(cols[0])
    interior = np.flatnonzero(~touching[1:]) + 1  # raw ids
    interior = interior[np.argsort(first[interior - 1], kind="stable")]
    lut = np.zeros(n + 1, dtype=np.int32)
    lut[touching] = WALL
    lut[interior] = np.arange(1, interior.size + 1, dtype=np.int32)
    return lut[raw], int(interior.size)


def _segment_mask(mask: np.ndarray, alpha: float, n_obstacles: int | None) -> Segmentation:
    labels, n = _label_components(mask)
    if n_obstacles is not None and n != n_obstacles:
        raise TopologyError(
            f"obstacle segmentation found {n} interior low-probability component(s) at alpha={alpha!r} "
            f"but the barcode has {n_obstacles} H1 arrow(s); the threshold and the barcode disagree"
        )
    boundary = np.where(obstacle_boundary(mask), labels, 0).astype(np.int32)
    labels.setflags(write=False)
    boundary.setflags(write=False)
    return Segmentation(labels=labels, boundary=boundary, n_obstacles=n, alpha=alpha)


def segment_obstacles(
    p_free: np.ndarray,
    *,
    alpha: float | None = None,
    n_obstacles: int | None = None,
    delta: float | None = None,
) -> Segmentation:
    """Label the obstacles of a probability map at threshold `alpha`.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    alpha : float, keyword-only
        Obstacle threshold in [0, 1] (``Barcode.alpha_opt``): obstacle cells have
        ``p_free < alpha``, evaluated as ``1.0 - p_free > 1.0 - alpha``.
    n_obstacles : int, optional, keyword-only
        Expected number of interior obstacles (``Barcode.n_obstacles``); checked.
    delta : float, optional, keyword-only
        Alternative to `alpha`: the filtration parameter (``Barcode.delta_opt``); obstacle cells
        have ``1.0 - p_free > delta``. When both are given `delta` is used for the comparison and
        `alpha` must equal ``1 - delta`` to within 1e-12.

    Returns
    -------
    Segmentation

    Raises
    ------
    ParameterError
        Invalid `p_free`, neither or inconsistent `alpha`/`delta`, bad `n_obstacles`.
    TopologyError
        If `n_obstacles` is given and the number of interior components differs.
    """
    if alpha is None and delta is None:
        raise ParameterError("segment_obstacles needs alpha (or delta), got neither")
    if alpha is not None:
        alpha = unit_interval("alpha", alpha)
    if delta is not None:
        delta = unit_interval("delta", delta)
        if alpha is not None and abs((1.0 - alpha) - delta) > 1e-12:
            raise ParameterError(f"alpha and delta must satisfy alpha = 1 - delta, got alpha={alpha!r}, delta={delta!r}")
        if alpha is None:
            alpha = 1.0 - delta
    else:
        assert alpha is not None
        delta = 1.0 - alpha
    if n_obstacles is not None and (
        isinstance(n_obstacles, bool) or not isinstance(n_obstacles, (int, np.integer)) or n_obstacles < 0
    ):
        raise ParameterError(f"n_obstacles must be a non-negative int or None, got {n_obstacles!r}")
    mask = obstacle_mask(p_free, delta=delta)
    return _segment_mask(mask, float(alpha), None if n_obstacles is None else int(n_obstacles))


def segment_occupancy(occupied: np.ndarray) -> Segmentation:
    """Segment an exact occupancy grid (``p_free`` 1 on free cells, 0 on occupied cells).

    Parameters
    ----------
    occupied : ndarray, shape (ny, nx), bool
        True on occupied cells. Integer or float arrays holding only 0 and 1 are accepted.

    Returns
    -------
    Segmentation
        With ``alpha = 0.5``: the obstacle cells are exactly the occupied cells.
    """
    arr = np.asarray(occupied)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ParameterError(f"occupied must be a non-empty 2-D (ny, nx) array, got shape {arr.shape}")
    if arr.dtype != np.bool_:
        if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
            raise ParameterError(f"occupied must be a bool array, got dtype {arr.dtype}")
        if not np.all((arr == 0) | (arr == 1)):
            raise ParameterError(f"occupied must hold only 0/1 (or bool), got dtype {arr.dtype} with other values")
        arr = arr.astype(bool)
    return _segment_mask(arr.copy(), 0.5, None)
