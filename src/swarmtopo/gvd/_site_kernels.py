"""Compiled (numba) one-pass scans behind the input checks of :mod:`swarmtopo.gvd._sites` (private).

Each scan visits every cell once, row-major, and reports what the checks need: counts of the
labels and the first offending cell of each rule in row-major order, so that the checks raise
exactly the messages (and name exactly the cells) of the whole-array numpy tests they replace.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["boundary_scan", "fill_sites", "first_unreached_wall", "obstacle_scan"]


@njit(cache=True)
def obstacle_scan(obs: np.ndarray, n_o: int) -> tuple[np.ndarray, int, int, int, int]:
    """Label counts and the first differently labelled 4-adjacent occupied pair along x and along y.

    `obs` is a C-contiguous (ny, nx) int32 label array (0 free, ``1..n_o``, -1). Returns
    ``(counts, xy, xx, yy, yx)``: ``counts[i]`` the number of cells labelled ``i >= 1``
    (``counts[0] = 0``), ``(xy, xx)`` the first ``(iy, ix)`` with ``obs[iy, ix]`` and
    ``obs[iy, ix + 1]`` occupied and different, ``(yy, yx)`` the first with ``obs[iy, ix]`` and
    ``obs[iy + 1, ix]`` so (``-1, -1`` when there is none).
    """
    ny, nx = obs.shape
    counts = np.zeros(n_o + 1, dtype=np.int64)
    xy = xx = yy = yx = -1
    for y in range(ny):
        for x in range(nx):
            v = obs[y, x]
            if v > 0:
                counts[v] += 1
            if v == 0:
                continue
            if xy < 0 and x + 1 < nx:
                w = obs[y, x + 1]
                if w != 0 and w != v:
                    xy, xx = y, x
            if yy < 0 and y + 1 < ny:
                w = obs[y + 1, x]
                if w != 0 and w != v:
                    yy, yx = y, x
    return counts, xy, xx, yy, yx


@njit(cache=True)
def boundary_scan(bnd: np.ndarray, obs: np.ndarray) -> tuple[bool, bool, bool, int, int]:
    """The four rules of a boundary array against its obstacles, in one pass.

    Returns ``(free_bad, pos_bad, wall_bad, iy, ix)``: some free cell has ``bnd != 0``; some cell
    with ``bnd > 0`` has ``bnd != obs``; some cell with ``bnd == -1`` has ``obs != -1``; and the
    first ``(iy, ix)`` of an interior obstacle cell (``obs > 0``) with a free 4-neighbour inside
    the grid whose ``bnd != obs`` (``-1, -1`` when there is none).
    """
    ny, nx = obs.shape
    free_bad = pos_bad = wall_bad = False
    fy = fx = -1
    for y in range(ny):
        for x in range(nx):
            o = obs[y, x]
            b = bnd[y, x]
            if o == 0:
                free_bad = free_bad or b != 0
                continue
            if b > 0 and b != o:
                pos_bad = True
            if b == -1 and o != -1:
                wall_bad = True
            borders_free = ((y > 0 and obs[y - 1, x] == 0) or (y + 1 < ny and obs[y + 1, x] == 0)
                            or (x > 0 and obs[y, x - 1] == 0) or (x + 1 < nx and obs[y, x + 1] == 0))
            if o > 0 and fy < 0 and b != o and borders_free:
                fy, fx = y, x
    return free_bad, pos_bad, wall_bad, fy, fx


@njit(cache=True)
def _flood_walls(obs: np.ndarray, comp: np.ndarray, touch: np.ndarray) -> int:
    """Number the 4-connected components of -1 cells that hold a border cell, by a flood fill
    from the border cells in row-major order: ``comp`` (0 elsewhere) and ``touch[k, e]``, whether
    component ``k`` touches edge ``e`` (0 south, 1 east, 2 north, 3 west). Returns their number."""
    ny, nx = obs.shape
    stack = np.empty(max(ny * nx, 1), dtype=np.int64)
    n = 0
    for y in range(ny):
        for x in range(nx):
            if obs[y, x] != -1 or comp[y, x] != 0 or not (y == 0 or x == 0 or y == ny - 1 or x == nx - 1):
                continue
            n += 1
            comp[y, x] = n
            top = 0
            stack[top] = y * nx + x
            top += 1
            while top:
                top -= 1
                cy, cx = divmod(stack[top], nx)
                if cy == 0:
                    touch[n, 0] = True
                if cx == nx - 1:
                    touch[n, 1] = True
                if cy == ny - 1:
                    touch[n, 2] = True
                if cx == 0:
                    touch[n, 3] = True
                for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    yy, xx = cy + dy, cx + dx
                    if 0 <= yy < ny and 0 <= xx < nx and obs[yy, xx] == -1 and comp[yy, xx] == 0:
                        comp[yy, xx] = n
                        stack[top] = yy * nx + xx
                        top += 1
    return n


@njit(cache=True)
def first_unreached_wall(obs: np.ndarray) -> tuple[int, int]:
    """The first -1 cell (row-major) whose 4-connected component of -1 cells does not touch the
    grid border, as ``(iy, ix)``; ``(-1, -1)`` when every one does. (It is the first cell of the
    first such component in ``ndimage.label``'s numbering.)"""
    ny, nx = obs.shape
    comp = np.zeros((ny, nx), dtype=np.int32)
    _flood_walls(obs, comp, np.zeros((2 * (ny + nx) + 1, 4), dtype=np.bool_))
    for y in range(ny):
        for x in range(nx):
            if obs[y, x] == -1 and comp[y, x] == 0:
                return y, x
    return -1, -1


@njit(cache=True)
def fill_sites(obs: np.ndarray, n_o: int, site: np.ndarray) -> None:
    """The inner cells of the padded site array: ``site[1 + y, 1 + x]`` from ``obs[y, x]``.

    `obs` is a C-contiguous (ny, nx) int32 label array (0 free, ``1..n_o``, -1 wall cells);
    `site` the (ny + 2, nx + 2) int32 array whose frame is already set. A free cell gets 0, an
    obstacle cell its label, and a wall cell ``n_o + k`` with ``k`` the grid edge of
    :func:`~swarmtopo.gvd._sites.wall_edge_labels` (1 south, 2 east, 3 north, 4 west: the
    nearest of the edges its 4-connected component of -1 cells touches, ties in that order; 1
    for a component touching none). The components are found by a flood fill from the wall
    cells on the grid's border, so only wall cells are visited twice.
    """
    ny, nx = obs.shape
    comp = np.zeros((ny, nx), dtype=np.int32)
    touch = np.zeros((2 * (ny + nx) + 1, 4), dtype=np.bool_)  # each component holds a border cell
    for y in range(ny):
        for x in range(nx):
            v = obs[y, x]
            site[1 + y, 1 + x] = v if v > 0 else 0
    _flood_walls(obs, comp, touch)
    for y in range(ny):
        for x in range(nx):
            if obs[y, x] != -1:
                continue
            k = comp[y, x]
            best, edge = 1 << 40, 1
            if k > 0:
                d = (y, nx - 1 - x, ny - 1 - y, x)
                for e in range(4):
                    if touch[k, e] and d[e] < best:
                        best, edge = d[e], e + 1
            site[1 + y, 1 + x] = n_o + edge
