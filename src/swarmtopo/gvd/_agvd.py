"""The AGVD stage's entry point: :class:`AGVD` and :func:`wave_propagation` (paper Sec. IV-A3)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validate import check_choice
from ..errors import ParameterError
from ..grid import Grid
from ..segmentation import obstacle_boundary
from . import _kernels as _k
from ._corridors import corridor_roadmap
from ._literal import wave_literal
from ._params import GvdParams
from ._repair import repair, seed_empty_regions
from ._sites import (
    blocked_sites,
    node_kinds,
    site_labels,
    site_names,
    validate_boundary,
    validate_obstacles,
    validate_unknown,
)
from ._verify import verify
from ._wave import wave_euclid

__all__ = ["AGVD", "keep_clear", "wave_propagation"]


@dataclass(frozen=True, eq=False)
class AGVD:
    """The approximate Generalized Voronoi Diagram of a segmented domain.

    Attributes
    ----------
    mask : (ny, nx) ndarray of bool
        The AGVD cells (an 8-connected cell set). For ``"euclidean"`` only free cells, one cell
        wide away from junctions, with one hole per obstacle. For ``"literal"`` the
        ``gvd_nodes`` of Algorithm 1 inside the grid, which may include obstacle boundary cells
        (never unknown cells: their marks are dropped).
    labels : (ny, nx) ndarray of int32
        Nearest-site label per cell: ``1..N_O`` obstacles, ``N_O+1..N_O+U`` unknown regions (with
        `unknown`), then four walls (south, east, north, west). Occupied and unknown cells carry
        their own site's label; -1 where the wave did not arrive.
    distance : (ny, nx) ndarray of float64
        Metres from the cell centre to the centre of its nearest site cell (an obstacle
        boundary cell, a wall cell or a virtual frame cell just outside the grid), i.e. the
        Euclidean distance transform of the padded map for ``"euclidean"`` and the 4-neighbour
        path length for ``"literal"``. 0 on occupied cells, inf where the wave did not arrive.
    grid : Grid
    method : str
        ``"euclidean"`` or ``"literal"``.
    n_sites : int
        ``N_O + U + 4``.
    site_names : tuple of str
        ``site_names[k - 1]`` names label ``k``: ``("obstacle 1", ..., "unknown 1", ...,
        "wall south", "wall east", "wall north", "wall west")``.
    n_unknown : int
        ``U``, the number of interior unknown regions that are sites of their own (0 without
        `unknown`).
    """

    mask: np.ndarray
    labels: np.ndarray
    distance: np.ndarray
    grid: Grid
    method: str
    n_sites: int
    site_names: tuple[str, ...]
    n_unknown: int = 0

    @property
    def n_obstacles(self) -> int:
        """N_O, the number of interior obstacle sites."""
        return self.n_sites - 4 - self.n_unknown


# --------------------------------------------------------------------------- the stage


def wave_propagation(obstacles: np.ndarray, boundary: np.ndarray, grid: Grid, *, method: str = GvdParams.method,
                     progress: Callable[[float], None] | None = None, unknown: np.ndarray | None = None,
                     roadmap: str = "gvd") -> AGVD:
    """Build the AGVD of a segmented domain by labelled wave propagation (paper Alg. 1).

    Parameters
    ----------
    obstacles : (ny, nx) ndarray of int
        Segmentation labels: 0 free, ``1..N_O`` interior obstacles (4-connected components not
        touching the grid boundary), -1 occupied cells of components touching the boundary.
    boundary : (ny, nx) ndarray of int
        ``i`` on :math:`\\partial\\mathcal{O}_i` (obstacle cells with fewer than four obstacle
        4-neighbours; every cell of obstacle ``i`` with a free 4-neighbour must be there), -1 on
        the boundary of wall components, 0 elsewhere.
    grid : Grid
        The grid of both arrays; ``grid.shape == obstacles.shape``.
    method : {"euclidean", "literal"}, optional
        ``"euclidean"`` (default): the corrected wave propagation with guaranteed topology
        (see :mod:`swarmtopo.gvd`). ``"literal"``: Algorithm 1, lines 17-34, as printed.
    progress : callable, optional
        ``progress(fraction)`` with a float in [0, 1], called between chunks of the wave and at
        the end.
    unknown : (ny, nx) ndarray of bool, optional
        Unknown cells (``Segmentation.state == 2``): blocked like obstacles, so never on the
        AGVD and never in a free region. The sites are then the blocked 4-components
        (:func:`~swarmtopo.gvd._sites.blocked_sites`): each obstacle (with the unknown cells
        4-connected to it), each interior component of unknown cells alone, and the walls (with
        every blocked component touching the grid boundary); the AGVD has one loop per
        interior site, ``b1 = N_O + U``. None (default): no unknown cells, bit-identical to
        leaving it out.
    roadmap : {"gvd", "corridors"}, optional
        ``"gvd"`` (default of this function): the paper's pure GVD as above. ``"corridors"`` (the
        default of the builds, :class:`GvdParams`): the GVD of the interior obstacles plus the
        corridor axes, by an exact feature transform and a distance-ordered homotopic thinning
        (:mod:`swarmtopo.gvd._corridors`); ``labels`` and ``distance`` then come from the exact
        Euclidean feature transform. Only with ``method="euclidean"``; ``"literal"`` ignores it.

    Returns
    -------
    AGVD

    Raises
    ------
    ParameterError
        Inconsistent arrays or an unknown method.
    TopologyError
        (``"euclidean"``) an internal invariant failed: the repaired AGVD does not have one
        hole per obstacle or is disconnected within a free region.

    Examples
    --------
    >>> import numpy as np
    >>> from swarmtopo.grid import Grid
    >>> from swarmtopo.gvd import betti_numbers
    >>> obs = np.zeros((30, 30), np.int32); obs[12:18, 12:18] = 1
    >>> bnd = np.where(obs == 1, 1, 0); bnd[13:17, 13:17] = 0
    >>> agvd = wave_propagation(obs, bnd, Grid(0.1, (0.0, 0.0), (30, 30)))
    >>> betti_numbers(agvd.mask)
    (1, 1)
    """
    check_choice(method, "method", GvdParams.METHODS)
    check_choice(roadmap, "roadmap", GvdParams.ROADMAPS)
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress: expected a callable or None, got {type(progress).__name__}")
    obs, n_o = validate_obstacles(obstacles, grid)
    bnd = validate_boundary(boundary, obs)
    n_u = 0
    unk = None if unknown is None else validate_unknown(unknown, grid)
    if unk is not None:
        obs, n_o, n_u = blocked_sites(obs, unk)
        bnd = np.where(obstacle_boundary(obs != 0), obs, 0).astype(np.int32)
        n_o += n_u
    site = site_labels(obs, n_o)
    kind = node_kinds(obs, bnd)
    if method == "euclidean" and roadmap == "corridors":
        mask, label, dist = corridor_roadmap(kind, site, n_o, h=grid.resolution, progress=progress)
    else:
        if method == "euclidean":
            mask, label, dist, reached = _euclidean(kind, site, n_o, grid.resolution, progress)
        else:
            mask, label, dist, reached = _literal(kind, site, grid.resolution, progress)
            if unk is not None:  # line 24 may pick a site cell: never an unknown one
                mask[1:-1, 1:-1] &= ~unk
        dist[~reached] = np.inf
        occupied = (site != 0).ravel()
        dist[occupied] = 0.0
        label = np.where(occupied, site.ravel(), label)
    if progress is not None:
        progress(1.0)
    py, px = kind.shape
    inner = (slice(1, -1), slice(1, -1))
    return AGVD(
        mask=np.ascontiguousarray(mask[inner]),
        labels=np.ascontiguousarray(label.reshape(py, px)[inner], dtype=np.int32),
        distance=np.ascontiguousarray(dist.reshape(py, px)[inner]),
        grid=grid,
        method=method,
        n_sites=n_o + 4,
        site_names=site_names(n_o - n_u, n_u),
        n_unknown=n_u,
    )


_Wave = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def keep_clear(agvd: AGVD, margin_m: float) -> AGVD:
    """`agvd` without the cells whose clearance lower bound is not positive.

    A cell keeps a clearance of about ``distance - h / 2`` from its nearest site (the distance
    runs between cell centres, the site cell's edge lies half a cell nearer). When the sites'
    edges are only known to within `margin_m` (the positional uncertainty ``sigma_eff`` of an
    evidence build), the clearance is only known to be at least ``distance - h / 2 - margin_m``,
    and a cell where that is not positive may lie in an obstacle the blur made smaller: it is
    dropped, so every roadmap cell left has a positive lower bound. (For ``method="literal"``
    the distance is a 4-neighbour path length, never below the Euclidean one, so the rule keeps
    a little more there.)

    Parameters
    ----------
    agvd : AGVD
    margin_m : float
        Metres, ``>= 0``; 0 keeps every cell.

    Returns
    -------
    AGVD
        The same AGVD with ``mask`` restricted (a new object; labels and distances unchanged).

    Examples
    --------
    >>> from swarmtopo.grid import Grid
    >>> obst = np.zeros((9, 9), np.int32); obst[4, 4] = 1
    >>> a = wave_propagation(obst, obst.copy(), Grid(0.1, (0.0, 0.0), (9, 9)))
    >>> kept = keep_clear(a, 0.12)
    >>> bool(kept.mask.sum() < a.mask.sum()), bool(np.all(kept.distance[kept.mask] - 0.05 > 0.12))
    (True, True)
    """
    m = float(margin_m)
    if not (m >= 0.0 and math.isfinite(m)):
        raise ParameterError(f"margin_m: expected a non-negative number of metres, got {margin_m!r}")
    if m == 0.0:
        return agvd
    mask = agvd.mask & (agvd.distance - 0.5 * agvd.grid.resolution > m)
    mask.setflags(write=False)
    return dataclasses.replace(agvd, mask=mask)


def _euclidean(kind: np.ndarray, site: np.ndarray, n_o: int, h: float,
               progress: Callable[[float], None] | None) -> _Wave:
    """Wave, marking, repair and check: padded mask, flat labels, distances (m) and reached cells."""
    py, px = kind.shape
    label, dist2, src = wave_euclid(kind, site, progress)
    marked = np.zeros(py * px, dtype=np.uint8)
    _k.mark_pairs(kind.ravel(), label, src, py, px, marked)
    mask = repair(marked.view(bool).reshape(py, px), kind, site)
    seed_empty_regions(mask, kind, dist2)
    verify(mask, kind, site, n_o)
    return mask, label, np.sqrt(dist2.astype(np.float64)) * h, dist2 < _k.INF32


def _literal(kind: np.ndarray, site: np.ndarray, h: float, progress: Callable[[float], None] | None) -> _Wave:
    """Algorithm 1 as printed: padded gvd_nodes, flat labels, distances (m) and reached cells."""
    py, px = kind.shape
    label, srcv, gvd = wave_literal(kind, site, progress)
    return gvd.view(bool).reshape(py, px), label, srcv.astype(np.float64) * h, srcv < _k.INF_KEY
