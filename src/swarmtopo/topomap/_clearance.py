"""Exact clearance to the obstacles of an occupancy grid.

Definition (used by every part of :mod:`swarmtopo.topomap`)
-----------------------------------------------------------
The *obstacle set* of a map is

.. math:: O = \\bigcup_{c\\ \\text{occupied}} \\overline{\\mathrm{square}(c)}
          \\;\\cup\\; (\\mathbb{R}^2 \\setminus R),

the union of the closed squares of the occupied cells (``obstacles != 0``: interior obstacles and
wall-attached cells) and everything outside the open grid rectangle ``R`` (the walls, a frame
around the grid). The *clearance* of a point ``p`` is the Euclidean distance ``dist(p, O)`` in
metres (0 on ``O``). A point or polyline is *collision-free on the map* when its clearance is
strictly positive everywhere; this is the collision check of the planner and of the tests.
Computed distances below ``1e-9 h`` are floating-point noise of a touch and are returned as 0.

For cell centres the clearance is ``h/2`` next to an occupied 4-neighbour, ``h/sqrt(2)`` next to
an occupied diagonal neighbour only, and so on (the distance to the nearest square, not to the
nearest occupied centre).

Distances are exact. Only the occupied cells with a free 8-neighbour can hold the nearest point
of ``O`` to a point of free space. For points, a k-d tree of their centres gives candidates and
the point-to-square distance is evaluated exactly (a square whose centre is farther than the best
distance plus ``h/sqrt(2)`` cannot be nearer); for polylines, shapely computes the distance from
every segment to those squares (an STR tree) and to four boxes framing the grid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import shapely

from ..errors import ParameterError
from ..grid import Grid

__all__ = ["ClearanceField", "cell_indices", "polyline_length"]

#: Candidate squares examined at once by the point distance (points x k nearest).
_QUERY_CELLS = 2_000_000


def cell_indices(grid: Grid, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """``(iy, ix)`` (int64) of the cells holding points of the grid rectangle, clamped to the grid.

    The cell is :meth:`swarmtopo.grid.Grid.index_of` (a point within 1e-9 of a cell edge counts
    as on that edge); points on the far edges of the rectangle go to the last row or column.
    """
    iy, ix = grid.index_of(x, y)
    return np.clip(iy, 0, grid.ny - 1), np.clip(ix, 0, grid.nx - 1)


class ClearanceField:
    """Exact clearance ``dist(p, O)`` of points and polylines on an occupancy grid.

    Parameters
    ----------
    occupied : (ny, nx) ndarray of bool
        True on occupied cells (row 0 the lowest y).
    grid : Grid
        The grid of `occupied`.

    Attributes
    ----------
    occupied : (ny, nx) ndarray of bool
        Read-only copy of the input.
    grid : Grid
    """

    def __init__(self, occupied: np.ndarray, grid: Grid) -> None:
        from scipy.spatial import cKDTree  # imported on first use: a slow import (about 0.1 s)

        occ = np.asarray(occupied)
        if occ.ndim != 2 or occ.shape != tuple(grid.shape):
            raise ParameterError(f"occupied: expected a (ny, nx) = {tuple(grid.shape)} array, got shape {occ.shape}")
        occ = occ.astype(bool, copy=True)
        occ.setflags(write=False)
        self.occupied = occ
        self.grid = grid
        ny, nx = occ.shape
        h = grid.resolution
        x0, y0 = grid.origin
        self._bounds = (x0, y0, x0 + nx * h, y0 + ny * h)
        free = ~occ
        pad = np.pad(free, 1, constant_values=False)
        near_free = np.zeros_like(occ)
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                if dy or dx:
                    near_free |= pad[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx]
        iy, ix = np.nonzero(occ & near_free)
        self._sq_centres = np.stack([grid.x_centers[ix], grid.y_centers[iy]], axis=1)
        self._kd = cKDTree(self._sq_centres) if ix.size else None
        xe, ye = grid.x_edges, grid.y_edges
        boxes = list(shapely.box(xe[ix], ye[iy], xe[ix + 1], ye[iy + 1]))
        xmin, ymin, xmax, ymax = self._bounds
        big = 2.0 * max(xmax - xmin, ymax - ymin) + 1.0
        boxes += [
            shapely.box(xmin - big, ymin - big, xmax + big, ymin),  # south
            shapely.box(xmin - big, ymax, xmax + big, ymax + big),  # north
            shapely.box(xmin - big, ymin, xmin, ymax),  # west
            shapely.box(xmax, ymin, xmax + big, ymax),  # east
        ]
        self._tree = shapely.STRtree(boxes)
        self._centres: np.ndarray | None = None

    # ------------------------------------------------------------------ points

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the grid rectangle, metres."""
        return self._bounds

    def inside(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """(...) bool: points in the open grid rectangle."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        xmin, ymin, xmax, ymax = self._bounds
        out: np.ndarray = (x > xmin) & (x < xmax) & (y > ymin) & (y < ymax)
        return out

    def at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Clearance of points.

        Parameters
        ----------
        x, y : array_like of float
            Coordinates in metres, broadcast together.

        Returns
        -------
        ndarray of float64
            ``dist(p, O)`` in metres, of the broadcast shape; 0 on the obstacle set and NaN for
            non-finite coordinates.
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        shape = x.shape
        xf, yf = x.ravel(), y.ravel()
        out = np.zeros(xf.size, dtype=np.float64)
        finite = np.isfinite(xf) & np.isfinite(yf)
        out[~finite] = np.nan
        ok = finite & self.inside(xf, yf)
        if ok.any():
            iy, ix = cell_indices(self.grid, xf[ok], yf[ok])
            in_free_cell = ~self.occupied[iy, ix]
            sel = np.flatnonzero(ok)[in_free_cell]
            if sel.size:
                out[sel] = self._point_distance(xf[sel], yf[sel])
        return out.reshape(shape)

    def centres(self) -> np.ndarray:
        """(ny, nx) float64 clearance of every cell centre, metres (0 on occupied cells); cached."""
        if self._centres is None:
            xc, yc = self.grid.centers()
            c = np.zeros(self.grid.shape, dtype=np.float64)
            free = ~self.occupied
            c[free] = self._point_distance(xc[free], yc[free])
            c.setflags(write=False)
            self._centres = c
        return self._centres

    # ------------------------------------------------------------------ polylines

    def polyline_min(self, polyline: npt.ArrayLike) -> float:
        """Exact minimum clearance along a polyline.

        Parameters
        ----------
        polyline : (n, 2) array_like of float
            Vertices in metres, ``n >= 1``.

        Returns
        -------
        float
            ``min over the polyline of dist(p, O)``, metres (0 when it touches or crosses ``O``).
        """
        return float(self.polylines_min([polyline])[0])

    def polylines_min(self, polylines: Sequence[npt.ArrayLike]) -> np.ndarray:
        """(m,) float64 exact minimum clearance of each of `m` polylines (see :meth:`polyline_min`)."""
        if not polylines:
            return np.zeros(0)
        arrays = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polylines]
        segs, owner = [], []
        for i, pts in enumerate(arrays):
            if pts.shape[0] == 0:
                raise ParameterError("polyline: expected at least one vertex")
            if pts.shape[0] == 1:
                segs.append(np.stack([pts[0], pts[0]])[None])
            else:
                run = _straight_runs(pts, self.grid.resolution)
                segs.append(np.stack([run[:-1], run[1:]], axis=1))
            owner.append(np.full(segs[-1].shape[0], i))
        seg = np.concatenate(segs)
        own = np.concatenate(owner)
        finite = np.isfinite(seg).all(axis=(1, 2))
        dist = np.full(seg.shape[0], np.nan)
        if finite.any():
            dist[finite] = self._nearest(shapely.linestrings(seg[finite]))
        out = np.full(len(arrays), np.inf)
        np.minimum.at(out, own, np.where(np.isnan(dist), np.inf, dist))
        for i, pts in enumerate(arrays):
            if not np.isfinite(pts).all():
                out[i] = np.nan
            elif not self._vertices_free(pts):
                out[i] = 0.0  # a vertex deep inside an obstacle (no bordering square is nearer)
        return out

    def _vertices_free(self, pts: np.ndarray) -> bool:
        if not self.inside(pts[:, 0], pts[:, 1]).all():
            return False
        iy, ix = cell_indices(self.grid, pts[:, 0], pts[:, 1])
        return not self.occupied[iy, ix].any()

    def samples(self, polyline: npt.ArrayLike, *, step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Clearance sampled along a polyline.

        Parameters
        ----------
        polyline : (n, 2) array_like of float
            Vertices in metres.
        step : float, optional
            Largest spacing of the samples along each segment, metres (default ``h / 4``).
            Every vertex is a sample.

        Returns
        -------
        s : (m,) ndarray of float64
            Arc length of each sample, metres.
        c : (m,) ndarray of float64
            Clearance of each sample, metres.
        """
        pts = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
        step = self.grid.resolution / 4.0 if step is None else float(step)
        xy, s = _subdivide(pts, step)
        return s, self.at(xy[:, 0], xy[:, 1])

    def integrals(self, polyline: npt.ArrayLike, *, step: float | None = None,
                  floor: float | None = None) -> tuple[float, float]:
        """Trapezoid-rule integrals ``(∫ c ds, ∫ ds / max(c, floor))`` along a polyline.

        Parameters
        ----------
        polyline : (n, 2) array_like of float
        step : float, optional
            Sample spacing (default ``h / 4``).
        floor : float, optional
            Lower bound of the clearance in the second integral (default ``h / 1000``), so that
            an edge touching an obstacle gets a large finite cost.

        Returns
        -------
        tuple of float
            ``∫ c ds`` in m², and ``∫ ds / c`` (dimensionless).
        """
        return self.integrals_many([polyline], step=step, floor=floor)[0]

    def integrals_many(self, polylines: Sequence[npt.ArrayLike], *, step: float | None = None,
                       floor: float | None = None) -> list[tuple[float, float]]:
        """:meth:`integrals` of each of several polylines, with one clearance query for all samples."""
        floor = self.grid.resolution * 1e-3 if floor is None else float(floor)
        step = self.grid.resolution / 4.0 if step is None else float(step)
        parts = [_subdivide(np.asarray(p, dtype=np.float64).reshape(-1, 2), step) for p in polylines]
        if not parts:
            return []
        xy = np.concatenate([p[0] for p in parts])
        c_all = self.at(xy[:, 0], xy[:, 1])
        ends = np.cumsum([p[1].size for p in parts])
        out = []
        for (_, s), c in zip(parts, np.split(c_all, ends[:-1])):
            if s.size < 2:
                out.append((0.0, 0.0))
                continue
            ds = np.diff(s)
            inv = 1.0 / np.maximum(c, floor)
            out.append((float(np.sum(ds * 0.5 * (c[1:] + c[:-1]))), float(np.sum(ds * 0.5 * (inv[1:] + inv[:-1])))))
        return out

    # ------------------------------------------------------------------ internals

    def _point_distance(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Exact distance of points inside the rectangle and in free cells to ``O``."""
        xmin, ymin, xmax, ymax = self._bounds
        best = np.minimum(np.minimum(x - xmin, xmax - x), np.minimum(y - ymin, ymax - y))
        if self._kd is None:
            return self._snap(best)
        h = self.grid.resolution
        half = 0.5 * h
        reach = h * math.sqrt(0.5) * (1 + 1e-9) + 1e-12
        n = self._sq_centres.shape[0]
        pts = np.stack([x, y], axis=1)
        todo = np.arange(x.size)
        k = 16
        while todo.size:
            # the squares of the k nearest centres; one whose centre is farther than the best
            # distance plus half a square's diagonal cannot be nearer, so a point is done once
            # its k-th nearest centre is that far (or k covers every square)
            k = min(k, n)
            last = np.empty(todo.size)
            step = max(1, _QUERY_CELLS // k)  # bounded memory: at most _QUERY_CELLS candidates at once
            for a in range(0, todo.size, step):
                sub = todo[a:a + step]
                dc, ic = self._kd.query(pts[sub], k=k, workers=-1)  # parallel: the same answer
                if k == 1:
                    dc, ic = dc[:, None], ic[:, None]
                c = self._sq_centres[ic]
                ddx = np.maximum(np.abs(x[sub, None] - c[..., 0]) - half, 0.0)
                ddy = np.maximum(np.abs(y[sub, None] - c[..., 1]) - half, 0.0)
                best[sub] = np.minimum(best[sub], np.hypot(ddx, ddy).min(axis=1))
                last[a:a + step] = dc[:, -1]
            if k == n:
                break
            todo = todo[last <= best[todo] + reach]
            k *= 4
        return self._snap(best)

    def _nearest(self, geoms: np.ndarray) -> np.ndarray:
        idx, dist = self._tree.query_nearest(geoms, return_distance=True, all_matches=False)
        out = np.full(len(geoms), np.inf)
        np.minimum.at(out, idx[0], dist)
        return self._snap(out)

    def _snap(self, d: np.ndarray) -> np.ndarray:
        """Distances below ``1e-9 h`` are rounding noise of a touch (a segment through a square's
        corner evaluates to about 1e-18 m, not 0): they are 0, so a touch is never collision-free."""
        return np.where(d < 1e-9 * self.grid.resolution, 0.0, d)


def _straight_runs(pts: np.ndarray, h: float) -> np.ndarray:
    """The vertices of `pts` ((n, 2), n >= 2) without those inside a straight run.

    A vertex is dropped when the segments before and after it have the same direction (cross
    product within ``1e-12 h^2`` of 0 and a positive dot product): the two segments are then one
    segment, the same point set, so the distance to it is unchanged. Non-finite vertices are kept.
    """
    if pts.shape[0] < 3 or not np.isfinite(pts).all():
        return pts
    d = np.diff(pts, axis=0)
    a, b = d[:-1], d[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    keep = np.ones(pts.shape[0], dtype=bool)
    keep[1:-1] = ~((np.abs(cross) <= 1e-12 * h * h) & (dot > 0))
    out: np.ndarray = pts[keep]
    return out


def _subdivide(pts: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along a polyline at most `step` apart (vertices included) and their arc lengths."""
    if pts.shape[0] < 2:
        return pts.copy(), np.zeros(pts.shape[0])
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    n_sub = np.maximum(1, np.ceil(seg_len / step).astype(np.int64))
    starts = np.concatenate([[0.0], np.cumsum(seg_len)])
    which = np.repeat(np.arange(seg.shape[0]), n_sub)
    first = np.concatenate([[0], np.cumsum(n_sub)[:-1]])
    t = (np.arange(which.size) - first[which]) / n_sub[which]
    xy = pts[which] + t[:, None] * seg[which]
    s = starts[which] + t * seg_len[which]
    return np.concatenate([xy, pts[-1:]]), np.concatenate([s, starts[-1:]])


def polyline_length(polyline: np.ndarray) -> float:
    """Length of a polyline ((n, 2) metres), metres."""
    pts = np.asarray(polyline, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] < 2:
        return 0.0
    d = np.diff(pts, axis=0)
    return float(math.fsum(np.hypot(d[:, 0], d[:, 1])))
