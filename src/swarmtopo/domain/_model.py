"""The domain model: a bounded rectangle with obstacles, or a map_server raster."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from ..grid import Grid

__all__ = ["Rectangle", "Circle", "Polygon", "Obstacle", "RasterMap", "Domain", "nice_resolution"]


@dataclass(frozen=True)
class Rectangle:
    """Axis-aligned closed rectangle ``[xmin, xmax] x [ymin, ymax]`` in metres."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    kind: str = field(default="rectangle", init=False)

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Exact closed membership test of points, (...) float64 -> (...) bool."""
        return (x >= self.xmin) & (x <= self.xmax) & (y >= self.ymin) & (y <= self.ymax)

    @property
    def geometry(self) -> BaseGeometry:
        return shapely.box(self.xmin, self.ymin, self.xmax, self.ymax)

    def to_dict(self) -> dict:
        return {"rectangle": [self.xmin, self.ymin, self.xmax, self.ymax]}


@dataclass(frozen=True)
class Circle:
    """Closed disc of `radius` metres around `center`."""

    cx: float
    cy: float
    radius: float
    kind: str = field(default="circle", init=False)

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Exact closed membership test of points (not a polygonal approximation)."""
        return (x - self.cx) ** 2 + (y - self.cy) ** 2 <= self.radius**2

    @property
    def geometry(self) -> BaseGeometry:
        """A 256-gon approximation, for plotting and geometric validation only."""
        return Point(self.cx, self.cy).buffer(self.radius, quad_segs=64)

    def to_dict(self) -> dict:
        return {"circle": {"center": [self.cx, self.cy], "radius": self.radius}}


@dataclass(frozen=True)
class Polygon:
    """Closed simple polygon given by its vertices (metres)."""

    vertices: tuple[tuple[float, float], ...]
    kind: str = field(default="polygon", init=False)

    @property
    def geometry(self) -> BaseGeometry:
        return ShapelyPolygon(self.vertices)

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        geom = self.geometry
        shapely.prepare(geom)
        return shapely.intersects_xy(geom, x, y)

    def to_dict(self) -> dict:
        return {"polygon": [list(v) for v in self.vertices]}


Obstacle = Rectangle | Circle | Polygon


@dataclass(frozen=True, eq=False)
class RasterMap:
    """A map_server occupancy image, flipped so that row 0 is the lowest y.

    Attributes
    ----------
    free : (H, W) ndarray of bool
        True on free pixels (map_server: occupancy probability strictly below ``free_thresh``);
        occupied and unknown pixels are False.
    resolution : float
        Pixel side, metres.
    origin : tuple of float
        Map coordinates of the lower-left corner of pixel ``[0, 0]``, metres.
    """

    free: np.ndarray
    resolution: float
    origin: tuple[float, float]

    def free_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        pixels = Grid(self.resolution, self.origin, self.free.shape)
        iy, ix = pixels.index_of(x, y)
        inside = pixels.contains_index(iy, ix)
        out = np.zeros(np.shape(x), dtype=bool)
        out[inside] = self.free[iy[inside], ix[inside]]
        return out


def nice_resolution(length: float, *, target_cells: int = 200) -> float:
    """The largest 1-2-5 step ``h <= length / target_cells`` (0.01 m for a 2 m side)."""
    raw = length / target_cells * (1 + 1e-9)
    exponent = math.floor(math.log10(raw))
    for mantissa in (5.0, 2.0, 1.0):
        h = mantissa * 10.0**exponent
        if h <= raw:
            return float(f"{h:.12g}")
    return float(f"{10.0**exponent:.12g}")


@dataclass(frozen=True, eq=False)
class Domain:
    """A bounded 2-D environment ``[x0, x0+width] x [y0, y0+height]`` with obstacles.

    Attributes
    ----------
    name : str
        Human-readable name (the preset name or the file's ``name``).
    width, height : float
        Extent of the domain box in metres.
    origin : tuple of float
        ``(x0, y0)``, lower-left corner of the domain box (0, 0 for shapes files).
    obstacles : tuple of Rectangle, Circle or Polygon
        Obstacles of a shapes domain (empty for a map_server domain).
    raster : RasterMap or None
        The occupancy image of a map_server domain.
    source : str
        The file path or ``preset:NAME`` the domain came from.
    """

    name: str
    width: float
    height: float
    origin: tuple[float, float] = (0.0, 0.0)
    obstacles: tuple[Obstacle, ...] = ()
    raster: RasterMap | None = None
    source: str = ""

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the domain box, metres."""
        x0, y0 = self.origin
        return (x0, y0, x0 + self.width, y0 + self.height)

    @property
    def native_resolution(self) -> float | None:
        """The pixel size of a map_server domain, else None."""
        return None if self.raster is None else self.raster.resolution

    @property
    def default_resolution(self) -> float:
        """A few hundred cells along the longer side (0.01 m on the 2 m domains).

        A map_server domain uses its own pixel size.
        """
        if self.raster is not None:
            return self.raster.resolution
        return nice_resolution(max(self.width, self.height))

    def in_box(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        xmin, ymin, xmax, ymax = self.bounds
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def is_free(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Exact free-space test, (...) float64 points in metres -> (...) bool.

        A point is free when it lies in the closed domain box and in no closed obstacle (for a
        map_server domain: in a free pixel).
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        free = self.in_box(x, y)
        if self.raster is not None:
            return free & self.raster.free_at(x, y)
        for obstacle in self.obstacles:
            free &= ~obstacle.contains(x, y)
        return free

    def obstacle_geometry(self) -> BaseGeometry:
        """Union of the obstacles as a shapely geometry (for plotting and distances)."""
        if self.raster is not None:
            return _raster_geometry(self.raster, self.bounds)
        if not self.obstacles:
            return shapely.GeometryCollection()
        return shapely.union_all([o.geometry for o in self.obstacles])

    def to_dict(self) -> dict:
        """JSON/YAML description stored in log metadata."""
        out: dict = {"name": self.name, "source": self.source, "width": self.width, "height": self.height,
                     "origin": list(self.origin)}
        if self.raster is None:
            out["obstacles"] = [o.to_dict() for o in self.obstacles]
        return out


def _raster_geometry(raster: RasterMap, bounds: tuple[float, float, float, float]) -> BaseGeometry:
    """Occupied pixels inside the domain box merged into polygons."""
    h = raster.resolution
    ox, oy = raster.origin
    iy, ix = np.nonzero(~raster.free)
    x0 = ox + ix * h
    y0 = oy + iy * h
    keep = (x0 + h > bounds[0]) & (x0 < bounds[2]) & (y0 + h > bounds[1]) & (y0 < bounds[3])
    boxes = shapely.box(x0[keep], y0[keep], x0[keep] + h, y0[keep] + h)
    if len(boxes) == 0:
        return shapely.GeometryCollection()
    return shapely.union_all(boxes).intersection(shapely.box(*bounds))
