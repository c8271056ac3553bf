"""The cores of :func:`~swarmtopo.segmentation.segment_features`: feature regions and wall regions.

A *core* is a region of low-probability cells before growth, found on the filtration values
``v`` (:func:`swarmtopo.topology.filtration_values`; a cell is in ``K_delta`` iff
``v <= delta``, so ``{v > delta}`` is the complement of ``K_delta``, whose bounded 4-components
are the holes alive at ``delta``):

- :func:`feature_cores`: the core of a significant H1 feature ``f`` is the 4-component of
  ``{v > L_f}`` holding ``f``'s death cell, at its mid-life level ``L_f = (birth + death)/2``.
  When that component also holds the death cell of another significant feature ``k`` (two
  holes that merge below ``L_f``; ``k`` is born at ``b_k > L_f``, when the two separate), the
  level is raised to the lowest such ``b_k`` and the test repeated. The cores of different
  features are then disjoint and not 4-adjacent. (Features that do not come from one
  filtration may have no such level: the most persistent of them then gets the component.)
- :func:`wall_cores`: the 4-components of ``{v > delta_max}`` (the cells that never enter the
  filtration, ``p_free < 1 - delta_max``) that touch the grid boundary, away from the feature
  cores (cells 4-adjacent to a feature core excluded). A wall-attached region has no H1 bar to
  tell it from noise, so only the cells no record reached count; growth takes it to its edge.
  (At ``(delta_min + delta_max) / 2`` the noise pockets along the walls of the presets,
  50 robots x 160 s, become walls of hundreds of free cells.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit
from scipy import ndimage

from .._digital import CROSS, interior_components

__all__ = ["Cores", "FeatureLike", "feature_cores", "wall_cores"]


class FeatureLike(Protocol):
    """What :func:`~swarmtopo.segmentation.segment_features` reads of an H1 feature.

    :class:`swarmtopo.topology.Feature` is one.
    """

    @property
    def birth(self) -> float: ...

    @property
    def death_clipped(self) -> float: ...

    @property
    def death_cell(self) -> tuple[int, int]: ...

    @property
    def significant(self) -> bool: ...


@dataclass(frozen=True, eq=False)
class Cores:
    """Disjoint cores as a label array.

    Attributes
    ----------
    ids : (ny, nx) ndarray of int32
        ``k`` (``1..n``) on the cells of core ``k``, 0 elsewhere.
    owner : tuple of int
        ``owner[k - 1]``: the index of the feature of core ``k`` in the feature sequence (-1 for
        a wall core).
    levels : tuple of float
        ``levels[k - 1]``: the level ``L`` of core ``k`` (``{v > L}``).
    """

    ids: np.ndarray
    owner: tuple[int, ...]
    levels: tuple[float, ...]

    @property
    def n(self) -> int:
        """Number of cores."""
        return len(self.owner)


def _component_at(values: np.ndarray, level: float, cell: tuple[int, int]) -> np.ndarray | None:
    """(ny, nx) bool 4-component of ``{values > level}`` holding `cell`, or None if `cell` is not in it.

    A flood fill from `cell` (it visits the component only, not the whole grid: a map's
    features call this hundreds of times), the same cells as ``ndimage.label`` with
    :data:`~swarmtopo._digital.CROSS`.
    """
    if not values[cell] > level:
        return None
    if values.dtype != np.float64:  # numpy's own comparison (a float level is weak against float32)
        comp, _ = ndimage.label(values > level, structure=CROSS)
        same: np.ndarray = comp == comp[cell]
        return same
    mask = np.zeros(values.shape, dtype=np.bool_)
    _flood(np.ascontiguousarray(values), float(level), int(cell[0]), int(cell[1]), mask)
    return mask


@njit(cache=True)
def _flood(values: np.ndarray, level: float, y0: int, x0: int, mask: np.ndarray) -> None:  # pragma: no cover - numba
    """Set in `mask` the 4-component of ``values > level`` holding ``(y0, x0)`` (which is in it)."""
    ny, nx = values.shape
    stack = np.empty(ny * nx, dtype=np.int64)
    mask[y0, x0] = True
    stack[0] = y0 * nx + x0
    sp = 1
    while sp > 0:
        sp -= 1
        p = stack[sp]
        y = p // nx
        x = p - y * nx
        for k in range(4):
            yy = y + (1 if k == 0 else -1 if k == 1 else 0)
            xx = x + (1 if k == 2 else -1 if k == 3 else 0)
            if 0 <= yy < ny and 0 <= xx < nx and not mask[yy, xx] and values[yy, xx] > level:
                mask[yy, xx] = True
                stack[sp] = yy * nx + xx
                sp += 1


def _core_of(values: np.ndarray, j: int, features: Sequence[FeatureLike], deaths: dict[int, tuple[int, int]]
             ) -> tuple[np.ndarray | None, float]:
    """The core of feature `j` and its level: raise the mid-life level past nested features."""
    f = features[j]
    level = 0.5 * (float(f.birth) + float(f.death_clipped))
    cell = deaths[j]
    while True:
        comp = _component_at(values, level, cell)
        if comp is None:
            return None, level
        inside = [k for k, c in deaths.items() if k != j and comp[c]]
        higher = [float(features[k].birth) for k in inside if float(features[k].birth) > level]
        if not inside:
            return comp, level
        if not higher:  # features not of one filtration: no level separates them; the most persistent wins
            best = max([j, *inside], key=lambda k: (float(features[k].death_clipped) - float(features[k].birth), -k))
            return (comp if best == j else None), level
        level = min(higher)


def feature_cores(values: np.ndarray, features: Sequence[FeatureLike]) -> Cores:
    """The cores of the significant features (see the module docstring).

    Parameters
    ----------
    values : (ny, nx) ndarray of float64
        Filtration values.
    features : sequence of FeatureLike
        All H1 features; only the significant ones get a core. A feature whose death cell is not
        above its level, repeats an earlier feature's death cell or overlaps an earlier core gets
        none.

    Returns
    -------
    Cores
        Numbered in the order of the features.
    """
    deaths: dict[int, tuple[int, int]] = {}
    for j, f in enumerate(features):
        cell = (int(f.death_cell[0]), int(f.death_cell[1]))
        if bool(f.significant) and cell not in deaths.values():
            deaths[j] = cell
    ids = np.zeros(values.shape, dtype=np.int32)
    owner: list[int] = []
    levels: list[float] = []
    for j in deaths:
        comp, level = _core_of(values, j, features, deaths)
        if comp is None or (ids[comp] != 0).any() or _touches_border(comp):
            continue
        owner.append(j)
        levels.append(level)
        ids[comp] = len(owner)
    return Cores(ids, tuple(owner), tuple(levels))


def _touches_border(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def wall_cores(values: np.ndarray, level: float, taken: np.ndarray) -> Cores:
    """The border-touching 4-components of ``{values > level}`` away from the `taken` cells.

    Parameters
    ----------
    values : (ny, nx) ndarray of float64
    level : float
    taken : (ny, nx) ndarray of bool
        Cells of other regions (the feature cores): wall cores neither meet nor 4-touch them.

    Returns
    -------
    Cores
        Numbered by lowest flat index, ``owner`` -1 and ``levels`` `level` for each.
    """
    near = ndimage.binary_dilation(taken, structure=CROSS)
    labels, _ = interior_components((values > level) & ~near)
    comp, n = ndimage.label(labels == -1, structure=CROSS)
    return Cores(comp.astype(np.int32), (-1,) * n, (float(level),) * n)
