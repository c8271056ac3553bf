"""Obstacle segmentation (paper Section IV-A2) and the three-state map.

Two segmentations share one result type, :class:`Segmentation`.

Threshold segmentation (the paper's, :func:`segment_obstacles`)
---------------------------------------------------------------
Obstacle cells are the cells with ``p_free < alpha`` (``alpha = alpha_opt`` from the barcode). The
comparison is made exactly as in :mod:`swarmtopo.topology`: a cell is an obstacle iff
``1.0 - p_free > delta`` with ``delta = 1.0 - alpha`` (or `delta` passed directly), on the same
``f = 1.0 - p_free`` array the filtration uses, so that ``alpha=barcode.alpha_opt`` (or
``delta=barcode.delta_opt``) selects exactly the complement of ``K_delta_opt``.

The obstacle graph joins 4-neighbouring obstacle cells. Instead of the paper's random-start
breadth-first searches, every 4-connected component is labelled at once
(:func:`swarmtopo._digital.interior_components`):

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
:func:`segment_occupancy` applies the same labelling to an exact occupancy grid.

Feature segmentation (:func:`segment_features`)
-----------------------------------------------
The obstacles are the significant H1 features of the barcode that explored free space
encloses, each grown to the half-maximum edge of the blurred score; low-probability regions
attached to the boundary are walls when explored; what the data does not constrain is
``unknown`` (``state == 2``), never an obstacle; so are the candidate holes that were not
counted but may be obstacles (``Segmentation.candidates``), which stay explored for the count
(``Segmentation.explored_state``). See :func:`segment_features`. :func:`with_candidates` adds
cells to them (the build's hidden-obstacle scan, :func:`~swarmtopo.confidence.hidden_obstacles`).

``state`` is 0 free, 1 obstacle or wall (exactly ``labels != 0``), 2 unknown
(:data:`FREE`, :data:`OBSTACLE`, :data:`UNKNOWN`).

Modules
-------
``_model`` (:class:`Segmentation`, :class:`UnknownRegion`), ``_threshold`` (the threshold
segmentations), ``_cores`` (feature and wall cores), ``_grow`` (explored test, growth),
``_features`` (:func:`segment_features`).
"""

from ._cores import FeatureLike
from ._features import segment_features
from ._model import FREE, OBSTACLE, UNKNOWN, WALL, Segmentation, UnknownRegion, with_candidates
from ._threshold import obstacle_boundary, segment_obstacles, segment_occupancy

__all__ = ["FREE", "OBSTACLE", "UNKNOWN", "WALL", "FeatureLike", "Segmentation", "UnknownRegion", "obstacle_boundary",
           "segment_features", "segment_obstacles", "segment_occupancy", "with_candidates"]
