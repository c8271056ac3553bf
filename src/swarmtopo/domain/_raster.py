"""Rasterisation of a domain onto the shared grid: the one function every stage uses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy import ndimage
from shapely.geometry.base import BaseGeometry

from .._digital import CROSS
from ..errors import DomainError
from ..grid import Grid
from ._model import Domain

__all__ = ["OccupancyGrid", "rasterize", "domain_grid", "MAX_CELLS"]

MAX_CELLS = 25_000_000
"""Largest grid accepted (5000 x 5000 cells, about 200 MB per float64 map)."""


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An exact occupancy grid.

    Attributes
    ----------
    occupied : (ny, nx) ndarray of bool
        True where the cell centre lies in an obstacle or outside the domain box. Row 0 is the
        lowest y.
    grid : Grid
        Resolution, origin and shape.
    name : str
        Name of the domain it was rasterised from.
    """

    occupied: np.ndarray
    grid: Grid
    name: str = ""

    @property
    def free(self) -> np.ndarray:
        return ~self.occupied


def domain_grid(domain: Domain, resolution: float | None = None) -> Grid:
    """The grid of `domain` at `resolution` (default :attr:`Domain.default_resolution`).

    It has ``ceil(width/h) x ceil(height/h)`` cells (1e-9 tolerance) and its lower-left corner
    is the domain's lower-left corner.
    """
    h = domain.default_resolution if resolution is None else float(resolution)
    if not (h > 0 and np.isfinite(h)):
        raise DomainError(f"resolution: expected a positive number of metres, got {resolution!r}")
    x0, y0 = domain.origin
    grid = Grid.covering(x0, y0, domain.width, domain.height, h)
    if grid.ny * grid.nx > MAX_CELLS:
        raise DomainError(f"resolution: {h:g} m gives a {grid.ny} x {grid.nx} grid of {domain.name!r}; "
                          f"expected at most {MAX_CELLS:.0e} cells (choose a coarser resolution)")
    return grid


def rasterize(domain: Domain, resolution: float | None = None) -> OccupancyGrid:
    """Rasterise `domain`: a cell is an obstacle when its centre lies in an obstacle.

    On a shapes domain each obstacle then keeps its topology under the grid's convention
    (obstacles 4-connected, :mod:`swarmtopo._digital`): an obstacle whose centre-sampled cells
    fall into several 4-connected pieces (a sharp tip whose cells touch the rest only at a
    corner, a sliver thinner than a cell) takes every cell its geometry touches instead, so that
    the raster holds one obstacle for it, not several. An obstacle that covers no cell centre
    stays below the resolution. A map_server domain keeps its own pixels.

    Parameters
    ----------
    domain : Domain
    resolution : float, optional
        Cell side in metres. Defaults to the domain's default (its own pixels for a map_server
        map, cropped to the bounding box of its free pixels).

    Returns
    -------
    OccupancyGrid
        Cells whose centre is outside the domain box (the last row or column when the size is
        not a multiple of `resolution`) count as occupied.
    """
    grid = domain_grid(domain, resolution)
    if domain.raster is not None:
        occupied = ~_raster_free(domain, grid)
    else:
        xc, yc = grid.centers()
        occupied = ~domain.is_free(xc, yc)
    for obstacle in domain.obstacles:
        _keep_connected(occupied, obstacle.geometry, grid)
    if occupied.all():
        raise DomainError(f"{domain.source or domain.name}: no free cell at resolution {grid.resolution} m")
    return OccupancyGrid(occupied, grid, domain.name)


def _raster_free(domain: Domain, grid: Grid) -> np.ndarray:
    """:meth:`Domain.is_free` of a map_server domain at `grid`'s cell centres, (ny, nx) bool.

    The test is separable (the domain box and the pixel lookup are each a test of x times a test
    of y), so it runs on the nx + ny centre coordinates and one gather, not on ny x nx points.
    """
    raster = domain.raster
    assert raster is not None
    xc, yc = grid.x_centers, grid.y_centers
    xmin, ymin, xmax, ymax = domain.bounds
    pixels = Grid(raster.resolution, raster.origin, raster.free.shape)
    iy, ix = pixels.index_of(xc, yc)  # separable: iy from y alone, ix from x alone
    ok_x = (xc >= xmin) & (xc <= xmax) & (ix >= 0) & (ix < pixels.nx)
    ok_y = (yc >= ymin) & (yc <= ymax) & (iy >= 0) & (iy < pixels.ny)
    free = raster.free[np.ix_(np.clip(iy, 0, pixels.ny - 1), np.clip(ix, 0, pixels.nx - 1))]
    out: np.ndarray = free & ok_y[:, None] & ok_x[None, :]
    return out


def _keep_connected(occupied: np.ndarray, geometry: BaseGeometry, grid: Grid) -> None:
    """Add, in place, the cells `geometry` touches when its centre-sampled cells make several 4-components."""
    h, (x0, y0) = grid.resolution, grid.origin
    gx0, gy0, gx1, gy1 = geometry.bounds
    ix = np.arange(max(int(np.floor((gx0 - x0) / h)), 0), min(int(np.ceil((gx1 - x0) / h)), grid.nx))
    iy = np.arange(max(int(np.floor((gy0 - y0) / h)), 0), min(int(np.ceil((gy1 - y0) / h)), grid.ny))
    if ix.size == 0 or iy.size == 0:
        return
    xs, ys = np.meshgrid(x0 + h * ix, y0 + h * iy)
    centred = shapely.intersects_xy(geometry, xs + h / 2, ys + h / 2)
    if ndimage.label(centred, structure=CROSS)[1] <= 1:
        return
    shapely.prepare(geometry)
    touched = shapely.intersects(geometry, shapely.box(xs, ys, xs + h, ys + h))
    occupied[iy[0]:iy[-1] + 1, ix[0]:ix[-1] + 1] |= touched
