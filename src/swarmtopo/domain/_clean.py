"""Cleaning of an occupancy grid: specks (tiny obstacles) and tiny free islands.

A SLAM or simulator map holds many occupied components of one to a few pixels (a single range
return, a reflection) and tiny free pockets enclosed by occupied pixels. As obstacles, each speck
adds a loop to the roadmap; as free regions, each pocket adds a roadmap component no robot can
reach. :func:`clean_occupancy` removes both up to one area, in that order: occupied
4-components of area at most `min_area` become free, then free 8-components of area at most
`min_area` become occupied (never the largest free component, so the map keeps free space). The default area is
:func:`swarmtopo.gvd.GvdParams`' ``min_obstacle_area`` (see
:func:`swarmtopo.gvd._params.default_min_obstacle_area`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .._digital import CROSS, SQUARE
from .._validate import check_number
from ._raster import OccupancyGrid

__all__ = ["CleanedOccupancy", "clean_occupancy"]


@dataclass(frozen=True, eq=False)
class CleanedOccupancy:
    """The result of :func:`clean_occupancy`.

    Attributes
    ----------
    occupancy : OccupancyGrid
        The cleaned grid (same grid and name).
    min_area_m2 : float
        The area used.
    specks_removed : int
        Occupied components of at most that area, set free.
    free_islands_filled : int
        Free components of at most that area (other than the largest), set occupied.
    """

    occupancy: OccupancyGrid
    min_area_m2: float
    specks_removed: int
    free_islands_filled: int

    def summary(self) -> dict[str, float | int]:
        """The ``summary.json`` record: ``min_obstacle_area_m2``, ``specks_removed``, ``free_islands_filled``."""
        return {"min_obstacle_area_m2": self.min_area_m2, "specks_removed": self.specks_removed,
                "free_islands_filled": self.free_islands_filled}


def _small(mask: np.ndarray, structure: np.ndarray, max_cells: float, *, keep_largest: bool) -> tuple[np.ndarray, int]:
    """Cells of the components of `mask` with at most `max_cells` cells, and their number
    (never the largest component when `keep_largest`)."""
    comp, n = ndimage.label(mask, structure=structure)
    if n == 0:
        return np.zeros(mask.shape, dtype=bool), 0
    sizes = np.bincount(comp.ravel(), minlength=n + 1)
    small = sizes <= max_cells
    small[0] = False
    if keep_largest:
        small[int(np.argmax(sizes[1:])) + 1] = False
    return small[comp], int(small.sum())


def clean_occupancy(occupancy: OccupancyGrid, min_area: float) -> CleanedOccupancy:
    """Remove specks and tiny free islands of at most `min_area` square metres.

    Parameters
    ----------
    occupancy : OccupancyGrid
    min_area : float
        m^2; a component of ``k`` cells of side ``h`` is removed when ``k h^2 <= min_area``
        (1e-9 relative tolerance). 0 removes nothing.

    Returns
    -------
    CleanedOccupancy

    Raises
    ------
    ParameterError
        A negative or non-finite `min_area`.

    Examples
    --------
    >>> from swarmtopo.grid import Grid
    >>> occ = np.zeros((8, 8), bool); occ[2, 2] = True; occ[4:7, 4:7] = True; occ[5, 5] = False
    >>> out = clean_occupancy(OccupancyGrid(occ, Grid(0.1, (0.0, 0.0), (8, 8))), 0.04)
    >>> out.specks_removed, out.free_islands_filled, int(out.occupancy.occupied.sum())
    (1, 1, 9)
    """
    area = check_number(min_area, "min_obstacle_area", low=0.0)
    occ = np.asarray(occupancy.occupied, dtype=bool)
    max_cells = area / occupancy.grid.resolution ** 2 * (1 + 1e-9)
    specks, n_specks = _small(occ, CROSS, max_cells, keep_largest=False)
    cleaned = occ & ~specks
    islands, n_islands = _small(~cleaned, SQUARE, max_cells, keep_largest=True)
    cleaned |= islands
    if n_specks == 0 and n_islands == 0:
        return CleanedOccupancy(occupancy, area, 0, 0)
    return CleanedOccupancy(OccupancyGrid(cleaned, occupancy.grid, occupancy.name), area, n_specks, n_islands)
