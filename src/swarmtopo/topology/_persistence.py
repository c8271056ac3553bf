"""Persistent homology of the filtration on the cubical T-construction (cripser or gudhi).

``cripser.computePH_T`` (tcripser) and ``gudhi.CubicalComplex(top_dimensional_cells=...)`` both
treat the pixels as the top-dimensional cells (8-connectivity), which equals the paper's flag
complex bar for bar; ``cripser.computePH`` (the V-construction, 4-connectivity) must not be used.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._validate import check_bool, check_int
from ..errors import ParameterError, TopologyError
from ._barcode import Barcode, _clip_pairs, _make_barcode
from ._filtration import cell_values, entry_values
from ._params import TopologyParams, check_backend, check_delta_range

__all__ = ["h1_death_cells", "intervals_by_dimension", "persistent_homology"]


Pairs = tuple[np.ndarray, np.ndarray, np.ndarray]


def _pairs_cripser(values: np.ndarray, n_threads: int) -> Pairs:
    import cripser  # heavy (~0.15 s to import) and only one backend runs: loaded when used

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


def _located_pairs_cripser(values: np.ndarray, n_threads: int) -> tuple[Pairs, np.ndarray]:
    """Pairs and their (n, 4) cells ``(birth iy, birth ix, death iy, death ix)`` from tcripser.

    With ``location="yes"`` a row of ``computePH_T`` is ``dim, birth, death, x1, y1, z1, x2, y2,
    z2``: the creator's and the destroyer's cell, with ``x`` the first array axis (``iy``) and
    ``y`` the second (``ix``); the essential class has ``-1`` for its destroyer. The tests check
    this column order on hand-made arrays.
    """
    import cripser  # heavy (~0.15 s to import) and only one backend runs: loaded when used

    out = np.asarray(cripser.computePH_T(
        np.ascontiguousarray(values, dtype=np.float64), maxdim=1, location="yes", n_threads=n_threads))
    if out.size == 0:
        empty = np.zeros(0)
        return (empty.astype(np.int64), empty, empty), np.zeros((0, 4), dtype=np.int64)
    cells = out[:, [3, 4, 6, 7]].astype(np.int64)
    return (out[:, 0].astype(np.int64), out[:, 1], out[:, 2]), cells


def _pairs_gudhi(values: np.ndarray) -> Pairs:
    try:
        import gudhi  # optional (the [gudhi] extra), heavy, and only one backend runs: loaded when used
    except ImportError as err:
        raise ParameterError("backend: expected 'cripser', or 'gudhi' with gudhi installed "
                             "(pip install 'swarmtopo[gudhi]'), got 'gudhi' without it") from err

    cc = gudhi.CubicalComplex(top_dimensional_cells=np.ascontiguousarray(values, dtype=np.float64))
    cc.compute_persistence(homology_coeff_field=2, min_persistence=0.0)
    return intervals_by_dimension(cc.persistence_intervals_in_dimension)


def intervals_by_dimension(intervals_in_dimension: Callable[[int], object]) -> Pairs:
    """``(dims, births, deaths)`` of H0 and H1 from a gudhi ``persistence_intervals_in_dimension``."""
    dims, births, deaths = [], [], []
    for d in (0, 1):
        iv = np.asarray(intervals_in_dimension(d), dtype=np.float64).reshape(-1, 2)
        dims.append(np.full(len(iv), d, dtype=np.int64))
        births.append(iv[:, 0])
        deaths.append(iv[:, 1])
    return np.concatenate(dims), np.concatenate(births), np.concatenate(deaths)


def persistent_homology(
    p_free: np.ndarray,
    *,
    delta_min: float = TopologyParams.delta_min,
    delta_max: float = TopologyParams.delta_max,
    backend: str = TopologyParams.backend,
    n_threads: int = 1,
    locations: bool = False,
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
    locations : bool, keyword-only
        Also give every bar its birth and death cells ``(iy, ix)`` (:attr:`Bar.birth_cell`,
        :attr:`Bar.death_cell`), from ``cripser.computePH_T(..., location="yes")``. With the gudhi
        backend the bars are computed by both libraries and must agree (else TopologyError);
        the cells come from cripser. Default False: the bars carry no cells.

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
    TopologyError
        With ``locations=True`` and the gudhi backend, if the two libraries' bars differ.

    Examples
    --------
    >>> ring = np.full((5, 5), 0.9); ring[2, 2] = 0.0
    >>> bc = persistent_homology(ring)
    >>> bc.n_obstacles, bc.n_components
    (1, 1)
    >>> persistent_homology(ring, locations=True).in_dim(1)[0].death_cell
    (2, 2)
    """
    backend = check_backend(backend)
    n_threads = check_int(n_threads, "n_threads", low=1)
    locations = check_bool(locations, "locations")
    lo, hi = check_delta_range(delta_min, delta_max)
    f = cell_values(p_free)
    values = entry_values(f, lo, hi)
    if locations:
        return _located_barcode(values, f, lo, hi, backend=backend, n_threads=n_threads)
    if not np.any(values <= hi):  # empty complex: no bars at all
        dims = births = deaths = np.zeros(0)
    elif backend == "cripser":
        dims, births, deaths = _pairs_cripser(values, n_threads)
    else:
        dims, births, deaths = _pairs_gudhi(values)
    return _make_barcode(dims, births, deaths, f=f, delta_min=lo, delta_max=hi)


def h1_death_cells(p_free: np.ndarray, *, delta_min: float = TopologyParams.delta_min,
                   delta_max: float = TopologyParams.delta_max, n_threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The H1 bars of :func:`persistent_homology` (``locations=True``, cripser) as two arrays.

    The bootstrap computes a barcode per resample and reads only where each H1 bar dies and how
    long it lives; this gives those without building the :class:`Barcode` (its hundreds of
    :class:`Bar` objects take three quarters of cripser's time on a 200 x 200 map).

    Parameters
    ----------
    p_free : ndarray, shape (ny, nx), float
        As :func:`persistent_homology`.
    delta_min, delta_max, n_threads : keyword-only
        As :func:`persistent_homology`.

    Returns
    -------
    cells : (n, 2) ndarray of float64
        ``(iy, ix)`` death cells of the H1 bars that have one.
    persistence : (n,) ndarray of float64
        Their persistences, the death clipped at ``delta_max`` (``delta`` units).

    Both in the barcode's order: ``[b for b in bc.in_dim(1) if b.death_cell is not None]``.

    Examples
    --------
    >>> ring = np.full((5, 5), 0.9); ring[2, 2] = 0.0
    >>> cells, pers = h1_death_cells(ring)
    >>> cells.tolist(), pers.round(3).tolist()
    ([[2.0, 2.0]], [0.8])
    """
    n_threads = check_int(n_threads, "n_threads", low=1)
    lo, hi = check_delta_range(delta_min, delta_max)
    f = cell_values(p_free)
    values = entry_values(f, lo, hi)
    if not np.any(values <= hi):  # empty complex: no bars at all
        return np.zeros((0, 2)), np.zeros(0)
    (dims, births, deaths), raw = _located_pairs_cripser(values, n_threads)
    dims, births, deaths, _, loc = _clip_pairs(dims, births, deaths, delta_min=lo, delta_max=hi, cells=raw)
    keep = (dims == 1) & (loc[:, 2] >= 0) & (loc[:, 3] >= 0)
    return loc[keep, 2:].astype(np.float64), np.minimum(deaths[keep], hi) - births[keep]


def _located_barcode(values: np.ndarray, f: np.ndarray, lo: float, hi: float, *, backend: str,
                     n_threads: int) -> Barcode:
    """The barcode with birth and death cells (cripser); with gudhi, checked against gudhi's bars."""
    if not np.any(values <= hi):  # empty complex: no bars at all
        z = np.zeros(0)
        return _make_barcode(z, z, z, f=f, delta_min=lo, delta_max=hi, cells=np.zeros((0, 4), dtype=np.int64))
    (dims, births, deaths), cells = _located_pairs_cripser(values, n_threads)
    bc = _make_barcode(dims, births, deaths, f=f, delta_min=lo, delta_max=hi, cells=cells)
    if backend == "gudhi":
        ref = _make_barcode(*_pairs_gudhi(values), f=f, delta_min=lo, delta_max=hi)
        if [(b.dim, b.birth, b.death) for b in bc.bars] != [(b.dim, b.birth, b.death) for b in ref.bars]:
            raise TopologyError("persistent_homology: expected gudhi's and cripser's bars to agree, got "
                                f"{len(ref.bars)} and {len(bc.bars)} bars that differ")
    return bc
