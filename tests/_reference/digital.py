"""An independent first Betti number of a cell set, by an Euler-characteristic count.

Moved out of :mod:`swarmtopo.topomap` (it was ``betti_1``); the tests check
:func:`swarmtopo._digital.betti_numbers` (hole labelling) and the roadmap's cycle rank against it.
Nothing here imports swarmtopo.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

__all__ = ["betti_1", "reduced_edges", "reduced_neighbours"]

# the 8 neighbours (dy, dx), counter-clockwise from east
_RING = ((0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1))


def _adjacency_masks(m: np.ndarray) -> list[tuple[np.ndarray, tuple[int, int]]]:
    """Per direction of the ring, the (ny, nx) mask of cells whose neighbour that way is a reduced
    neighbour: 4-neighbours, and diagonal neighbours sharing no 4-neighbour in the set."""
    ny, nx = m.shape
    p = np.pad(m, 1)

    def sh(dy: int, dx: int) -> np.ndarray:
        return p[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx]

    out = []
    for dy, dx in _RING:
        adj = m & sh(dy, dx)
        if dy and dx:
            adj = adj & ~sh(dy, 0) & ~sh(0, dx)
        out.append((adj, (dy, dx)))
    return out


def reduced_edges(mask: np.ndarray) -> int:
    """Edges of the reduced adjacency graph (each edge counted once)."""
    return sum(int(adj.sum()) for adj, _ in _adjacency_masks(np.asarray(mask, dtype=bool))) // 2


def reduced_neighbours(mask: np.ndarray) -> list[list[int]]:
    """The reduced neighbours of each cell (cells numbered in row-major order), by whole-grid
    masks: direction by direction around the ring, cells in row-major order within a direction."""
    m = np.asarray(mask, dtype=bool)
    idx = np.full(m.shape, -1, dtype=np.int64)
    idx[m] = np.arange(int(m.sum()))
    nbrs: list[list[int]] = [[] for _ in range(int(m.sum()))]
    for adj, (dy, dx) in _adjacency_masks(m):
        ys, xs = np.nonzero(adj)
        for a, b in zip(idx[ys, xs].tolist(), idx[ys + dy, xs + dx].tolist()):
            nbrs[a].append(b)
    return nbrs


def betti_1(mask: np.ndarray) -> int:
    """First Betti number of a cell set (8-connected cells, 4-connected background).

    The cycle rank ``E - V + C`` of the reduced adjacency graph minus the number of full 2x2
    blocks (each block's four cells span one 4-cycle that bounds no hole).

    Parameters
    ----------
    mask : (ny, nx) array_like of bool

    Returns
    -------
    int
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise ValueError(f"mask: expected a 2-D array, got {m.ndim}-D")
    v = int(m.sum())
    e = reduced_edges(m)
    _, c = ndimage.label(m, structure=np.ones((3, 3), bool))
    q = int((m[:-1, :-1] & m[1:, :-1] & m[:-1, 1:] & m[1:, 1:]).sum()) if min(m.shape) > 1 else 0
    return e - v + int(c) - q
