"""The domain model: a bounded rectangle with obstacles, or a map_server raster."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from ..grid import Grid

__all__ = ["Rectangle", "Circle", "Polygon", "Obstacle", "RasterMap", "Domain", "nice_resolution"]


def segments_hit_boxes(a: np.ndarray, b: np.ndarray, xmin: np.ndarray | float, ymin: np.ndarray | float,
                       xmax: np.ndarray | float, ymax: np.ndarray | float) -> np.ndarray:
    """Whether segments ``a[i] -> b[i]`` meet closed axis-aligned boxes (Liang-Barsky clipping).

    Parameters
    ----------
    a, b : (N, 2) ndarray of float64
        Segment ends, metres.
    xmin, ymin, xmax, ymax : float or (N,) ndarray of float64
        The box of each segment (broadcast).

    Returns
    -------
    (N,) ndarray of bool
        True where the closed segment and the closed box share a point.
    """
    t0 = np.zeros(len(a))
    t1 = np.ones(len(a))
    hit = np.ones(len(a), dtype=bool)
    for axis, lo, hi in ((0, xmin, xmax), (1, ymin, ymax)):
        p0 = a[:, axis]
        d = b[:, axis] - p0
        flat = d == 0
        hit &= ~flat | ((p0 >= lo) & (p0 <= hi))
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = (lo - p0) / d
            tb = (hi - p0) / d
        t_near = np.where(flat, -np.inf, np.minimum(ta, tb))
        t_far = np.where(flat, np.inf, np.maximum(ta, tb))
        t0 = np.maximum(t0, t_near)
        t1 = np.minimum(t1, t_far)
    return hit & (t0 <= t1)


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

    def hits(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact test of segments ``a[i] -> b[i]`` ((N, 2) each) against the closed rectangle."""
        return segments_hit_boxes(a, b, self.xmin, self.ymin, self.xmax, self.ymax)

    @property
    def geometry(self) -> BaseGeometry:
        return shapely.box(self.xmin, self.ymin, self.xmax, self.ymax)

    def to_dict(self) -> dict[str, Any]:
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
        inside: np.ndarray = (x - self.cx) ** 2 + (y - self.cy) ** 2 <= self.radius**2
        return inside

    def hits(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact test of segments ``a[i] -> b[i]`` against the closed disc (distance to centre)."""
        d = b - a
        c = np.array([self.cx, self.cy])
        length2 = np.einsum("ij,ij->i", d, d)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.clip(np.einsum("ij,ij->i", c - a, d) / length2, 0.0, 1.0)
        t = np.where(length2 > 0, t, 0.0)
        nearest = a + t[:, None] * d
        hit: np.ndarray = np.einsum("ij,ij->i", nearest - c, nearest - c) <= self.radius**2
        return hit

    @property
    def geometry(self) -> BaseGeometry:
        """A 256-gon approximation, for plotting and geometric validation only."""
        return Point(self.cx, self.cy).buffer(self.radius, quad_segs=64)

    def to_dict(self) -> dict[str, Any]:
        return {"circle": {"center": [self.cx, self.cy], "radius": self.radius}}


@dataclass(frozen=True)
class Polygon:
    """Closed simple polygon given by its vertices (metres)."""

    vertices: tuple[tuple[float, float], ...]
    kind: str = field(default="polygon", init=False)

    @cached_property
    def geometry(self) -> BaseGeometry:
        """The shapely polygon (prepared for repeated queries), built once."""
        geom = ShapelyPolygon(self.vertices)
        shapely.prepare(geom)
        return geom

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        inside: np.ndarray = shapely.intersects_xy(self.geometry, x, y)
        return inside

    def hits(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact test of segments ``a[i] -> b[i]`` against the closed polygon (shapely)."""
        geom = self.geometry
        xmin, ymin, xmax, ymax = geom.bounds
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        near = (hi[:, 0] >= xmin) & (lo[:, 0] <= xmax) & (hi[:, 1] >= ymin) & (lo[:, 1] <= ymax)
        out = np.zeros(len(a), dtype=bool)
        if near.any():
            out[near] = shapely.intersects(geom, shapely.linestrings(np.stack([a[near], b[near]], axis=1)))
        return out

    def to_dict(self) -> dict[str, Any]:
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

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact test: segments ``a[i] -> b[i]`` touch no closed non-free pixel.

        Pixels outside the image count as not free. Every pixel that meets each segment's
        bounding box (:meth:`Grid.cell_span`: an edge within the grid's 1e-9 tolerance counts
        for the pixels on both sides) is clipped against the segment, so a segment through the
        shared corner of two diagonal occupied pixels (a one-pixel pinch) is blocked.
        """
        h = self.resolution
        ox, oy = self.origin
        lo, hi = Grid(h, self.origin, self.free.shape).cell_span(np.minimum(a, b), np.maximum(a, b))
        span = hi - lo
        ok = np.ones(len(a), dtype=bool)
        hgt, wid = self.free.shape
        for dy in range(int(span[:, 1].max(initial=0)) + 1):
            for dx in range(int(span[:, 0].max(initial=0)) + 1):
                ix = lo[:, 0] + dx
                iy = lo[:, 1] + dy
                valid = (dx <= span[:, 0]) & (dy <= span[:, 1])
                inside = (ix >= 0) & (ix < wid) & (iy >= 0) & (iy < hgt)
                blocked = np.ones(len(a), dtype=bool)
                blocked[inside] = ~self.free[iy[inside], ix[inside]]
                test = valid & blocked & ok
                if test.any():
                    x0 = ox + ix[test] * h
                    y0 = oy + iy[test] * h
                    ok[np.flatnonzero(test)[segments_hit_boxes(a[test], b[test], x0, y0, x0 + h, y0 + h)]] = False
        return ok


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
            on_pixels: np.ndarray = free & self.raster.free_at(x, y)
            return on_pixels
        for obstacle in self.obstacles:
            free &= ~obstacle.contains(x, y)
        return free

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Exact test of straight segments ``a[i] -> b[i]`` ((N, 2) float64, metres).

        True where the whole closed segment lies in free space: its ends in the domain box (the
        box is convex) and no point on any closed obstacle (or non-free pixel).
        """
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        ok: np.ndarray = self.in_box(a[:, 0], a[:, 1]) & self.in_box(b[:, 0], b[:, 1])
        if self.raster is not None:
            ok[ok] = self.raster.segments_free(a[ok], b[ok])
            return ok
        for obstacle in self.obstacles:
            if ok.any():
                ok[ok] = ~obstacle.hits(a[ok], b[ok])
        return ok

    def obstacle_geometry(self) -> BaseGeometry:
        """Union of the obstacles as a shapely geometry (for plotting and distances)."""
        if self.raster is not None:
            return _raster_geometry(self.raster, self.bounds)
        if not self.obstacles:
            return shapely.GeometryCollection()
        return shapely.union_all([o.geometry for o in self.obstacles])

    def to_dict(self) -> dict[str, Any]:
        """JSON/YAML description stored in log metadata."""
        out: dict[str, Any] = {"name": self.name, "source": self.source, "width": self.width, "height": self.height,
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
