"""Test-side corridor axis: free cells whose nearest obstacle point and a neighbour's are seen at >= 120 degrees.

Independent of ``swarmtopo.gvd._corridors``: scipy's exact Euclidean feature transform on the
padded map (the frame outside the grid counts as obstacle) and a plain angle test over the eight
neighbours.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

#: The eight neighbour offsets.
RING = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def corridor_axis_padded(obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(axis, clearance, fy, fx, pad)`` on the map padded by one blocked cell on every side.

    `axis` marks the corridor-axis cells, `clearance` is the distance to the nearest blocked
    cell (cells), ``(fy, fx)`` that cell's indices and `pad` the padded blocked mask.
    """
    pad = np.pad(obstacles != 0, 1, constant_values=True)
    d, (fy, fx) = ndimage.distance_transform_edt(~pad, return_indices=True)
    yy, xx = np.mgrid[0:pad.shape[0], 0:pad.shape[1]]
    uy, ux = fy - yy, fx - xx
    axis = np.zeros(pad.shape, dtype=bool)
    for dy, dx in RING:
        vy = np.roll(fy, (-dy, -dx), (0, 1)) - yy
        vx = np.roll(fx, (-dy, -dx), (0, 1)) - xx
        with np.errstate(invalid="ignore", divide="ignore"):
            c = (uy * vy + ux * vx) / (np.hypot(uy, ux) * np.hypot(vy, vx))
        axis |= ~pad & (c <= -0.5 + 1e-12)
    return axis, d, fy, fx, pad


def corridor_axis(obstacles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(axis, clearance)`` on the map's own grid (see :func:`corridor_axis_padded`)."""
    axis, d, _, _, _ = corridor_axis_padded(obstacles)
    return axis[1:-1, 1:-1], d[1:-1, 1:-1]
