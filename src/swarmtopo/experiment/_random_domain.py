"""Random domains for the regime sweep (:func:`random_domain`) and the free area of a domain.

A random domain is a box of random width and height holding a random number of obstacles of
four kinds (axis-aligned rectangles, discs, convex polygons and concave L-shaped polygons), some
rectangles attached to a wall. Obstacles are placed by rejection sampling so that every passage
(between two obstacles, and between an obstacle and a wall it is not attached to) is at least
``min_passage`` wide; the domain is an ordinary shapes :class:`~swarmtopo.domain.Domain`, so it
is stored in logs and summaries like a shapes file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry.base import BaseGeometry

from .._validate import check_choice, check_int, check_number, check_unit_interval
from ..domain import Domain, parse_shapes
from ..errors import ParameterError

__all__ = ["OBSTACLE_KINDS", "RANDOM_SOURCE", "free_area", "random_domain"]

#: The obstacle kinds :func:`random_domain` draws from.
OBSTACLE_KINDS: tuple[str, ...] = ("rectangle", "circle", "convex", "concave")
#: The ``source`` of a random domain (not a file: summaries then keep its shapes).
RANDOM_SOURCE = "swarmtopo.experiment.random_domain"
#: Vertices per quarter of the polygon that stands for a disc in the spacing checks.
_QUAD_SEGS = 16


def _range(value: Any, name: str, *, low: float, integer: bool = False) -> tuple[float, float]:
    """A ``(lo, hi)`` pair with ``low <= lo <= hi`` (integers when `integer`)."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ParameterError(f"{name}: expected a pair (low, high), got {value!r}")
    if integer:
        lo, hi = (float(check_int(v, f"{name}[{i}]", low=int(low))) for i, v in enumerate(value))
    else:
        lo, hi = (check_number(v, f"{name}[{i}]", low=low, low_open=True) for i, v in enumerate(value))
    if hi < lo:
        raise ParameterError(f"{name}: expected low <= high, got {value!r}")
    return lo, hi


def random_domain(rng: np.random.Generator | int | None = None, *, width: tuple[float, float] = (1.5, 4.0),
                  n_obstacles: tuple[int, int] = (1, 8), min_passage: float = 0.15,
                  size: tuple[float, float] = (0.2, 0.6), attached: float = 0.2,
                  kinds: Sequence[str] = OBSTACLE_KINDS, max_tries: int = 200,
                  name: str = "random") -> Domain:
    """A random shapes domain with well-separated obstacles.

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        Random source (passed to :func:`numpy.random.default_rng`); the same seed gives the
        same domain.
    width : (float, float), optional
        Range of the box's width and height, metres (each drawn uniformly and independently,
        rounded to 1 cm).
    n_obstacles : (int, int), optional
        Inclusive range of the number of obstacles (drawn uniformly).
    min_passage : float, optional
        Smallest free gap, metres, between two obstacles and between an obstacle and a wall it
        is not attached to.
    size : (float, float), optional
        Range of the sides of each obstacle's bounding box (a disc's diameter), metres.
    attached : float, optional
        Probability that a rectangle is attached to one wall (it touches that wall and keeps
        `min_passage` from the three others). Attached rectangles are part of the wall, not
        interior obstacles.
    kinds : sequence of str, optional
        Obstacle kinds drawn uniformly: ``"rectangle"``, ``"circle"``, ``"convex"`` (a convex
        polygon of 5-8 random vertices, at least ``size[0] / 2`` wide in every direction) and ``"concave"`` (an L shape, arms 40-60 % of its
        shorter side thick and at least ``size[0] / 2``, turned by a multiple of 90 degrees).
    max_tries : int, optional
        Attempts per obstacle (its kind is drawn once, then a new size and position each time).
        An obstacle that does not fit after `max_tries` attempts is left out, so a crowded draw
        may hold fewer obstacles than drawn.
    name : str, optional
        The domain's name.

    Returns
    -------
    Domain
        A shapes domain with ``source`` :data:`RANDOM_SOURCE`.

    Raises
    ------
    ParameterError
        For a bad range, a negative `min_passage`, an unknown kind or a box too small for one
        obstacle of the smallest size.

    Examples
    --------
    >>> d = random_domain(7)
    >>> 1.5 <= d.width <= 4.0 and 1 <= len(d.obstacles) <= 8
    True
    >>> random_domain(7).to_dict() == d.to_dict()
    True
    """
    gen = np.random.default_rng(rng)
    w_lo, w_hi = _range(width, "width", low=0.0)
    n_lo, n_hi = _range(n_obstacles, "n_obstacles", low=0, integer=True)
    s_lo, s_hi = _range(size, "size", low=0.0)
    gap = check_number(min_passage, "min_passage", low=0.0)
    p_attached = check_unit_interval(attached, "attached")
    kinds = tuple(check_choice(k, "kinds", OBSTACLE_KINDS) for k in kinds)
    if not kinds:
        raise ParameterError("kinds: expected at least one obstacle kind, got none")
    tries = check_int(max_tries, "max_tries", low=1)
    if w_lo < s_lo + 2 * gap:
        raise ParameterError(f"width: expected at least size[0] + 2 * min_passage = {s_lo + 2 * gap:g} m so that "
                             f"one obstacle fits, got {width!r}")
    box_w, box_h = (min(max(round(float(gen.uniform(w_lo, w_hi)), 2), w_lo), w_hi) for _ in range(2))
    n = int(gen.integers(int(n_lo), int(n_hi) + 1))
    placer = _Placer(gen, box_w, box_h, gap, (s_lo, s_hi), p_attached, kinds)
    specs: list[dict[str, Any]] = []
    for _ in range(n):
        spec = placer.place(tries)
        if spec is not None:
            specs.append(spec)
    data = {"name": name, "width": box_w, "height": box_h, "obstacles": specs}
    return parse_shapes(data, RANDOM_SOURCE)


class _Placer:
    """Rejection sampling of one obstacle at a time against those already placed."""

    def __init__(self, gen: np.random.Generator, box_w: float, box_h: float, gap: float,
                 size: tuple[float, float], p_attached: float, kinds: tuple[str, ...]) -> None:
        self.gen, self.box_w, self.box_h, self.gap = gen, box_w, box_h, gap
        self.size, self.p_attached, self.kinds = size, p_attached, kinds
        self.placed: list[BaseGeometry] = []

    def place(self, tries: int) -> dict[str, Any] | None:
        """The shapes-file entry of a new obstacle that keeps the gaps, or None after `tries`.

        The kind (and whether a rectangle is attached) is drawn once, so that the kinds of the
        placed obstacles follow the drawn proportions; each try draws a new size and position.
        """
        kind = self.kinds[int(self.gen.integers(len(self.kinds)))]
        on_wall = kind == "rectangle" and bool(self.gen.random() < self.p_attached)
        for _ in range(tries):
            drawn = self._draw(kind, on_wall)
            if drawn is None:
                continue
            spec, geom = drawn
            if all(geom.distance(g) >= self.gap for g in self.placed):
                self.placed.append(geom)
                return spec
        return None

    def _side(self) -> float:
        return float(self.gen.uniform(*self.size))

    def _corner(self, w: float, h: float) -> tuple[float, float] | None:
        """Lower-left corner of a `w` x `h` box at least `gap` from every wall, or None."""
        g = self.gap
        if w + 2 * g > self.box_w or h + 2 * g > self.box_h:
            return None
        return float(self.gen.uniform(g, self.box_w - g - w)), float(self.gen.uniform(g, self.box_h - g - h))

    def _draw(self, kind: str, on_wall: bool) -> tuple[dict[str, Any], BaseGeometry] | None:
        if kind == "rectangle":
            return self._rectangle(on_wall)
        if kind == "circle":
            return self._circle()
        if kind == "convex":
            return self._polygon(self._convex_shape(), stretch=True)
        return self._polygon(self._l_shape(), stretch=False)

    def _rectangle(self, on_wall: bool) -> tuple[dict[str, Any], BaseGeometry] | None:
        w, h = self._side(), self._side()
        if on_wall:
            coords = self._attached(w, h)
        else:
            corner = self._corner(w, h)
            coords = None if corner is None else [corner[0], corner[1], corner[0] + w, corner[1] + h]
        if coords is None:
            return None
        return {"rectangle": coords}, shapely.box(*coords)

    def _attached(self, w: float, h: float) -> list[float] | None:
        """``[xmin, ymin, xmax, ymax]`` of a `w` x `h` rectangle on a random wall, `gap` from the others."""
        g, bw, bh = self.gap, self.box_w, self.box_h
        side = int(self.gen.integers(4))  # 0 bottom, 1 right, 2 top, 3 left
        if side in (0, 2):
            if w + 2 * g > bw or h + g > bh:
                return None
            x0 = float(self.gen.uniform(g, bw - g - w))
            return [x0, 0.0, x0 + w, h] if side == 0 else [x0, bh - h, x0 + w, bh]
        if h + 2 * g > bh or w + g > bw:
            return None
        y0 = float(self.gen.uniform(g, bh - g - h))
        return [bw - w, y0, bw, y0 + h] if side == 1 else [0.0, y0, w, y0 + h]

    def _circle(self) -> tuple[dict[str, Any], BaseGeometry] | None:
        r = self._side() / 2
        corner = self._corner(2 * r, 2 * r)
        if corner is None:
            return None
        cx, cy = corner[0] + r, corner[1] + r
        # the polygon circumscribing the disc: distances to it never exceed those to the disc
        outer = r / math.cos(math.pi / (4 * _QUAD_SEGS))
        return {"circle": {"center": [cx, cy], "radius": r}}, shapely.Point(cx, cy).buffer(outer, quad_segs=_QUAD_SEGS)

    def _convex_shape(self) -> np.ndarray:
        """Vertices of a convex polygon with a bounding box of random sides in `size`, at the origin."""
        m = int(self.gen.integers(5, 9))
        angles = np.sort(self.gen.uniform(0.0, 2 * np.pi, m))
        radii = self.gen.uniform(0.7, 1.0, m)
        hull = shapely.MultiPoint(np.c_[radii * np.cos(angles), radii * np.sin(angles)]).convex_hull
        pts = np.asarray(hull.exterior.coords)[:-1] if isinstance(hull, shapely.Polygon) else np.zeros((0, 2))
        return pts

    def _l_shape(self) -> np.ndarray:
        """Vertices of an L shape (bounding box of random sides in `size`), turned by k * 90 degrees."""
        w, h = self._side(), self._side()
        t = max(self.size[0] / 2, float(self.gen.uniform(0.4, 0.6)) * min(w, h))
        pts = [(0.0, 0.0), (w, 0.0), (w, t), (t, t), (t, h), (0.0, h)]
        turned = affinity.rotate(shapely.Polygon(pts), 90.0 * int(self.gen.integers(4)), origin=(0.0, 0.0))
        return np.asarray(turned.exterior.coords)[:-1]

    def _polygon(self, pts: np.ndarray, *, stretch: bool) -> tuple[dict[str, Any], BaseGeometry] | None:
        """Place a polygon, first stretched to a bounding box of random sides when `stretch`."""
        if len(pts) < 3:
            return None
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if stretch:
            target = np.array([self._side(), self._side()])
            pts = (pts - lo) / (hi - lo) * target
            lo, hi = np.zeros(2), target
            if _min_width(pts) < self.size[0] / 2:
                return None  # a sliver: as thick as an L arm at least
        corner = self._corner(float(hi[0] - lo[0]), float(hi[1] - lo[1]))
        if corner is None:
            return None
        placed = pts - lo + np.array(corner)
        vertices = [[float(x), float(y)] for x, y in placed]
        geom = shapely.Polygon(vertices)
        if not geom.is_valid or geom.area <= 0:
            return None
        return {"polygon": vertices}, geom


def _min_width(pts: np.ndarray) -> float:
    """Smallest width of the convex polygon with vertices `pts` (n, 2), over the directions
    normal to its edges (where the minimum of a convex polygon's width lies)."""
    edges = np.roll(pts, -1, axis=0) - pts
    normals = np.c_[-edges[:, 1], edges[:, 0]] / np.maximum(np.hypot(edges[:, 0], edges[:, 1]), 1e-300)[:, None]
    proj = pts @ normals.T  # (vertex, edge)
    return float((proj.max(axis=0) - proj.min(axis=0)).min())


def free_area(domain: Domain) -> float:
    """Free area of a domain, m^2: its box minus the obstacles (for a map_server map, minus the
    non-free pixels), from :meth:`Domain.obstacle_geometry` (a disc is a 256-gon there).

    Examples
    --------
    >>> d = parse_shapes({"width": 2.0, "height": 1.0, "obstacles": [{"rectangle": [0.5, 0.2, 1.0, 0.6]}]})
    >>> round(free_area(d), 12)
    1.8
    """
    box = shapely.box(*domain.bounds)
    return float(box.area - box.intersection(domain.obstacle_geometry()).area)
