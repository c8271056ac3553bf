"""The ``"corridors"`` roadmap: the GVD of the interior obstacles plus the corridor axes, O(M).

Why
---
On real buildings most walls are attached to the map's frame, so the paper's sites (each
interior obstacle and the four walls) give no Voronoi edge between two walls attached to the
same side, no branch along a corridor lined by one wall component, and none into dead ends.

Sites
-----
Every interior obstacle (a blocked 4-component not touching the grid boundary; with unknown
cells, see :func:`~swarmtopo.gvd.blocked_sites`) is a site of its own. The domain boundary (the
virtual frame) and every wall-attached component are sites too; between two of *these*, a GVD
edge is a corner spur (it runs into the corner where the component meets the frame, or where
two wall components meet), so there the corridor test decides, not the label.

Construction
------------
1. **Exact nearest sites.** The feature transform (:func:`swarmtopo._edt.feature_transform`, bit
   for bit ``scipy.ndimage.distance_transform_edt(return_indices=True)``, in parallel) gives
   each free cell its nearest blocked cell (its *feature*; the frame is blocked). The nearest
   obstacle point is always visible from a cell, so straight-line nearest sites are the exact
   GVD labels. The squared clearance is an exact integer from the feature.
2. **Anchors.** For every pair of 4-adjacent free cells with different features, the cell nearer
   the bisector of the two features is an anchor when (a) the features belong to different sites
   and one is an interior obstacle (the paper's GVD), or (b) the two features subtend an angle
   of at least ``angle`` (120 degrees) at the pair's midpoint and both cells have a clearance of
   at least sqrt(2) cells: a corridor whose two sides are lined by obstacles, whatever their
   sites, wider than a two-cell slot. At a convex corner of the free space of angle
   ``phi`` the features subtend ``180 - phi`` degrees, so the spurs into right-angled corners
   (90 degrees) are not anchors, while a corridor (180 degrees) and a dead end are.
3. **Distance-ordered homotopic thinning.** Every free cell, lowest clearance first (a counting
   sort), is deleted when it is a simple point and not an anchor; a cell that is not yet simple
   is checked again whenever a neighbour goes. Deleting simple points only is a deformation
   retraction, so the result has exactly one component per free region and one hole per
   interior obstacle, each around exactly that obstacle (tested; ``check=True`` checks it). It keeps the anchors and the
   highest-clearance cells joining them; nothing is joined by straight lines.
4. A topology-preserving thinning makes the anchors one cell wide (end points and places kept),
   and the dead-end branches that are mostly bridges to a short axis (a notch) are removed.

Every step is linear in the number of cells M (the EDT, the counting sort, one visit per cell
and at most eight re-checks per deletion).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np

from .._digital import RING, simple_point_lut
from .._edt import feature_transform
from . import _corridor_kernels as _ck
from . import _kernels as _k
from ._verify import verify

__all__ = ["ANGLE_DEG", "BRIDGE_SLACK", "MIN_AXIS_D2", "MIN_PLACE_D2", "corridor_roadmap", "nearest_features"]

#: The corridor angle (degrees): features seen at least this far apart make an anchor.
ANGLE_DEG = 120.0
#: Corridor-axis anchors need a squared clearance of at least this (cells^2): slots of one or two
#: cells (clearance 1) have none, so no spur runs into them (a slot joining two places is kept).
MIN_AXIS_D2 = 2
#: Local maxima of the clearance with a squared clearance of at least this (cells^2) are places
#: (rooms, the ends of dead ends): anchors whose branch is never pruned.
MIN_PLACE_D2 = 9
#: A dead-end branch is removed when its cells off the anchors outnumber those on them by more.
BRIDGE_SLACK = 3


def nearest_features(free: np.ndarray, site: np.ndarray, h: float = 1.0
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Feature transform of a padded free mask: the row and column of each cell's nearest blocked
    cell (flat int32 views), the squared clearance (int64, cells^2, 0 on blocked cells), the
    clearance times `h` (float64), the nearest site (int32, `site` of the feature; a blocked
    cell's own) and the largest squared clearance."""
    py, px = free.shape
    ind = feature_transform(free)
    fy, fx = ind[0].ravel(), ind[1].ravel()
    dist2 = np.empty(py * px, dtype=np.int64)
    dist = np.empty(py * px, dtype=np.float64)
    label = np.empty(py * px, dtype=np.int32)
    top = _ck.feature_dist2(free.ravel().view(np.uint8), fy, fx, np.ascontiguousarray(site, dtype=np.int32).ravel(),
                            py, px, float(h), dist2, dist, label)
    return fy, fx, dist2, dist, label, int(top)


def corridor_roadmap(kind: np.ndarray, site: np.ndarray, n_interior: int, *, h: float = 1.0,
                     angle: float = ANGLE_DEG, bridge_slack: int = BRIDGE_SLACK, check: bool = False,
                     progress: Callable[[float], None] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The corridors roadmap of a padded map.

    Parameters
    ----------
    kind : (py, px) ndarray of uint8
        Padded cell kinds (:func:`~swarmtopo.gvd._sites.node_kinds`); only ``FREE`` is read.
    site : (py, px) ndarray of int32
        Padded site labels (:func:`~swarmtopo.gvd._sites.site_labels`): ``1..n_interior`` the
        interior sites, larger labels the walls, 0 on free cells.
    n_interior : int
        The number of interior sites (obstacles and interior unknown regions).
    h : float, optional
        The cell side, metres (default 1: distances in cells).
    angle : float, optional
        The corridor angle in degrees (default :data:`ANGLE_DEG`).
    bridge_slack : int, optional
        A dead-end branch goes when its cells off the anchors outnumber those on them by more
        than this (default :data:`BRIDGE_SLACK`).
    check : bool, optional
        Run the topology check of the euclidean method
        (:func:`~swarmtopo.gvd._verify.verify`) on the result. Every step deletes simple points
        or end arcs only, so the topology holds by construction (and is tested); default False.
    progress : callable, optional
        ``progress(fraction)`` between the steps.

    Returns
    -------
    mask : (py, px) ndarray of bool
        The roadmap cells (free cells only, zero on the frame).
    label : (py * px,) ndarray of int32
        Nearest-site label of every cell (``site`` of its feature; its own on occupied cells).
    dist : (py * px,) ndarray of float64
        Clearance times `h` (the distance to the centre of the nearest blocked cell; 0 on
        blocked cells).
    """
    py, px = kind.shape
    free = kind == _k.FREE
    fy, fx, dist2, dist, label, top = nearest_features(free, site, h)
    if progress is not None:
        progress(0.4)
    f8 = free.ravel().view(np.uint8)
    site_f = site.ravel()
    anchor = np.zeros(py * px, dtype=np.uint8)
    _ck.axis_marks(f8, fy, fx, site_f, dist2, int(n_interior), py, px, math.cos(math.radians(angle)), MIN_AXIS_D2,
                   anchor)
    off8 = np.array([dy * px + dx for dy, dx in RING], dtype=np.int64)
    _ck.place_marks(f8, dist2, off8, MIN_PLACE_D2, anchor)
    order = _ck.distance_order(f8, dist2, top, numba.get_num_threads())
    if progress is not None:
        progress(0.6)
    mask = free.copy()
    _ck.homotopic_thinning(mask.ravel().view(np.uint8), anchor, order, off8, simple_point_lut())
    m8 = mask.ravel().view(np.uint8)
    cells = np.flatnonzero(m8 & (anchor != 3)).astype(np.int64)  # places stay through the thinning
    _k.thin(m8, cells, np.array([-px, 1, px, -1], dtype=np.int64), off8, simple_point_lut())
    _ck.prune_bridges(m8, anchor, off8, bridge_slack)
    if check:
        verify(mask, kind, site, n_interior)
    return mask, label, dist
