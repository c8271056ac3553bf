"""Persistent homology of the probability map (paper Section IV-A1).

The filtration
--------------
For a filtration parameter ``delta`` the paper's complex ``K_delta`` has a vertex at the centre
of every cell with ``p_free >= 1 - delta``, an edge between 8-neighbouring vertices and every
triangle of that graph (the flag, or clique, complex). Each cell therefore enters at its
*filtration value* ``f = 1 - p_free`` and ``delta`` runs from ``delta_min = 0.1`` to
``delta_max = 0.9``:

- a cell with ``f < delta_min`` is already present at ``delta_min``: it enters at ``delta_min``;
- a cell with ``f > delta_max`` never enters.

Closed pixels have a common point iff they are pairwise 8-neighbours iff they lie in one 2x2
block, so the flag complex of the 8-neighbour graph is the nerve of the closed pixels and, by the
(persistent) nerve lemma, ``K_delta`` is homotopy equivalent, functorially in ``delta``, to the
union of the closed pixels with ``f <= delta`` (only its 2-skeleton matters for H0 and H1).
That union is exactly the sublevel set of the cubical complex in the *T-construction* (pixels
are the top-dimensional cells, lower cells take the minimum of their cofaces), so both
filtrations have the same barcode once zero-length bars are dropped. :func:`persistent_homology` computes it with a cubical library (fast);
:func:`flag_complex_persistence` builds the explicit flag complex with :class:`gudhi.SimplexTree`
(what JavaPlex would build) and serves as the reference. The V-construction
(``cripser.computePH``) would give 4-connectivity and is *not* used.

Float convention (shared with :mod:`swarmtopo.segmentation`)
------------------------------------------------------------
``f`` is always computed once as ``f = 1.0 - p_free`` in float64 (:func:`cell_values`) and every
membership test is made on that array:

- cell in ``K_delta``  <=>  ``f <= delta``;
- cell is an obstacle at ``delta``  <=>  ``f > delta`` (:func:`obstacle_mask`).

Bar ends returned by the libraries are copies of entries of ``f`` (or ``delta_min``), so
``delta_opt`` compares exactly against ``f``. ``alpha_opt = 1 - delta_opt`` is chosen so that
``1.0 - alpha_opt`` selects exactly the same cells as ``delta_opt`` on the analysed map (it is
``1.0 - delta_opt`` itself except in rare rounding cases, where it is moved by an ulp or so);
the segmentation turns an ``alpha`` back into ``delta = 1.0 - alpha``, or takes ``delta``
directly. Comparing ``p_free < alpha`` directly would not be consistent with ``f``.

Bars
----
Bars are half-open intervals ``[birth, death)`` in ``delta`` units: a class is alive in
``K_delta`` for ``birth <= delta < death``. After the clipping above, bars of zero length are
dropped, bars born after ``delta_max`` are absent and bars dying after ``delta_max`` (including
essential classes, which the libraries report as ``inf`` / ``DBL_MAX``) are *arrows*, stored with
``death=None``.

``delta_opt``
-------------
The paper defines ``delta_opt`` as the minimum ``delta`` at which all topological features are
captured and computes it "in practice" as the largest ``delta`` spanned by a bar that is not an
arrow, i.e. the largest finite death. A feature that is an arrow but is born after that value is
not captured before its birth, so here::

    delta_opt = max({delta_min} | {death of finite bars} | {birth of arrows})

With this rule the complex at ``delta_opt`` has exactly ``n_components`` components and
``n_obstacles`` holes, and by Alexander duality the holes are the 4-connected components of
``f > delta_opt`` that do not touch the grid boundary (the duality used by the segmentation).
With no bars at all (every cell has ``p_free < 1 - delta_max``: empty complex), the barcode is
empty, ``n_components = n_obstacles = 0`` and ``delta_opt = delta_min``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

__all__ = [
    "Bar",
    "Barcode",
    "NEVER_ENTERS",
    "BACKENDS",
    "cell_values",
    "filtration_values",
    "obstacle_mask",
    "persistent_homology",
    "flag_complex_persistence",
]

#: Filtration value given to cells that never enter (``f > delta_max``); above any ``delta_max``.
NEVER_ENTERS: float = 2.0

#: Cubical backends accepted by :func:`persistent_homology`.
BACKENDS: tuple[str, ...] = ("cripser", "gudhi")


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
    """

    dim: int
    birth: float
    death: float | None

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

    def to_list(self) -> list[dict]:
        """JSON form for ``summary.json``: ``[{"dim", "birth", "death"}]``, death None for arrows."""
        return [
            {"dim": int(b.dim), "birth": float(b.birth), "death": None if b.death is None else float(b.death)}
            for b in self.bars
        ]


# --------------------------------------------------------------------------------------------
# validation and filtration values


def _validate_p_free(p_free: object) -> np.ndarray:
    """Return `p_free` as a float64 (ny, nx) array or raise ParameterError saying what arrived."""
    if isinstance(p_free, np.ndarray):
        arr = p_free
    else:
        try:
            arr = np.asarray(p_free)
        except Exception as exc:  # pragma: no cover - exotic inputs
            raise ParameterError(f"p_free must be a 2-D array of probabilities, got {type(p_free).__name__}") from exc
    if arr.dtype == np.bool_ or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise ParameterError(f"p_free must be a real float array of probabilities, got dtype {arr.dtype}")
    if arr.ndim != 2:
        raise ParameterError(f"p_free must be 2-D (ny, nx), got shape {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ParameterError(f"p_free must have at least one cell, got shape {arr.shape}")
    arr = np.asarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        n_bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ParameterError(f"p_free must be finite, got {n_bad} NaN/inf cell(s) of {arr.size}")
    lo, hi = float(arr.min()), float(arr.max())
    if lo < 0.0 or hi > 1.0:
        raise ParameterError(f"p_free must lie in [0, 1], got values in [{lo!r}, {hi!r}]")
    return arr


def unit_interval(name: str, value: object) -> float:
    """`value` as a float in [0, 1], else ParameterError naming `name` (thresholds, deltas)."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be a number in [0, 1], got {value!r}") from exc
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise ParameterError(f"{name} must be a number in [0, 1], got {value!r}")
    return v


def _validate_range(delta_min: object, delta_max: object) -> tuple[float, float]:
    lo = unit_interval("delta_min", delta_min)
    hi = unit_interval("delta_max", delta_max)
    if not lo < hi:
        raise ParameterError(f"delta_min must be < delta_max, got delta_min={lo!r}, delta_max={hi!r}")
    return lo, hi


def cell_values(p_free: np.ndarray) -> np.ndarray:
    """The raw filtration value ``f = 1.0 - p_free`` of every cell (no clipping).

    This is the one array on which every threshold comparison of the package is made.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].

    Returns
    -------
    ndarray, shape (ny, nx), float64
        ``1.0 - p_free``, in [0, 1].
    """
    return 1.0 - _validate_p_free(p_free)


def filtration_values(p_free: np.ndarray, *, delta_min: float = 0.1, delta_max: float = 0.9) -> np.ndarray:
    """Entry value of every cell in the filtration, in ``delta`` units.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    delta_min, delta_max : float, keyword-only
        The filtration range, ``0 <= delta_min < delta_max <= 1``.

    Returns
    -------
    ndarray, shape (ny, nx), float64
        ``max(1 - p_free, delta_min)`` for cells with ``1 - p_free <= delta_max`` and
        :data:`NEVER_ENTERS` (2.0) for the cells that never enter. A cell is in ``K_delta``
        (``delta`` in ``[delta_min, delta_max]``) iff its value is ``<= delta``.
    """
    lo, hi = _validate_range(delta_min, delta_max)
    f = cell_values(p_free)
    out = np.maximum(f, lo)
    out[f > hi] = NEVER_ENTERS
    return out


def obstacle_mask(p_free: np.ndarray, *, delta: float) -> np.ndarray:
    """Cells that are not in ``K_delta``: ``1.0 - p_free > delta`` (i.e. ``p_free < 1 - delta``).

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    delta : float, keyword-only
        Filtration parameter, in [0, 1]; ``Barcode.delta_opt`` for the obstacle segmentation.

    Returns
    -------
    ndarray, shape (ny, nx), bool
        True on obstacle (low free-probability) cells.
    """
    d = unit_interval("delta", delta)
    return cell_values(p_free) > d


# --------------------------------------------------------------------------------------------
# barcode assembly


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


def _make_barcode(
    dims: np.ndarray,
    births: np.ndarray,
    deaths: np.ndarray,
    *,
    f: np.ndarray,
    delta_min: float,
    delta_max: float,
) -> Barcode:
    """Clip raw library pairs into a :class:`Barcode` (see the module docstring for the rules)."""
    dims = np.asarray(dims).astype(np.int64, copy=False).ravel()
    births = np.asarray(births, dtype=np.float64).ravel()
    deaths = np.asarray(deaths, dtype=np.float64).ravel()
    keep = (dims <= 1) & (births <= delta_max) & (births != deaths)
    dims, births, deaths = dims[keep], np.maximum(births[keep], delta_min), deaths[keep]
    arrow = deaths > delta_max  # includes +inf and DBL_MAX (essential) and NEVER_ENTERS
    # after clipping the birth to delta_min a bar that died before delta_min has become empty
    keep = arrow | (deaths > births)
    dims, births, deaths, arrow = dims[keep], births[keep], deaths[keep], arrow[keep]
    death_key = np.where(arrow, np.inf, deaths)
    order = np.lexsort((death_key, births, dims))
    dims, births, deaths, arrow = dims[order], births[order], deaths[order], arrow[order]
    death_obj = deaths.astype(object)
    death_obj[arrow] = None
    bars = tuple(map(Bar, dims.tolist(), births.tolist(), death_obj.tolist()))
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


# --------------------------------------------------------------------------------------------
# cubical computation


def _pairs_cripser(values: np.ndarray, n_threads: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import cripser

    # computePH_T is tcripser: the T-construction (pixels = top cells, 8-connectivity).
    # cripser.computePH is the V-construction (4-connectivity) and must not be used here.
    out = cripser.computePH_T(
        np.ascontiguousarray(values, dtype=np.float64), maxdim=1, location="no", n_threads=n_threads
    )
    out = np.asarray(out)
    if out.size == 0:
        empty = np.zeros(0)
        return empty.astype(np.int64), empty, empty
    return out[:, 0].astype(np.int64), out[:, 1], out[:, 2]


def _pairs_gudhi(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import gudhi

    cc = gudhi.CubicalComplex(top_dimensional_cells=np.ascontiguousarray(values, dtype=np.float64))
    cc.compute_persistence(homology_coeff_field=2, min_persistence=0.0)
    dims, births, deaths = [], [], []
    for d in (0, 1):
        iv = np.asarray(cc.persistence_intervals_in_dimension(d), dtype=np.float64).reshape(-1, 2)
        dims.append(np.full(len(iv), d, dtype=np.int64))
        births.append(iv[:, 0])
        deaths.append(iv[:, 1])
    return np.concatenate(dims), np.concatenate(births), np.concatenate(deaths)


def persistent_homology(
    p_free: np.ndarray,
    *,
    delta_min: float = 0.1,
    delta_max: float = 0.9,
    backend: str = "cripser",
    n_threads: int = 1,
) -> Barcode:
    """Barcode (H0 and H1) of the paper's filtration, computed on the cubical T-construction.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1]; row 0 is the lowest y (the orientation does
        not affect the barcode).
    delta_min, delta_max : float, keyword-only
        Filtration range, ``0 <= delta_min < delta_max <= 1`` (paper: 0.1 and 0.9).
    backend : {"cripser", "gudhi"}, keyword-only
        ``"cripser"`` (``cripser.computePH_T``, the faster) or ``"gudhi"``
        (``gudhi.CubicalComplex(top_dimensional_cells=...)``). Both give the same barcode.
    n_threads : int, keyword-only
        Worker threads for cripser (``>= 1``); the result does not depend on it. Ignored by the
        gudhi backend.

    Returns
    -------
    Barcode
        Bars in ``delta`` units, ``delta_opt``, ``alpha_opt``, ``n_obstacles`` (H1 arrows) and
        ``n_components`` (H0 arrows).

    Raises
    ------
    ParameterError
        If `p_free` is not a finite 2-D array in [0, 1], the range is invalid or the backend is
        unknown.
    """
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if isinstance(n_threads, bool) or not isinstance(n_threads, (int, np.integer)) or n_threads < 1:
        raise ParameterError(f"n_threads must be an int >= 1, got {n_threads!r}")
    lo, hi = _validate_range(delta_min, delta_max)
    f = cell_values(p_free)
    values = np.maximum(f, lo)
    values[f > hi] = NEVER_ENTERS
    if not np.any(values <= hi):  # empty complex: no bars at all
        dims = births = deaths = np.zeros(0)
    elif backend == "cripser":
        dims, births, deaths = _pairs_cripser(values, int(n_threads))
    else:
        dims, births, deaths = _pairs_gudhi(values)
    return _make_barcode(dims, births, deaths, f=f, delta_min=lo, delta_max=hi)


# --------------------------------------------------------------------------------------------
# explicit flag complex (reference)


def _flag_complex_simplices(
    f: np.ndarray, delta_min: float, delta_max: float
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Vertices, 8-neighbour edges and 2x2-block triangles of ``K_delta_max`` with their values."""
    inside = f <= delta_max
    val = np.maximum(f, delta_min)
    idx = np.full(f.shape, -1, dtype=np.int64)
    idx[inside] = np.arange(int(np.count_nonzero(inside)), dtype=np.int64)
    verts = idx[inside]
    vvals = val[inside]
    ny, nx = f.shape

    # corners of every 2x2 block (and the 1x2 / 2x1 windows for edges)
    e_src, e_dst = [], []
    for (y0, x0), (y1, x1) in (
        ((slice(0, ny), slice(0, nx - 1)), (slice(0, ny), slice(1, nx))),  # horizontal
        ((slice(0, ny - 1), slice(0, nx)), (slice(1, ny), slice(0, nx))),  # vertical
        ((slice(0, ny - 1), slice(0, nx - 1)), (slice(1, ny), slice(1, nx))),  # diagonal /
        ((slice(0, ny - 1), slice(1, nx)), (slice(1, ny), slice(0, nx - 1))),  # anti-diagonal \
    ):
        a = idx[y0, x0].ravel()
        b = idx[y1, x1].ravel()
        ok = (a >= 0) & (b >= 0)
        e_src.append(a[ok])
        e_dst.append(b[ok])
    ea = np.concatenate(e_src)
    eb = np.concatenate(e_dst)
    evals = np.maximum(vvals[ea], vvals[eb]) if ea.size else np.zeros(0)

    t_cols: list[list[np.ndarray]] = [[], [], []]
    if ny >= 2 and nx >= 2:
        c00 = idx[:-1, :-1].ravel()
        c01 = idx[:-1, 1:].ravel()
        c10 = idx[1:, :-1].ravel()
        c11 = idx[1:, 1:].ravel()
        for tri in ((c00, c01, c10), (c00, c01, c11), (c00, c10, c11), (c01, c10, c11)):
            ok = (tri[0] >= 0) & (tri[1] >= 0) & (tri[2] >= 0)
            for k in range(3):
                t_cols[k].append(tri[k][ok])
    if t_cols[0]:
        tri_arr = np.stack([np.concatenate(c) for c in t_cols])
    else:
        tri_arr = np.zeros((3, 0), dtype=np.int64)
    tvals = vvals[tri_arr].max(axis=0) if tri_arr.shape[1] else np.zeros(0)
    return (verts, vvals), (np.stack([ea, eb]), evals), (tri_arr, tvals)


def flag_complex_persistence(p_free: np.ndarray, *, delta_min: float = 0.1, delta_max: float = 0.9) -> Barcode:
    """Reference barcode from the explicit flag complex (the construction JavaPlex would build).

    Builds, with :class:`gudhi.SimplexTree`, one vertex per cell with ``1 - p_free <= delta_max``
    (value ``max(1 - p_free, delta_min)``), an edge between every pair of 8-neighbours (value: the
    larger endpoint value) and the four triangles of every 2x2 block (value: the largest vertex
    value), i.e. the 2-skeleton of the flag complex, which has the same H0 and H1, then computes
    persistence over Z/2. Classes still alive at the end are arrows. Slow and memory hungry (about
    9 simplices per cell, about 1 GiB at 1000^2): a test and benchmark reference.

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        Probability that each cell is free, in [0, 1].
    delta_min, delta_max : float, keyword-only
        Filtration range, ``0 <= delta_min < delta_max <= 1``.

    Returns
    -------
    Barcode
        Same conventions as :func:`persistent_homology`, with which it agrees bar for bar.
    """
    import gudhi

    lo, hi = _validate_range(delta_min, delta_max)
    f = cell_values(p_free)
    (verts, vvals), (edges, evals), (tris, tvals) = _flag_complex_simplices(f, lo, hi)
    if verts.size == 0:
        z = np.zeros(0)
        return _make_barcode(z, z, z, f=f, delta_min=lo, delta_max=hi)
    st = gudhi.SimplexTree()
    # vertices first so that they keep their own value (insert_batch keeps the smallest value)
    st.insert_batch(verts[None, :].astype(np.int32), vvals)
    if edges.shape[1]:
        st.insert_batch(edges.astype(np.int32), evals)
    if tris.shape[1]:
        st.insert_batch(tris.astype(np.int32), tvals)
    # persistence_dim_max=False skips the top dimension: fine for H2 of a 2-complex, but a complex
    # of dimension 0 or 1 (a single cell, a row) needs its top dimension computed.
    st.compute_persistence(homology_coeff_field=2, min_persistence=0.0, persistence_dim_max=st.dimension() < 2)
    dims, births, deaths = [], [], []
    for d in (0, 1):
        iv = np.asarray(st.persistence_intervals_in_dimension(d), dtype=np.float64).reshape(-1, 2)
        dims.append(np.full(len(iv), d, dtype=np.int64))
        births.append(iv[:, 0])
        deaths.append(iv[:, 1])
    return _make_barcode(
        np.concatenate(dims), np.concatenate(births), np.concatenate(deaths), f=f, delta_min=lo, delta_max=hi
    )
