"""Compiled (numba) one-pass scans behind the input checks of :mod:`swarmtopo.gvd._sites` (private).

Each scan visits every cell once, row-major, and reports what the checks need: counts of the
labels and the first offending cell of each rule in row-major order, so that the checks raise
exactly the messages (and name exactly the cells) of the whole-array numpy tests they replace.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["boundary_scan", "obstacle_scan"]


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
