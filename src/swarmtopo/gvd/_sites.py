"""Sites of the AGVD stage: input checks, site labels, wall edge labels and cell kinds.

There are ``N_O + 4`` sites: obstacle ``i`` has label ``i`` and the four walls have labels
``N_O + 1 .. N_O + 4`` (south = the ``iy = 0`` side, east, north, west). The walls are a virtual
one-cell frame just outside the grid: frame row ``iy = -1`` (corners included) is south, row
``iy = ny`` (corners included) north, column ``ix = nx`` east and column ``ix = -1`` west. A
wall-attached cell (-1) takes the label of the nearest grid edge *among those its 4-connected
component touches* (:func:`wall_edge_labels`). Arrays built here for the kernels are *padded*:
``(ny + 2, nx + 2)``, the frame included (see :mod:`swarmtopo.gvd._kernels`).

With unknown cells (:func:`blocked_sites`) the sites are the 4-components of the *blocked* cells
(occupied or unknown): an interior component holding obstacles is the site of its lowest
obstacle label, an interior component of unknown cells only is a site of its own, and a
component touching the grid boundary belongs to the walls.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .._digital import CROSS, interior_components
from ..errors import ParameterError
from ..grid import Grid
from . import _kernels as _k
from . import _site_kernels as _sk

__all__ = ["WALL_NAMES", "blocked_sites", "node_kinds", "site_labels", "site_names", "validate_boundary", "validate_obstacles",
           "validate_unknown", "wall_edge_labels"]

#: Names of the four wall sites, labels ``N_O + 1 .. N_O + 4``.
WALL_NAMES: tuple[str, ...] = ("wall south", "wall east", "wall north", "wall west")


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


def validate_obstacles(obstacles: object, grid: Grid) -> tuple[np.ndarray, int]:
    """`obstacles` as a contiguous int32 label array and its N_O, or ParameterError."""
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
    obs = _as_label_array(obstacles, "obstacles", grid.shape)
    n_o = int(obs.max(initial=0))
    counts, *pairs = _sk.obstacle_scan(obs, max(n_o, 0))  # one pass: label counts, first bad pairs
    if n_o > 0:
        missing = np.flatnonzero(counts[1:] == 0) + 1
        if missing.size:
            raise ParameterError(f"obstacles: labels must be 1..N_O without gaps; missing {missing[:5].tolist()}")
    edge = np.concatenate([obs[0], obs[-1], obs[:, 0], obs[:, -1]])
    if (edge > 0).any():
        raise ParameterError("obstacles: an interior obstacle (label > 0) touches the grid boundary; "
                             "obstacles touching the boundary must be labelled -1")
    for (iy, ix), axis in (((pairs[0], pairs[1]), "x"), ((pairs[2], pairs[3]), "y")):
        if iy >= 0:
            raise ParameterError(f"obstacles: differently labelled occupied cells are 4-adjacent along {axis} "
                                 f"at (iy, ix) = ({iy}, {ix}); components must be 4-connected components")
    iy, ix = _sk.first_unreached_wall(obs)  # the first cell of the first -1 component off the border
    if iy >= 0:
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


def validate_boundary(boundary: object, obs: np.ndarray) -> np.ndarray:
    """`boundary` as a contiguous int32 array consistent with `obs`, or ParameterError."""
    bnd = _as_label_array(boundary, "boundary", obs.shape)
    free_bad, pos_bad, wall_bad, iy, ix = _sk.boundary_scan(bnd, np.ascontiguousarray(obs, dtype=np.int32))
    if free_bad:
        raise ParameterError("boundary: expected 0 on free cells (obstacles == 0)")
    if pos_bad:
        raise ParameterError("boundary: a cell labelled i > 0 is not a cell of obstacle i")
    if wall_bad:
        raise ParameterError("boundary: a cell labelled -1 is not a wall-attached cell (obstacles == -1)")
    if iy >= 0:
        raise ParameterError(f"boundary: obstacle cell (iy, ix) = ({iy}, {ix}) borders free space but is not on "
                             f"the boundary of obstacle {obs[iy, ix]}")
    return bnd


# --------------------------------------------------------------------------- sites


def wall_edge_labels(obstacles: np.ndarray) -> np.ndarray:
    """The grid edge that each wall-attached cell belongs to.

    A wall-attached cell (label -1) takes the nearest grid edge *among those its 4-connected
    component of -1 cells touches*, the distance being counted in cells from the cell to the edge
    row or column; ties go to the first edge in the order south, east, north, west. This is the
    rule behind the wall sites of :func:`~swarmtopo.gvd.wave_propagation` (labels ``N_O + k``) and of the ground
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
    comp, n = ndimage.label(wall, structure=CROSS)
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


def site_labels(obs: np.ndarray, n_o: int) -> np.ndarray:
    """(ny+2, nx+2) int32 site label of every occupied cell and frame cell, 0 on free cells."""
    ny, nx = obs.shape
    south, east, north, west = n_o + 1, n_o + 2, n_o + 3, n_o + 4
    site = np.zeros((ny + 2, nx + 2), dtype=np.int32)
    site[:, 0] = west
    site[:, -1] = east
    site[0, :] = south
    site[-1, :] = north
    # obstacle labels, and wall_edge_labels' edge k (1 south .. 4 west) as site N_O + k, in one pass
    _sk.fill_sites(np.ascontiguousarray(obs, dtype=np.int32), int(n_o), site)
    return site


def node_kinds(obs: np.ndarray, bnd: np.ndarray | None) -> np.ndarray:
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


def site_names(n_o: int, n_unknown: int = 0) -> tuple[str, ...]:
    """``site_names[k - 1]`` names label ``k``: the obstacles, the unknown regions, then :data:`WALL_NAMES`."""
    return (tuple(f"obstacle {i}" for i in range(1, n_o + 1))
            + tuple(f"unknown {j}" for j in range(1, n_unknown + 1)) + WALL_NAMES)


def validate_unknown(unknown: object, grid: Grid) -> np.ndarray:
    """`unknown` as a (ny, nx) bool array, or ParameterError."""
    arr = np.asarray(unknown)
    if arr.shape != tuple(grid.shape):
        raise ParameterError(f"unknown: expected a (ny, nx) = {tuple(grid.shape)} bool array, got shape {arr.shape}")
    if arr.dtype != np.bool_:
        if not (np.issubdtype(arr.dtype, np.integer) and np.isin(arr, (0, 1)).all()):
            raise ParameterError(f"unknown: expected a bool array, got dtype {arr.dtype}")
        arr = arr.astype(bool)
    return np.ascontiguousarray(arr)


def blocked_sites(obstacles: np.ndarray, unknown: np.ndarray) -> tuple[np.ndarray, int, int]:
    """One label array for the obstacles and the unknown cells, both blocked.

    The 4-components of ``(obstacles != 0) | unknown`` that touch the grid boundary are -1 (walls);
    the interior ones holding obstacles are ``1..K``, in the order of their lowest obstacle label
    (so obstacle ``i`` keeps label ``i`` when no unknown cell joins it to the walls or to another
    obstacle, and then ``K = N_O``); the interior ones of unknown cells only are ``K + 1..K + U``,
    by lowest flat index.

    Parameters
    ----------
    obstacles : (ny, nx) ndarray of int32
        Segmentation labels (0 free, ``1..N_O``, -1).
    unknown : (ny, nx) ndarray of bool

    Returns
    -------
    labels : (ny, nx) ndarray of int32
    n_obstacles : int
        ``K``.
    n_unknown : int
        ``U``, the number of interior unknown-only components.

    Examples
    --------
    >>> obs = np.zeros((7, 9), np.int32); obs[2:4, 2:4] = 1
    >>> unk = np.zeros((7, 9), bool); unk[3:5, 6:8] = True; unk[0, 0] = True
    >>> labels, k, u = blocked_sites(obs, unk)
    >>> k, u, int(labels[2, 2]), int(labels[4, 7]), int(labels[0, 0])
    (1, 1, 1, 2, -1)
    """
    obs = np.asarray(obstacles)
    comp, n = interior_components((obs != 0) | np.asarray(unknown, dtype=bool))
    big = np.iinfo(np.int64).max
    lowest = np.full(n + 1, big, dtype=np.int64)
    held = (comp > 0) & (obs > 0)
    np.minimum.at(lowest, comp[held], obs[held].astype(np.int64))
    with_obs = np.flatnonzero(lowest[1:] < big) + 1
    unknown_only = np.flatnonzero(lowest[1:] == big) + 1
    lut = np.zeros(n + 1, dtype=np.int32)
    lut[with_obs[np.argsort(lowest[with_obs], kind="stable")]] = np.arange(1, with_obs.size + 1, dtype=np.int32)
    lut[unknown_only] = np.arange(with_obs.size + 1, n + 1, dtype=np.int32)
    out = np.where(comp == -1, -1, lut[np.maximum(comp, 0)]).astype(np.int32)
    return out, int(with_obs.size), int(unknown_only.size)
