"""The result of the segmentation stage: :class:`Segmentation` and :class:`UnknownRegion`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._digital import BORDER
from ..errors import ParameterError

__all__ = ["FREE", "OBSTACLE", "UNKNOWN", "WALL", "Segmentation", "UnknownRegion", "with_candidates"]

#: Label of low-probability cells attached to the grid boundary.
WALL = BORDER
#: ``state`` of a free cell.
FREE = 0
#: ``state`` of an obstacle or wall cell (``labels != 0``).
OBSTACLE = 1
#: ``state`` of a cell the data says nothing reliable about.
UNKNOWN = 2


@dataclass(frozen=True)
class UnknownRegion:
    """One 4-connected region of unknown cells (``state == 2``).

    Attributes
    ----------
    label : int
        ``1..n``, numbered by the region's lowest flat (row-major) cell index; the value of
        ``Segmentation.unknown_labels`` on its cells.
    bbox : tuple of float
        ``(xmin, xmax, ymin, ymax)`` of the region's cells (their edges), metres.
    area_m2 : float
        Number of cells times ``h^2``, square metres.
    mean_coverage : float
        Mean coverage over the region's cells, in [0, 1].
    """

    label: int
    bbox: tuple[float, float, float, float]
    area_m2: float
    mean_coverage: float

    def to_dict(self) -> dict[str, Any]:
        """``{"label", "bbox": [xmin, xmax, ymin, ymax], "area_m2", "mean_coverage"}`` (JSON-ready)."""
        return {"label": self.label, "bbox": list(self.bbox), "area_m2": self.area_m2,
                "mean_coverage": self.mean_coverage}


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Labelled obstacles, their boundaries and the three-state map.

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
        Threshold used: obstacle cells have ``p_free < alpha`` (for
        :func:`~swarmtopo.segmentation.segment_features`, the threshold of the wall cells).
    state : ndarray, shape (ny, nx), int8
        ``0`` free, ``1`` obstacle or wall (exactly where ``labels != 0``), ``2`` unknown. Default
        (threshold segmentations): ``1`` where ``labels != 0``, else ``0``. Read-only.
    feature_index : tuple of int
        ``feature_index[i - 1]`` is the index, in the feature sequence given to
        :func:`~swarmtopo.segmentation.segment_features`, of the H1 feature of obstacle ``i``;
        empty for threshold segmentations.
    unknown_regions : tuple of UnknownRegion
        The 4-connected regions of unknown cells, by label.
    unknown_labels : ndarray, shape (ny, nx), int32
        ``k`` on the cells of unknown region ``k``, 0 elsewhere. Default zeros. Read-only.
    core : ndarray, shape (ny, nx), int32, or None
        The obstacles before growth (same labels, a subset of their cells); None for threshold
        segmentations. Read-only.
    candidates : ndarray, shape (ny, nx), bool
        The explored cells where an obstacle that was not counted may be: the candidate holes
        (``segment_features(..., candidates=...)``) and the cells :func:`with_candidates` adds
        (the hidden-obstacle scan of :func:`~swarmtopo.confidence.hidden_obstacles`). Unknown in
        ``state``, so that the roadmap keeps out of them, but not in ``unknown_regions`` or
        ``unknown_labels`` (the count's distribution and the verdict's detection power carry
        their doubt). Default all False. Read-only.
    estimate : ndarray, shape (ny, nx), int32
        The best estimate of each obstacle's shape, labelled as ``labels`` and within them
        (``labels`` are the keep-out shapes the roadmap is built on, grown by the margin of the
        path segments' spread; :func:`~swarmtopo.segmentation.segment_features`, Notes 5).
        Default: ``labels``. Read-only.
    """

    labels: np.ndarray
    boundary: np.ndarray
    n_obstacles: int
    alpha: float
    state: np.ndarray = field(default=None)  # type: ignore[arg-type]  # filled in __post_init__
    feature_index: tuple[int, ...] = ()
    unknown_regions: tuple[UnknownRegion, ...] = ()
    unknown_labels: np.ndarray = field(default=None)  # type: ignore[arg-type]  # filled in __post_init__
    core: np.ndarray | None = None
    candidates: np.ndarray = field(default=None)  # type: ignore[arg-type]  # filled in __post_init__
    estimate: np.ndarray = field(default=None)  # type: ignore[arg-type]  # filled in __post_init__

    def __post_init__(self) -> None:
        if self.estimate is None:
            object.__setattr__(self, "estimate", self.labels)
        if self.state is None:
            object.__setattr__(self, "state", _read_only((np.asarray(self.labels) != 0).astype(np.int8)))
        if self.unknown_labels is None:
            object.__setattr__(self, "unknown_labels", _read_only(np.zeros(np.shape(self.labels), dtype=np.int32)))
        if self.candidates is None:
            object.__setattr__(self, "candidates", _read_only(np.zeros(np.shape(self.labels), dtype=bool)))

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (int(self.labels.shape[0]), int(self.labels.shape[1]))

    @property
    def obstacle_cells(self) -> np.ndarray:
        """(ny, nx) bool: every low-probability cell (interior obstacles and walls)."""
        cells: np.ndarray = self.labels != 0
        return cells

    @property
    def unknown(self) -> np.ndarray:
        """(ny, nx) bool: the unknown cells (``state == 2``)."""
        cells: np.ndarray = self.state == UNKNOWN
        return cells

    @property
    def explored_state(self) -> np.ndarray:
        """(ny, nx) int8: ``state`` with the candidate holes given back as free (0).

        What the count's evidence reads: a candidate hole is explored space whose doubt is
        priced in the count's distribution, not unexplored space.
        """
        out: np.ndarray = np.where(self.candidates, np.int8(FREE), self.state).astype(np.int8)
        return out

    def obstacle(self, i: int) -> np.ndarray:
        """(ny, nx) bool mask of obstacle `i` (``1..n_obstacles``; ``-1`` for the walls)."""
        self._check_id(i)
        cells: np.ndarray = self.labels == i
        return cells

    def boundary_cells(self, i: int) -> np.ndarray:
        """(k, 2) int64 ``(iy, ix)`` indices of ``dO_i`` in row-major order (``-1``: walls)."""
        self._check_id(i)
        return np.argwhere(self.boundary == i)

    def _check_id(self, i: int) -> None:
        if not (i == WALL or 1 <= i <= self.n_obstacles):
            raise ParameterError(f"obstacle id must be -1 or in 1..{self.n_obstacles}, got {i!r}")


def with_candidates(segmentation: Segmentation, cells: np.ndarray) -> Segmentation:
    """`segmentation` with its free `cells` made candidates: unknown in ``state`` (the roadmap
    keeps out of them), free again in ``explored_state``; obstacles, walls and unknown cells stay.

    Parameters
    ----------
    segmentation : Segmentation
    cells : (ny, nx) ndarray of bool

    Returns
    -------
    Segmentation
        A new segmentation (the input is not changed); labels, boundaries and unknown regions
        are the same.

    Examples
    --------
    >>> labels = np.zeros((3, 4), np.int32); labels[1, 1] = 1
    >>> seg = Segmentation(labels, labels.copy(), 1, 0.5)
    >>> out = with_candidates(seg, np.ones((3, 4), bool))
    >>> out.state.tolist()[1], out.explored_state.tolist()[1]
    ([2, 1, 2, 2], [0, 1, 0, 0])
    """
    add = np.asarray(cells)
    if add.shape != segmentation.shape or add.dtype != np.bool_:
        raise ParameterError(f"cells: expected a {segmentation.shape} bool array, got shape {add.shape} and "
                             f"dtype {add.dtype}")
    add = add & (segmentation.state == FREE)
    state = np.where(add, np.int8(UNKNOWN), segmentation.state).astype(np.int8)
    return dataclasses.replace(segmentation, state=_read_only(state),
                               candidates=_read_only(segmentation.candidates | add))
