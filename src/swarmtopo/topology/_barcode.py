"""The barcode: persistence intervals in ``delta`` units, ``delta_opt`` and ``alpha_opt``.

:func:`_make_barcode` turns the raw ``(dim, birth, death)`` pairs of a persistence library into
a :class:`Barcode`: bars of zero length are dropped, births are clipped to ``delta_min``, bars
born after ``delta_max`` are absent and bars dying after it are arrows (``death=None``). See the
:mod:`swarmtopo.topology` docstring for ``delta_opt`` and the float convention of ``alpha_opt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Bar", "Barcode"]


@dataclass(frozen=True)
class Bar:
    """One persistence interval ``[birth, death)`` in ``delta`` units.

    Attributes
    ----------
    dim : int
        Homology dimension: 0 (components) or 1 (holes).
    birth : float
        ``delta`` at which the class appears, in ``[delta_min, delta_max]``.
    death : float or None
        ``delta`` at which it dies, in ``(birth, delta_max]``; ``None`` for an arrow (a class still
        alive at ``delta_max``).
    birth_cell, death_cell : tuple of int or None
        The grid cells ``(iy, ix)`` whose entry creates and kills the class, when the barcode was
        computed with ``locations=True`` (else None). The death cell of an H1 class lies in the
        hole it bounds (for an arrow: a cell that never enters); the essential H0 class has no
        death cell (None).
    """

    dim: int
    birth: float
    death: float | None
    birth_cell: tuple[int, int] | None = None
    death_cell: tuple[int, int] | None = None

    @property
    def is_arrow(self) -> bool:
        """True when the class is still alive at ``delta_max``."""
        return self.death is None

    def alive_at(self, delta: float) -> bool:
        """True when ``birth <= delta < death`` (an arrow never dies)."""
        return self.birth <= delta and (self.death is None or delta < self.death)


@dataclass(frozen=True)
class Barcode:
    """The barcode of the probability-map filtration and the optimal threshold.

    Attributes
    ----------
    bars : tuple of Bar
        Sorted by ``(dim, birth, death)`` with arrows last among equal births.
    delta_min, delta_max : float
        The filtration range (0.1 and 0.9 in the paper).
    delta_opt : float
        ``max({delta_min} | finite deaths | arrow births)``, see the module docstring.
    alpha_opt : float
        ``1 - delta_opt``: cells with ``p_free < alpha_opt`` are obstacle cells. Guaranteed to
        select the same cells as ``f > delta_opt`` on the analysed map when turned back into
        ``delta = 1.0 - alpha_opt``.
    n_obstacles : int
        Number of H1 arrows (``N_O`` in the paper).
    n_components : int
        Number of H0 arrows.
    """

    bars: tuple[Bar, ...]
    delta_min: float
    delta_max: float
    delta_opt: float
    alpha_opt: float
    n_obstacles: int
    n_components: int

    def in_dim(self, dim: int) -> tuple[Bar, ...]:
        """The bars of homology dimension `dim`."""
        return tuple(b for b in self.bars if b.dim == dim)

    def arrows(self, dim: int | None = None) -> tuple[Bar, ...]:
        """The arrows (of dimension `dim`, or of every dimension when None)."""
        return tuple(b for b in self.bars if b.death is None and (dim is None or b.dim == dim))

    def finite(self, dim: int | None = None) -> tuple[Bar, ...]:
        """The bars that are not arrows (of dimension `dim`, or all when None)."""
        return tuple(b for b in self.bars if b.death is not None and (dim is None or b.dim == dim))

    def betti(self, delta: float) -> tuple[int, int]:
        """``(beta_0, beta_1)`` of ``K_delta``: the number of bars alive at `delta` per dimension."""
        b0 = sum(1 for b in self.bars if b.dim == 0 and b.alive_at(delta))
        b1 = sum(1 for b in self.bars if b.dim == 1 and b.alive_at(delta))
        return b0, b1

    def to_list(self) -> list[dict[str, Any]]:
        """JSON form for ``summary.json``: ``[{"dim", "birth", "death"}]``, death None for arrows."""
        return [
            {"dim": int(b.dim), "birth": float(b.birth), "death": None if b.death is None else float(b.death)}
            for b in self.bars
        ]



def _consistent_alpha(f: np.ndarray, delta: float) -> float:
    """An ``alpha`` close to ``1 - delta`` with ``(f > 1.0 - alpha) == (f > delta)`` on `f`."""
    alpha = 1.0 - delta
    for _ in range(64):
        t = 1.0 - alpha
        if t == delta:
            return alpha
        lo, hi = (t, delta) if t < delta else (delta, t)
        if not np.any((f > lo) & (f <= hi)):
            return alpha
        # t too low: raise it (lower alpha); t too high: lower it (raise alpha)
        alpha = float(np.nextafter(alpha, -math.inf if t < delta else math.inf))
    return 1.0 - delta  # pragma: no cover - unreachable for finite doubles


def _cell_tuples(cells: np.ndarray) -> list[tuple[int, int] | None]:
    """``(iy, ix)`` tuples of (n, 2) int cells; None where a cell is negative (no location)."""
    return [None if a < 0 or b < 0 else (a, b) for a, b in cells.tolist()]


def _clip_pairs(dims: np.ndarray, births: np.ndarray, deaths: np.ndarray, *, delta_min: float, delta_max: float,
               cells: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The bars of raw library pairs as arrays, clipped and in the barcode's order.

    Returns ``(dims, births, deaths, arrow, cells)``: int64, float64 (clipped to ``delta_min``),
    float64 (raw: above ``delta_max`` for an arrow), bool and (n, 4) int64 cells (all -1 without
    `cells`), sorted by dimension, birth, then death (arrows last). :func:`_make_barcode` makes its
    bars from them; the bootstrap's resamples read them without building the bars.
    """
    dims = np.asarray(dims).astype(np.int64, copy=False).ravel()
    births = np.asarray(births, dtype=np.float64).ravel()
    deaths = np.asarray(deaths, dtype=np.float64).ravel()
    loc = np.full((dims.size, 4), -1, dtype=np.int64) if cells is None else np.asarray(cells, dtype=np.int64)
    keep = (dims <= 1) & (births <= delta_max) & (births != deaths)
    dims, births, deaths, loc = dims[keep], np.maximum(births[keep], delta_min), deaths[keep], loc[keep]
    arrow = deaths > delta_max  # includes +inf and DBL_MAX (essential) and NEVER_ENTERS
    # after clipping the birth to delta_min a bar that died before delta_min has become empty
    keep = arrow | (deaths > births)
    dims, births, deaths, arrow, loc = dims[keep], births[keep], deaths[keep], arrow[keep], loc[keep]
    death_key = np.where(arrow, np.inf, deaths)
    order = np.lexsort((death_key, births, dims))
    return dims[order], births[order], deaths[order], arrow[order], loc[order]


def _make_barcode(
    dims: np.ndarray,
    births: np.ndarray,
    deaths: np.ndarray,
    *,
    f: np.ndarray,
    delta_min: float,
    delta_max: float,
    cells: np.ndarray | None = None,
) -> Barcode:
    """Clip raw library pairs into a :class:`Barcode` (see the module docstring for the rules).

    `cells`, when given, is (n, 4) int64 ``(birth iy, birth ix, death iy, death ix)`` of each raw
    pair (negative where a pair has no such cell); the bars then carry them.
    """
    dims, births, deaths, arrow, loc = _clip_pairs(dims, births, deaths, delta_min=delta_min, delta_max=delta_max,
                                                  cells=cells)
    death_obj = deaths.astype(object)
    death_obj[arrow] = None
    if cells is None:
        bars = tuple(map(Bar, dims.tolist(), births.tolist(), death_obj.tolist()))
    else:
        bars = tuple(map(Bar, dims.tolist(), births.tolist(), death_obj.tolist(), _cell_tuples(loc[:, :2]),
                         _cell_tuples(loc[:, 2:])))
    delta_opt = delta_min
    if np.any(~arrow):
        delta_opt = max(delta_opt, float(deaths[~arrow].max()))
    if np.any(arrow):
        delta_opt = max(delta_opt, float(births[arrow].max()))
    return Barcode(
        bars=bars,
        delta_min=delta_min,
        delta_max=delta_max,
        delta_opt=float(delta_opt),
        alpha_opt=_consistent_alpha(f, float(delta_opt)),
        n_obstacles=int(np.count_nonzero(arrow & (dims == 1))),
        n_components=int(np.count_nonzero(arrow & (dims == 0))),
    )

