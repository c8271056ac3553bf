"""Stage 3: the approximate Generalized Voronoi Diagram by wave propagation (paper Sec. IV-A3).

The input is the obstacle segmentation of stage 2: ``obstacles`` (0 free, ``1..N_O`` interior
obstacles, -1 occupied cells of components attached to the walls) and ``boundary`` (``i`` on
:math:`\\partial\\mathcal{O}_i`, -1 on the boundary of wall components, 0 elsewhere).

Sites and labels
----------------
There are ``N_O + 4`` sites: obstacle ``i`` has label ``i`` and the four walls have labels
``N_O + 1 .. N_O + 4`` (south = the ``iy = 0`` side, east, north, west). The walls are a virtual
one-cell frame just outside the grid: frame row ``iy = -1`` (corners included) is south, row
``iy = ny`` (corners included) north, column ``ix = nx`` east and column ``ix = -1`` west. A
wall-attached cell (-1) takes the label of the nearest grid edge *among those its 4-connected
component touches* (ties in the order south, east, north, west; :func:`wall_edge_labels`), so a
bar standing on the south wall is all "south" and the corridor between it and the west wall keeps
its Voronoi branch.

Methods
-------
``"euclidean"`` (default)
    8-neighbour multi-source Dijkstra that propagates each cell's nearest source cell
    (vector propagation) with the exact squared Euclidean distance between cell centres as the
    priority, so labels and distances are those of the Euclidean distance transform up to rare
    one-cell differences. Every 4-adjacent pair of cells with different labels then gets one
    free cell marked (the one closer to the bisector of the two sources). The marked set
    separates the label regions, so every obstacle lies in its own hole; holes without an
    obstacle (label regions split by the marking) are filled, the set is thinned by a
    topology-preserving directional thinning, and components sharing a free region are joined
    by shortest free paths. The result is checked: one hole per obstacle, each containing
    exactly that obstacle, and one component per free 8-component that holds AGVD cells.
``"literal"``
    Lines 17-34 of Algorithm 1 as printed, on the same sites: 4-neighbours, unit distances
    (so ``src`` is the 4-neighbour path length), marking the neighbour ``q`` of line 24. Kept for
    comparison: it gives thick and broken sets without the obstacle loops (e.g. ``b1 = 0`` on a
    disc, an L and a 3x3 grid of pillars) and may mark obstacle boundary cells; marks on the
    virtual frame are dropped.

The functions :func:`reference_gvd`, :func:`gvd_error` and :func:`betti_numbers` are the
independent checks used by the tests and benchmarks.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from . import _gvd_kernels as _k
from .errors import ParameterError, TopologyError
from .grid import Grid

__all__ = ["AGVD", "wave_propagation", "reference_gvd", "gvd_error", "betti_numbers", "wall_edge_labels",
           "WALL_NAMES"]

WALL_NAMES: tuple[str, ...] = ("wall south", "wall east", "wall north", "wall west")
_METHODS = ("euclidean", "literal")
_CROSS = ndimage.generate_binary_structure(2, 1)
_SQUARE = ndimage.generate_binary_structure(2, 2)
_LUT = _k.simple_point_lut()
_CHUNK = 1 << 18


@dataclass(frozen=True, eq=False)
class AGVD:
    """The approximate Generalized Voronoi Diagram of a segmented domain.

    Attributes
    ----------
    mask : (ny, nx) ndarray of bool
        The AGVD cells (an 8-connected cell set). For ``"euclidean"`` only free cells, one cell
        wide away from junctions, with one hole per obstacle. For ``"literal"`` the
        ``gvd_nodes`` of Algorithm 1 inside the grid, which may include obstacle boundary cells.
    labels : (ny, nx) ndarray of int32
        Nearest-site label per cell: ``1..N_O`` obstacles, ``N_O+1..N_O+4`` walls (south, east,
        north, west). Occupied cells carry their own site's label; -1 where the wave did not
        arrive.
    distance : (ny, nx) ndarray of float64
        Metres from the cell centre to the centre of its nearest site cell (an obstacle
        boundary cell, a wall cell or a virtual frame cell just outside the grid), i.e. the
        Euclidean distance transform of the padded map for ``"euclidean"`` and the 4-neighbour
        path length for ``"literal"``. 0 on occupied cells, inf where the wave did not arrive.
    grid : Grid
    method : str
        ``"euclidean"`` or ``"literal"``.
    n_sites : int
        ``N_O + 4``.
    site_names : tuple of str
        ``site_names[k - 1]`` names label ``k``: ``("obstacle 1", ..., "wall south",
        "wall east", "wall north", "wall west")``.
    """

    mask: np.ndarray
    labels: np.ndarray
    distance: np.ndarray
    grid: Grid
    method: str
    n_sites: int
    site_names: tuple[str, ...]

    @property
    def n_obstacles(self) -> int:
        """N_O, the number of interior obstacles."""
        return self.n_sites - 4


# --------------------------------------------------------------------------- validation


def _as_label_array(a: object, name: str, shape: tuple[int, int] | None) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 2:
        raise ParameterError(f"{name}: expected a 2-D (ny, nx) integer array, got {arr.ndim}-D")
    if not (np.issubdtype(arr.dtype, np.integer) or arr.dtype == np.bool_):
        raise ParameterError(f"{name}: expected an integer array, got dtype {arr.dtype}")
    if shape is not None and arr.shape != tuple(shape):
        raise ParameterError(f"{name}: expected shape {tuple(shape)} (the grid's (ny, nx)), got {arr.shape}")
    if arr.size and (arr.min() < -1 or arr.max() > np.iinfo(np.int32).max - 8):
        raise ParameterError(f"{name}: expected values >= -1, got min {arr.min()}")
    return np.ascontiguousarray(arr, dtype=np.int32)


def _validate_obstacles(obstacles: object, grid: Grid) -> tuple[np.ndarray, int]:
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
    obs = _as_label_array(obstacles, "obstacles", grid.shape)
    n_o = int(obs.max(initial=0))
    if n_o > 0:
        counts = np.bincount(obs[obs > 0].ravel(), minlength=n_o + 1)
        missing = np.flatnonzero(counts[1:] == 0) + 1
        if missing.size:
            raise ParameterError(f"obstacles: labels must be 1..N_O without gaps; missing {missing[:5].tolist()}")
    edge = np.concatenate([obs[0], obs[-1], obs[:, 0], obs[:, -1]])
    if (edge > 0).any():
        raise ParameterError("obstacles: an interior obstacle (label > 0) touches the grid boundary; "
                             "obstacles touching the boundary must be labelled -1")
    for a, b, axis in ((obs[:, :-1], obs[:, 1:], "x"), (obs[:-1, :], obs[1:, :], "y")):
        bad = (a != 0) & (b != 0) & (a != b)
        if bad.any():
            iy, ix = np.argwhere(bad)[0]
            raise ParameterError(f"obstacles: differently labelled occupied cells are 4-adjacent along {axis} "
                                 f"at (iy, ix) = ({iy}, {ix}); components must be 4-connected components")
    if (obs == -1).any():
        comp, n = ndimage.label(obs == -1, structure=_CROSS)
        touching = np.zeros(n + 1, dtype=bool)
        touching[np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]])] = True
        if not touching[1:].all():
            k = int(np.flatnonzero(~touching[1:])[0]) + 1
            iy, ix = np.argwhere(comp == k)[0]
            raise ParameterError(f"obstacles: a component labelled -1 at (iy, ix) = ({iy}, {ix}) does not touch "
                                 "the grid boundary; interior obstacles need labels 1..N_O")
    return obs, n_o


def _free_4_neighbour(free: np.ndarray) -> np.ndarray:
    """(ny, nx) bool: cells with at least one free 4-neighbour inside the grid."""
    out = np.zeros_like(free)
    out[1:, :] |= free[:-1, :]
    out[:-1, :] |= free[1:, :]
    out[:, 1:] |= free[:, :-1]
    out[:, :-1] |= free[:, 1:]
    return out


def _validate_boundary(boundary: object, obs: np.ndarray) -> np.ndarray:
    bnd = _as_label_array(boundary, "boundary", obs.shape)
    free = obs == 0
    if (bnd[free] != 0).any():
        raise ParameterError("boundary: expected 0 on free cells (obstacles == 0)")
    pos = bnd > 0
    if (bnd[pos] != obs[pos]).any():
        raise ParameterError("boundary: a cell labelled i > 0 is not a cell of obstacle i")
    if (obs[bnd == -1] != -1).any():
        raise ParameterError("boundary: a cell labelled -1 is not a wall-attached cell (obstacles == -1)")
    need = (obs > 0) & _free_4_neighbour(free)
    if (bnd[need] != obs[need]).any():
        iy, ix = np.argwhere(need & (bnd != obs))[0]
        raise ParameterError(f"boundary: obstacle cell (iy, ix) = ({iy}, {ix}) borders free space but is not on "
                             f"the boundary of obstacle {obs[iy, ix]}")
    return bnd


# --------------------------------------------------------------------------- sites


def wall_edge_labels(obstacles: np.ndarray) -> np.ndarray:
    """The grid edge that each wall-attached cell belongs to.

    A wall-attached cell (label -1) takes the nearest grid edge *among those its 4-connected
    component of -1 cells touches*, the distance being counted in cells from the cell to the edge
    row or column; ties go to the first edge in the order south, east, north, west. This is the
    rule behind the wall sites of :func:`wave_propagation` (labels ``N_O + k``) and of the ground
    truth in :mod:`swarmtopo.evaluate` (site ids ``-k``).

    Parameters
    ----------
    obstacles : (ny, nx) array_like of int
        Segmentation labels; only the cells equal to -1 are looked at.

    Returns
    -------
    (ny, nx) ndarray of int32
        ``k`` on every -1 cell: 1 south (the ``iy = 0`` side), 2 east (``ix = nx - 1``), 3 north
        (``iy = ny - 1``), 4 west (``ix = 0``); 0 on every other cell.

    Raises
    ------
    ParameterError
        When `obstacles` is not a 2-D array.

    Examples
    --------
    >>> import numpy as np
    >>> obs = np.zeros((4, 5), np.int32); obs[0, 1:4] = -1; obs[1:3, 4] = -1
    >>> wall_edge_labels(obs)[[0, 1, 2], [2, 4, 4]].tolist()
    [1, 2, 2]
    """
    obs = np.asarray(obstacles)
    if obs.ndim != 2:
        raise ParameterError(f"obstacles: expected a 2-D (ny, nx) array, got {obs.ndim}-D")
    ny, nx = obs.shape
    out = np.zeros((ny, nx), dtype=np.int32)
    wall = obs == -1
    if not wall.any():
        return out
    comp, n = ndimage.label(wall, structure=_CROSS)
    touches = np.zeros((4, n + 1), dtype=bool)  # S, E, N, W
    touches[0, comp[0]] = True
    touches[1, comp[:, -1]] = True
    touches[2, comp[-1]] = True
    touches[3, comp[:, 0]] = True
    touches[:, 0] = False
    iy, ix = np.nonzero(wall)
    d = np.stack([iy, nx - 1 - ix, ny - 1 - iy, ix]).astype(np.int64)
    d = np.where(touches[:, comp[iy, ix]], d, np.int64(1) << 40)
    out[iy, ix] = np.argmin(d, axis=0).astype(np.int32) + 1
    return out


def _site_labels(obs: np.ndarray, n_o: int) -> np.ndarray:
    """(ny+2, nx+2) int32 site label of every occupied cell and frame cell, 0 on free cells."""
    ny, nx = obs.shape
    south, east, north, west = n_o + 1, n_o + 2, n_o + 3, n_o + 4
    site = np.zeros((ny + 2, nx + 2), dtype=np.int32)
    site[:, 0] = west
    site[:, -1] = east
    site[0, :] = south
    site[-1, :] = north
    inner = site[1:-1, 1:-1]
    inner[obs > 0] = obs[obs > 0]
    edge = wall_edge_labels(obs)
    wall = edge > 0
    inner[wall] = edge[wall] + n_o  # edge k (1 south .. 4 west) is site N_O + k
    return site


def _node_kinds(obs: np.ndarray, bnd: np.ndarray | None) -> np.ndarray:
    """(ny+2, nx+2) uint8 kind: FREE, SOURCE (site cells the wave starts from) or BLOCKED."""
    ny, nx = obs.shape
    kind = np.full((ny + 2, nx + 2), _k.SOURCE, dtype=np.uint8)
    inner = kind[1:-1, 1:-1]
    free = obs == 0
    src = ~free & _free_4_neighbour(free)
    if bnd is not None:
        src |= bnd != 0
    inner[:] = _k.BLOCKED
    inner[src] = _k.SOURCE
    inner[free] = _k.FREE
    return kind


def _site_names(n_o: int) -> tuple[str, ...]:
    return tuple(f"obstacle {i}" for i in range(1, n_o + 1)) + WALL_NAMES


# --------------------------------------------------------------------------- wave propagation


def _heap_init(sources: np.ndarray, npix: int, max_key: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Heap array holding the sources (key 0), its size state and the packing shift."""
    shift = max(1, int(npix - 1).bit_length())
    if (int(max_key) << shift) >= (1 << 62):
        raise ParameterError(f"grid of {npix} cells is too large for the wave propagation")
    heap = np.empty(max(2 * sources.size, 1024), dtype=np.int64)  # grows in the kernels
    heap[: sources.size] = sources  # key 0: sorted cell indices are already a heap
    return heap, np.array([sources.size], dtype=np.int64), shift


def _run_chunks(step: Callable[[np.ndarray, int], tuple[int, np.ndarray]], heap: np.ndarray, total: int,
                progress: Callable[[float], None] | None, scale: float) -> None:
    done = 0
    while True:
        popped, heap = step(heap, _CHUNK)
        done += popped
        if progress is not None:
            progress(scale * min(1.0, done / max(total, 1)))
        if popped < _CHUNK:
            return


def _wave_euclid(kind: np.ndarray, site: np.ndarray, progress: Callable[[float], None] | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Labels (int32), squared distances (int32, cells^2) and source indices (int32), flat padded."""
    py, px = kind.shape
    npix = py * px
    if npix >= 2**31 or py * py + px * px >= 2**31:
        raise ParameterError(f"grid of shape {(py - 2, px - 2)} is too large for the wave propagation")
    kf = kind.ravel()
    label = site.ravel().copy()
    label[kf == _k.FREE] = -1
    dist2 = np.full(npix, _k.INF32, dtype=np.int32)
    src = np.full(npix, -1, dtype=np.int32)
    sources = np.flatnonzero(kf == _k.SOURCE).astype(np.int64)
    dist2[sources] = 0
    src[sources] = sources
    done = np.zeros(npix, dtype=np.uint8)
    heap, state, shift = _heap_init(sources, npix, py * py + px * px)
    total = int(np.count_nonzero(kf != _k.BLOCKED))
    _run_chunks(lambda hp, m: _k.wave_euclid_run(kf, label, dist2, src, done, hp, state, py, px, shift, m),
                heap, total, progress, 0.8)
    return label, dist2, src


def _wave_python(kind: np.ndarray, site: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plain-Python (heapq) version of the ``"euclidean"`` wave, the benchmark baseline.

    Same vector propagation, priorities ``(d2, cell)`` and lazy deletion as the compiled kernel,
    with ``heapq`` (binary heap of tuples) instead of the packed 4-ary heap, so it pops the cells
    in the same order and returns the same flat padded labels (int32) and squared distances
    (int32).
    """
    py, px = kind.shape
    kf = kind.ravel().tolist()
    label = site.ravel().tolist()
    npix = py * px
    inf = int(_k.INF32)
    dist2 = [inf] * npix
    src = [-1] * npix
    done = [False] * npix
    heap: list[tuple[int, int]] = []
    for p in range(npix):
        if kf[p] == _k.FREE:
            label[p] = -1
        elif kf[p] == _k.SOURCE:
            dist2[p] = 0
            src[p] = p
            heap.append((0, p))
    nbrs = ((0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1))
    while heap:
        d, n = heapq.heappop(heap)
        if done[n] or d != dist2[n]:
            continue
        done[n] = True
        s = src[n]
        sy, sx = divmod(s, px)
        ty, tx = divmod(n, px)
        lab = label[n]
        for dy, dx in nbrs:
            uy = ty + dy
            ux = tx + dx
            if uy < 0 or uy >= py or ux < 0 or ux >= px:
                continue
            u = uy * px + ux
            if kf[u] != _k.FREE or done[u]:
                continue
            d2 = (uy - sy) ** 2 + (ux - sx) ** 2
            if d2 < dist2[u]:
                dist2[u] = d2
                src[u] = s
                label[u] = lab
                heapq.heappush(heap, (d2, u))
    return np.array(label, dtype=np.int32), np.array(dist2, dtype=np.int32)


def _wave_literal(kind: np.ndarray, site: np.ndarray, progress: Callable[[float], None] | None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1, lines 17-34: labels, 4-neighbour distances (cells) and gvd_nodes, flat padded."""
    py, px = kind.shape
    npix = py * px
    kf = kind.ravel()
    label = site.ravel().copy()
    label[kf == _k.FREE] = -1  # line 5 (sites get their label in lines 8-16)
    srcv = np.full(npix, _k.INF_KEY, dtype=np.int64)  # line 3
    sources = np.flatnonzero(kf == _k.SOURCE).astype(np.int64)
    srcv[sources] = 0  # line 12
    done = np.zeros(npix, dtype=np.uint8)
    heap, state, shift = _heap_init(sources, npix, 2 * npix)
    gvd = np.zeros(npix, dtype=np.uint8)
    total = int(np.count_nonzero(kf != _k.BLOCKED))
    _run_chunks(lambda hp, m: _k.wave_literal_run(kf, label, srcv, done, hp, state, gvd, py, px, shift, m),
                heap, total, progress, 0.9)
    return label, srcv, gvd


# --------------------------------------------------------------------------- repair


def _complement_components(mask: np.ndarray) -> tuple[np.ndarray, int, int]:
    """4-components of the complement of a padded mask (frame is complement): (comp, n, outer)."""
    comp, n = ndimage.label(~mask, structure=_CROSS)
    return comp, n, int(comp[0, 0])


def _fill_spurious_holes(mask: np.ndarray, occupied: np.ndarray) -> int:
    """Fill, in place, the holes of `mask` (padded bool) that contain no occupied cell."""
    comp, n, outer = _complement_components(mask)
    if n <= 1:
        return 0
    has_occ = np.bincount(comp.ravel(), weights=occupied.ravel(), minlength=n + 1) > 0
    spurious = ~has_occ
    spurious[0] = False
    spurious[outer] = False
    if not spurious.any():
        return 0
    mask |= spurious[comp]
    return int(spurious.sum())


def _thin(mask: np.ndarray) -> None:
    py, px = mask.shape
    m = mask.ravel().view(np.uint8)
    cells = np.flatnonzero(m).astype(np.int64)
    off4 = np.array([-px, 1, px, -1], dtype=np.int64)
    off8 = np.array([1, px + 1, px, px - 1, -1, -px - 1, -px, -px + 1], dtype=np.int64)
    _k.thin(m, cells, off4, off8, _LUT)


def _n_free_components_with_mask(mask: np.ndarray, free: np.ndarray) -> int:
    fcomp, _ = ndimage.label(free, structure=_SQUARE)
    return int(np.unique(fcomp[mask]).size)


def _repair(mask: np.ndarray, kind: np.ndarray, site: np.ndarray) -> np.ndarray:
    """Fill spurious holes, thin and connect a padded marked set; returns the repaired mask."""
    occupied = site != 0
    free = kind == _k.FREE
    for _ in range(4):
        _fill_spurious_holes(mask, occupied)
        _thin(mask)
        comp, n = ndimage.label(mask, structure=_SQUARE)
        if n <= 1 or n == _n_free_components_with_mask(mask, free):
            return mask
        m = mask.ravel().view(np.uint8)
        _k.connect_components(kind.ravel(), comp.ravel().astype(np.int32), n, *mask.shape, m)
    raise TopologyError("AGVD repair did not converge: the AGVD stays disconnected")


def _seed_empty_regions(mask: np.ndarray, kind: np.ndarray, dist2: np.ndarray) -> None:
    """Give every free region the GVD misses (one bounded by a single site) its deepest cell.

    Such a pocket has no point equidistant from two sites, so the marked set is empty there;
    its cell of maximum clearance (lowest flat index on ties) keeps the roadmap covering every
    free region, as a one-cell component.
    """
    fcomp, n = ndimage.label(kind == _k.FREE, structure=_SQUARE)
    if n == 0:
        return
    covered = np.zeros(n + 1, dtype=bool)
    covered[np.unique(fcomp[mask])] = True
    missing = np.nonzero(~covered[1:])[0] + 1
    if missing.size == 0:
        return
    depth = dist2.reshape(mask.shape).astype(np.float64)
    for region in missing:
        cells = np.flatnonzero(fcomp == region)
        mask.flat[cells[np.argmax(depth.flat[cells])]] = True


def _verify(mask: np.ndarray, kind: np.ndarray, site: np.ndarray, n_o: int) -> None:
    """Raise TopologyError unless the padded mask has the topology the stage promises."""
    if (mask & (kind != _k.FREE)).any():
        raise TopologyError("AGVD contains an occupied cell")
    comp, n, outer = _complement_components(mask)
    obst = (site > 0) & (site <= n_o)
    if n_o:
        pairs = np.unique(comp[obst].astype(np.int64) * (n_o + 1) + site[obst])
        hole, ident = np.divmod(pairs, n_o + 1)
        if (hole == outer).any():
            raise TopologyError(f"AGVD does not enclose obstacle {int(ident[hole == outer][0])}")
        if np.unique(ident).size != ident.size:
            raise TopologyError("an obstacle is split between AGVD holes")
        if np.unique(hole).size != hole.size:
            raise TopologyError("an AGVD hole contains more than one obstacle")
    if n - 1 != n_o:  # components: the outer one plus one hole per obstacle
        raise TopologyError(f"AGVD has {n - 1} holes for {n_o} obstacles")
    _, b0 = ndimage.label(mask, structure=_SQUARE)
    if b0 > 1 and b0 != _n_free_components_with_mask(mask, kind == _k.FREE):
        raise TopologyError(f"AGVD has {b0} components")


# --------------------------------------------------------------------------- public API


def wave_propagation(obstacles: np.ndarray, boundary: np.ndarray, grid: Grid, *, method: str = "euclidean",
                     progress: Callable[[float], None] | None = None) -> AGVD:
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
        (see the module docstring). ``"literal"``: Algorithm 1, lines 17-34, as printed.
    progress : callable, optional
        ``progress(fraction)`` with a float in [0, 1], called between chunks of the wave and at
        the end.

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
    >>> obs = np.zeros((30, 30), np.int32); obs[12:18, 12:18] = 1
    >>> bnd = np.where(obs == 1, 1, 0); bnd[13:17, 13:17] = 0
    >>> agvd = wave_propagation(obs, bnd, Grid(0.1, (0.0, 0.0), (30, 30)))
    >>> betti_numbers(agvd.mask)
    (1, 1)
    """
    if method not in _METHODS:
        raise ParameterError(f"method: expected one of {_METHODS}, got {method!r}")
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress: expected a callable or None, got {type(progress).__name__}")
    obs, n_o = _validate_obstacles(obstacles, grid)
    bnd = _validate_boundary(boundary, obs)
    site = _site_labels(obs, n_o)
    kind = _node_kinds(obs, bnd)
    py, px = kind.shape
    h = grid.resolution
    if method == "euclidean":
        label, dist2, src = _wave_euclid(kind, site, progress)
        marked = np.zeros(py * px, dtype=np.uint8)
        _k.mark_pairs(kind.ravel(), label, src, py, px, marked)
        mask = _repair(marked.view(bool).reshape(py, px), kind, site)
        _seed_empty_regions(mask, kind, dist2)
        _verify(mask, kind, site, n_o)
        dist = np.sqrt(dist2.astype(np.float64)) * h
        reached = dist2 < _k.INF32
    else:
        label, srcv, gvd = _wave_literal(kind, site, progress)
        mask = gvd.view(bool).reshape(py, px)
        dist = srcv.astype(np.float64) * h
        reached = srcv < _k.INF_KEY
    dist[~reached] = np.inf
    occupied = (site != 0).ravel()
    dist[occupied] = 0.0
    label = np.where(occupied, site.ravel(), label)
    if progress is not None:
        progress(1.0)
    inner = (slice(1, -1), slice(1, -1))
    return AGVD(
        mask=np.ascontiguousarray(mask[inner]),
        labels=np.ascontiguousarray(label.reshape(py, px)[inner], dtype=np.int32),
        distance=np.ascontiguousarray(dist.reshape(py, px)[inner]),
        grid=grid,
        method=method,
        n_sites=n_o + 4,
        site_names=_site_names(n_o),
    )


def reference_gvd(obstacles: np.ndarray, grid: Grid) -> np.ndarray:
    """The discrete Euclidean GVD computed from the exact distance transform (ground truth).

    Every occupied cell and every cell of the virtual wall frame is a site pixel with the site
    labels of :func:`wave_propagation`. ``scipy.ndimage.distance_transform_edt`` with
    ``return_indices=True`` on the padded map gives each free cell its nearest site pixel and so
    its nearest-site label; the GVD is the set of free cells with a 4-neighbour (free cell, site
    pixel or frame cell) of a different label. Both cells of a free-free pair are included
    (the two-sided discrete GVD), so the set is up to two cells wide.

    Parameters
    ----------
    obstacles : (ny, nx) ndarray of int
        Segmentation labels as for :func:`wave_propagation`.
    grid : Grid

    Returns
    -------
    (ny, nx) ndarray of bool
    """
    obs, n_o = _validate_obstacles(obstacles, grid)
    site = _site_labels(obs, n_o)
    _, (iy, ix) = ndimage.distance_transform_edt(site == 0, return_indices=True)
    near = site[iy, ix]
    diff = np.zeros(near.shape, dtype=bool)
    diff[:, :-1] |= near[:, :-1] != near[:, 1:]
    diff[:, 1:] |= near[:, 1:] != near[:, :-1]
    diff[:-1, :] |= near[:-1, :] != near[1:, :]
    diff[1:, :] |= near[1:, :] != near[:-1, :]
    return (diff & (site == 0))[1:-1, 1:-1]


def gvd_error(mask: np.ndarray, reference: np.ndarray) -> dict[str, float | int]:
    """Distances (in cells) between an AGVD and a reference GVD.

    Parameters
    ----------
    mask, reference : (ny, nx) ndarray of bool

    Returns
    -------
    dict
        ``mean``, ``p95``, ``max``: distance from each `mask` cell to the nearest `reference`
        cell (Euclidean, cell centres); ``reverse_mean``, ``reverse_p95``, ``reverse_max``: from
        each `reference` cell to the nearest `mask` cell (coverage); ``n_mask`` and
        ``n_reference``: the cell counts. NaN when a set is empty.
    """
    m = np.asarray(mask)
    r = np.asarray(reference)
    if m.ndim != 2 or m.shape != r.shape:
        raise ParameterError(f"mask and reference: expected two 2-D arrays of one shape, got {m.shape} and {r.shape}")
    m = m.astype(bool)
    r = r.astype(bool)
    out: dict[str, float | int] = {"n_mask": int(m.sum()), "n_reference": int(r.sum())}
    for prefix, a, b in (("", m, r), ("reverse_", r, m)):
        if a.any() and b.any():
            d = ndimage.distance_transform_edt(~b)[a]
            out[prefix + "mean"] = float(d.mean())
            out[prefix + "p95"] = float(np.percentile(d, 95))
            out[prefix + "max"] = float(d.max())
        else:
            out[prefix + "mean"] = out[prefix + "p95"] = out[prefix + "max"] = math.nan
    return out


def betti_numbers(mask: np.ndarray) -> tuple[int, int]:
    """Betti numbers ``(b0, b1)`` of a cell set.

    ``b0`` counts the 8-connected components of `mask`; ``b1`` counts its holes, the
    4-connected components of the complement that do not touch the array border.

    Parameters
    ----------
    mask : (ny, nx) ndarray of bool

    Returns
    -------
    tuple of int
    """
    m = np.asarray(mask)
    if m.ndim != 2:
        raise ParameterError(f"mask: expected a 2-D array, got {m.ndim}-D")
    m = m.astype(bool)
    _, b0 = ndimage.label(m, structure=_SQUARE)
    padded = np.pad(~m, 1, constant_values=True)
    _, n = ndimage.label(padded, structure=_CROSS)
    return int(b0), int(n - 1)
