"""From the segmentation's result to the verdict's inputs: one piece of evidence per candidate.

The segmentation (:func:`swarmtopo.segmentation.segment_features`, given ``boot.features``)
labels the obstacles ``1..N`` of the explored significant features and names each one's
feature (``feature_index``); its three-state map ``state`` has 0 free, 1 obstacle, 2 unknown.
Every other candidate feature (``q > Q_MIN``) is placed through its death cell, which lies in
its hole: inside an obstacle it is that obstacle again (left out), on an unknown cell it is not
explored, elsewhere it is an explored candidate that was not counted.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from .._validate import check_array
from ..errors import ParameterError
from ..grid import Grid
from ..segmentation import UNKNOWN
from ._bootstrap import FeatureBootstrap
from ._verdict import ObstacleEvidence

__all__ = ["SegmentationLike", "evidence_from_maps", "evidence_from_segmentation"]


class SegmentationLike(Protocol):
    """What :func:`evidence_from_segmentation` reads (:class:`swarmtopo.segmentation.Segmentation` is one)."""

    @property
    def labels(self) -> np.ndarray:
        """(ny, nx) int: 0 free, ``1..N`` obstacles, -1 wall cells."""

    @property
    def state(self) -> np.ndarray:
        """(ny, nx) int: 0 free, 1 obstacle, 2 unknown."""

    @property
    def feature_index(self) -> tuple[int, ...]:
        """The feature (index into ``boot.features``) of each obstacle ``1..N``."""

    @property
    def explored_state(self) -> np.ndarray:
        """(ny, nx) int: ``state`` with the explored candidate holes as free (0)."""


def _map(a: object, name: str, grid: Grid) -> np.ndarray:
    arr = check_array(a, name, shape=grid.shape)
    if not np.issubdtype(arr.dtype, np.integer):
        raise ParameterError(f"{name}: expected an integer array, got dtype {arr.dtype}")
    return arr


def _centroid(iy: np.ndarray, ix: np.ndarray, grid: Grid) -> tuple[float, float]:
    """Mean ``(x, y)`` of the centres of cells ``(iy, ix)``, metres."""
    return (float(np.mean(grid.x_centers[ix])), float(np.mean(grid.y_centers[iy])))


def evidence_from_segmentation(boot: FeatureBootstrap, segmentation: SegmentationLike, grid: Grid
                               ) -> tuple[ObstacleEvidence, ...]:
    """:func:`evidence_from_maps` of a segmentation's ``labels``, ``explored_state`` and ``feature_index``.

    ``explored_state`` is ``state`` with the candidate holes that the roadmap avoids given back
    as free: they are explored, and their ``q`` stays in the count's distribution.
    """
    return evidence_from_maps(boot, segmentation.labels, segmentation.explored_state, grid,
                              feature_index=segmentation.feature_index)


def _obstacle_features(boot: FeatureBootstrap, lab: np.ndarray, n: int,
                       feature_index: Sequence[int] | None) -> tuple[list[float], set[int]]:
    """Each obstacle's ``q`` and the features that stand for an obstacle."""
    if feature_index is not None:
        index = [int(i) for i in feature_index]
        if len(index) != n or any(not 0 <= i < len(boot.features) for i in index):
            raise ParameterError(f"feature_index: expected one index in [0, {len(boot.features)}) per obstacle "
                                 f"1..{n}, got {index}")
        return [float(boot.q[i]) for i in index], set(index)
    best = [0.0] * n
    used = set()
    for i in boot.candidates():  # the most probable candidate whose death cell lies in the obstacle
        k = int(lab[boot.features[i].death_cell])
        if k > 0:
            best[k - 1] = max(best[k - 1], float(boot.q[i]))
            used.add(i)
    return best, used


def evidence_from_maps(boot: FeatureBootstrap, labels: np.ndarray, state: np.ndarray, grid: Grid, *,
                       feature_index: Sequence[int] | None = None) -> tuple[ObstacleEvidence, ...]:
    """One :class:`ObstacleEvidence` per counted obstacle and per other candidate feature.

    Parameters
    ----------
    boot : FeatureBootstrap
        The features and their ``q`` (``boot.features`` is the sequence the segmentation was given).
    labels : array_like, shape (ny, nx), int
        0 free, ``1..N`` counted obstacles, -1 wall cells.
    state : array_like, shape (ny, nx), int
        0 free, 1 obstacle, 2 unknown.
    grid : Grid
        The grid of the maps.
    feature_index : sequence of int, optional, keyword-only
        The feature (index into ``boot.features``) of each obstacle ``1..N``
        (``Segmentation.feature_index``). Without it an obstacle takes the ``q`` of the most
        probable candidate whose death cell lies in it (0 when none does).

    Returns
    -------
    tuple of ObstacleEvidence
        The obstacles ``1..N`` first (label order; centroid and area of their cells), then the
        candidates (``q > Q_MIN``) outside every obstacle (centroid: their death cell; area 0;
        explored unless their death cell is unknown). A candidate inside an obstacle is that
        obstacle again and is left out.

    Raises
    ------
    ParameterError
        For maps of the wrong shape or type, an obstacle label without cells, or a
        `feature_index` that does not name one feature of `boot` per obstacle.
    """
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
    lab = _map(labels, "labels", grid)
    st = _map(state, "state", grid)
    n = int(lab.max(initial=0))
    q_of, used = _obstacle_features(boot, lab, n, feature_index)
    area = grid.resolution ** 2
    counted = []
    for k in range(1, n + 1):
        iy, ix = np.nonzero(lab == k)
        if iy.size == 0:
            raise ParameterError(f"labels: expected cells for every obstacle 1..{n}, got none for {k}")
        counted.append(ObstacleEvidence(k, _centroid(iy, ix, grid), float(iy.size * area), q_of[k - 1], True))
    others = []
    for i in boot.candidates():
        cy, cx = boot.features[i].death_cell
        if i in used or lab[cy, cx] > 0:
            continue
        others.append(ObstacleEvidence(0, _centroid(np.array([cy]), np.array([cx]), grid), 0.0, float(boot.q[i]),
                                       bool(st[cy, cx] != UNKNOWN)))
    return tuple(counted) + tuple(others)
