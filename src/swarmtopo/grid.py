"""The raster grid shared by every stage.

Conventions (used by every later stage, never re-derived elsewhere):

- cell ``(iy, ix)`` covers ``[x0 + ix*h, x0 + (ix+1)*h) x [y0 + iy*h, y0 + (iy+1)*h)``;
- row 0 is the lowest y (arrays are indexed ``[iy, ix]``);
- the number of cells along an axis of length ``L`` is ``ceil(L / h)`` up to a 1e-9 tolerance,
  so a 2 m domain at 0.01 m has 200 cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._gate import check_cells
from ._validate import _short_repr, check_int, check_number
from .errors import ParameterError

__all__ = ["Grid", "n_cells"]

_TOL = 1e-9


def n_cells(length: float, resolution: float) -> int:
    """Number of cells of size `resolution` covering `length`: ``ceil(length/resolution)``.

    A ratio within 1e-9 (relative) of an integer counts as that integer, so floating-point
    noise in ``2.0 / 0.01`` does not add a sliver cell.
    """
    if not (resolution > 0 and math.isfinite(resolution)):
        raise ParameterError(f"resolution must be a positive finite number of metres, got {resolution!r}")
    if not (length > 0 and math.isfinite(length)):
        raise ParameterError(f"length must be a positive finite number of metres, got {length!r}")
    ratio = length / resolution
    if not math.isfinite(ratio):
        raise ParameterError(
            f"length {length!r} m at resolution {resolution!r} m overflows the cell count; expected a coarser resolution"
        )
    nearest = round(ratio)
    if abs(ratio - nearest) <= _TOL * max(1.0, abs(ratio)):
        return max(1, int(nearest))
    return max(1, math.ceil(ratio))


def _cell_index(offset: np.ndarray, resolution: float) -> np.ndarray:
    """``floor(offset / resolution)`` with ratios within the n_cells tolerance of an integer snapped."""
    ratio = offset / resolution
    nearest = np.round(ratio)
    on_edge = np.abs(ratio - nearest) <= _TOL * np.maximum(1.0, np.abs(ratio))
    out: np.ndarray = np.where(on_edge, nearest, np.floor(ratio)).astype(np.int64)
    return out


@dataclass(frozen=True)
class Grid:
    """A uniform axis-aligned grid.

    Attributes
    ----------
    resolution : float
        Cell side ``h`` in metres.
    origin : tuple of float
        ``(x0, y0)``, the lower-left corner of cell ``(0, 0)``, in metres.
    shape : tuple of int
        ``(ny, nx)``, the number of rows (y) and columns (x).
    """

    resolution: float
    origin: tuple[float, float]
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ParameterError(f"grid resolution must be positive, got {self.resolution!r}")
        if len(self.shape) != 2 or min(self.shape) < 1:
            raise ParameterError(f"grid shape must be two positive ints (ny, nx), got {self.shape!r}")
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        check_cells(self.shape, what="grid")

    @classmethod
    def covering(cls, x0: float, y0: float, width: float, height: float, resolution: float) -> Grid:
        """The grid of `resolution` whose lower-left corner is ``(x0, y0)`` covering the box."""
        return cls(resolution, (x0, y0), (n_cells(height, resolution), n_cells(width, resolution)))

    @property
    def ny(self) -> int:
        return self.shape[0]

    @property
    def nx(self) -> int:
        return self.shape[1]

    @property
    def x_edges(self) -> np.ndarray:
        """(nx+1,) float64 cell edges along x, metres."""
        return self.origin[0] + self.resolution * np.arange(self.nx + 1, dtype=np.float64)

    @property
    def y_edges(self) -> np.ndarray:
        """(ny+1,) float64 cell edges along y, metres."""
        return self.origin[1] + self.resolution * np.arange(self.ny + 1, dtype=np.float64)

    @property
    def x_centers(self) -> np.ndarray:
        """(nx,) float64 cell centres along x, metres."""
        return self.origin[0] + self.resolution * (np.arange(self.nx, dtype=np.float64) + 0.5)

    @property
    def y_centers(self) -> np.ndarray:
        """(ny,) float64 cell centres along y, metres."""
        return self.origin[1] + self.resolution * (np.arange(self.ny, dtype=np.float64) + 0.5)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` for ``matplotlib.imshow(..., origin="lower")``."""
        x0, y0 = self.origin
        return (x0, x0 + self.nx * self.resolution, y0, y0 + self.ny * self.resolution)

    def centers(self) -> tuple[np.ndarray, np.ndarray]:
        """Meshgrids ``(X, Y)`` of cell centres, each (ny, nx) float64, metres."""
        return np.meshgrid(self.x_centers, self.y_centers)

    def index_of(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Cell indices ``(iy, ix)`` (int64) of points; points outside get indices out of range.

        A point within 1e-9 (relative, in cells, as in :func:`n_cells`) of a cell edge counts as
        on that edge, so a cell's lower-left corner (``x0 + ix*h``, or the same value written in
        decimal) falls in that cell despite floating-point noise in the division.
        """
        return (_cell_index(np.asarray(y, dtype=np.float64) - self.origin[1], self.resolution),
                _cell_index(np.asarray(x, dtype=np.float64) - self.origin[0], self.resolution))

    def cell_span(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The first and last cells ``(ix, iy)`` of the closed cells that meet closed boxes ``[lo, hi]``.

        `lo` and `hi` are (N, 2) float64 corners ``(x, y)``, metres; the results are (N, 2) int64
        and may fall outside the grid. A corner within the tolerance of :meth:`index_of` of a cell
        edge lies on that edge and so meets the cells on both sides: `last` is the index of `hi`,
        and `first` is one below the index of `lo` where `lo` lies on an edge.

        Examples
        --------
        >>> g = Grid(0.1, (0.0, 0.0), (10, 10))
        >>> first, last = g.cell_span(np.array([[0.3, 0.25]]), np.array([[0.45, 0.3]]))
        >>> first.tolist(), last.tolist()
        ([[2, 2]], [[4, 3]])
        """
        origin = np.asarray(self.origin, dtype=np.float64)
        last = _cell_index(np.asarray(hi, dtype=np.float64) - origin, self.resolution)
        # mirrored: the last cell seen from above is the first cell seen from below
        first = -1 - _cell_index(origin - np.asarray(lo, dtype=np.float64), self.resolution)
        return first, last

    def contains_index(self, iy: np.ndarray, ix: np.ndarray) -> np.ndarray:
        """Boolean mask of indices that fall inside the grid."""
        return (iy >= 0) & (iy < self.ny) & (ix >= 0) & (ix < self.nx)

    def to_dict(self) -> dict[str, Any]:
        """JSON form used in ``summary.json``: ``{resolution, origin: [x, y], shape: [ny, nx]}``."""
        return {"resolution": self.resolution, "origin": list(self.origin), "shape": list(self.shape)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Grid:
        """The grid of :meth:`to_dict`'s form (``summary.json`` ``grid``).

        Raises
        ------
        ParameterError
            For a missing field, a non-finite or non-positive resolution, an origin that is not
            two finite numbers, a shape that is not two positive integers, or a shape over the
            cell budget (``--max-cells``).
        """
        if not isinstance(d, dict) or any(k not in d for k in ("resolution", "origin", "shape")):
            raise ParameterError(f"grid: expected {{resolution, origin, shape}}, got {_short_repr(d)}")
        origin, shape = d["origin"], d["shape"]
        if not isinstance(origin, (list, tuple)) or len(origin) != 2:
            raise ParameterError(f"grid.origin: expected [x0, y0], got {_short_repr(origin)}")
        if not isinstance(shape, (list, tuple)) or len(shape) != 2:
            raise ParameterError(f"grid.shape: expected [ny, nx], got {_short_repr(shape)}")
        return cls(check_number(d["resolution"], "grid.resolution", low=0.0, low_open=True),
                   (check_number(origin[0], "grid.origin[0]"), check_number(origin[1], "grid.origin[1]")),
                   (check_int(shape[0], "grid.shape[0]", low=1), check_int(shape[1], "grid.shape[1]", low=1)))
