"""Test-side helpers shared by the AGVD tests (independent of swarmtopo.segmentation)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

CROSS = ndimage.generate_binary_structure(2, 1)
SQUARE = ndimage.generate_binary_structure(2, 2)


def segment(occupied: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Test-side segmentation: 4-components; those touching the border are -1, others 1..N_O."""
    occ = np.asarray(occupied, dtype=bool)
    comp, n = ndimage.label(occ, structure=CROSS)
    on_edge = set(np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]]).tolist()) - {0}
    relabel = np.zeros(n + 1, dtype=np.int32)
    k = 0
    for c in range(1, n + 1):
        if c in on_edge:
            relabel[c] = -1
        else:
            k += 1
            relabel[c] = k
    obstacles = relabel[comp]
    inner = ndimage.binary_erosion(occ, structure=CROSS, border_value=0)
    boundary = np.where(occ & ~inner, obstacles, 0).astype(np.int32)
    return obstacles, boundary


def disc(shape, cy, cx, r):
    """Cells whose centre lies in the disc of radius `r` (cells) around (cy, cx)."""
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (y + 0.5 - cy) ** 2 + (x + 0.5 - cx) ** 2 <= r * r


def rect(shape, y0, y1, x0, x1):
    """The cells ``[y0:y1, x0:x1]``."""
    m = np.zeros(shape, dtype=bool)
    m[y0:y1, x0:x1] = True
    return m
