"""Filtration values of the probability map and the one float convention of every threshold.

``f = 1.0 - p_free`` is computed once (:func:`cell_values`); a cell is in ``K_delta`` iff
``f <= delta`` and an obstacle at ``delta`` iff ``f > delta`` (:func:`obstacle_mask`).
"""

from __future__ import annotations

import numpy as np

from .._validate import check_unit_interval
from ..errors import ParameterError
from ._params import TopologyParams, check_delta_range

__all__ = ["NEVER_ENTERS", "cell_values", "filtration_values", "obstacle_mask"]

#: Filtration value given to cells that never enter (``f > delta_max``); above any ``delta_max``.
NEVER_ENTERS: float = 2.0



def _validate_p_free(p_free: object) -> np.ndarray:
    """Return `p_free` as a float64 (ny, nx) array or raise ParameterError saying what arrived."""
    if isinstance(p_free, np.ndarray):
        arr = p_free
    else:
        try:
            arr = np.asarray(p_free)
        except Exception as exc:  # pragma: no cover - exotic inputs
            raise ParameterError(f"p_free must be a 2-D array of probabilities, got {type(p_free).__name__}") from exc
    if arr.dtype == np.bool_ or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ParameterError(f"p_free must be a real float array of probabilities, got dtype {arr.dtype}")
    if arr.ndim != 2:
        raise ParameterError(f"p_free must be 2-D (ny, nx), got shape {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ParameterError(f"p_free must have at least one cell, got shape {arr.shape}")
    arr = np.asarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        n_bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ParameterError(f"p_free must be finite, got {n_bad} NaN/inf cell(s) of {arr.size}")
    lo, hi = float(arr.min()), float(arr.max())
    if lo < 0.0 or hi > 1.0:
        raise ParameterError(f"p_free must lie in [0, 1], got values in [{lo!r}, {hi!r}]")
    return arr



def cell_values(p_free: np.ndarray) -> np.ndarray:
    """The raw filtration value ``f = 1.0 - p_free`` of every cell (no clipping).

    This is the one array on which every threshold comparison of the package is made.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].

    Returns
    -------
    ndarray, shape (ny, nx), float64
        ``1.0 - p_free``, in [0, 1].
    """
    out: np.ndarray = 1.0 - _validate_p_free(p_free)
    return out


def filtration_values(p_free: np.ndarray, *, delta_min: float = TopologyParams.delta_min,
                      delta_max: float = TopologyParams.delta_max) -> np.ndarray:
    """Entry value of every cell in the filtration, in ``delta`` units.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    delta_min, delta_max : float, keyword-only
        The filtration range, ``0 <= delta_min < delta_max <= 1``.

    Returns
    -------
    ndarray, shape (ny, nx), float64
        ``max(1 - p_free, delta_min)`` for cells with ``1 - p_free <= delta_max`` and
        :data:`NEVER_ENTERS` (2.0) for the cells that never enter. A cell is in ``K_delta``
        (``delta`` in ``[delta_min, delta_max]``) iff its value is ``<= delta``.

    Examples
    --------
    >>> filtration_values(np.array([[0.95, 0.5, 0.05]])).tolist()
    [[0.1, 0.5, 2.0]]
    """
    lo, hi = check_delta_range(delta_min, delta_max)
    return entry_values(cell_values(p_free), lo, hi)


def entry_values(f: np.ndarray, delta_min: float, delta_max: float) -> np.ndarray:
    """``max(f, delta_min)``, and :data:`NEVER_ENTERS` where ``f > delta_max`` (checked inputs)."""
    out: np.ndarray = np.maximum(f, delta_min)
    out[f > delta_max] = NEVER_ENTERS
    return out


def obstacle_mask(p_free: np.ndarray, *, delta: float) -> np.ndarray:
    """Cells that are not in ``K_delta``: ``1.0 - p_free > delta`` (i.e. ``p_free < 1 - delta``).

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    delta : float, keyword-only
        Filtration parameter, in [0, 1]; ``Barcode.delta_opt`` for the obstacle segmentation.

    Returns
    -------
    ndarray, shape (ny, nx), bool
        True on obstacle (low free-probability) cells.
    """
    d = check_unit_interval(delta, "delta")
    mask: np.ndarray = cell_values(p_free) > d
    return mask

