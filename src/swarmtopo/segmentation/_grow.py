"""The explored test and the growth of :func:`~swarmtopo.segmentation.segment_features`.

- :func:`ring_stats`: the *outer ring* of a core is the set of cells outside it whose centres lie
  within ``D`` of a core cell's centre; its mean coverage decides whether explored free space
  encloses the core, and ``lam_ring``, a high quantile of its smoothed score, is the level of
  the free space next to it. (The ring's inner cells lie in the blur zone of the edge, since
  the core lies inside the true edge, so the ring's *mean* underestimates that level and the
  growth stops short: on the presets, 50 robots x 160 s, seeds 0-1, the mean gives a mean IoU
  of 0.74 with the true obstacles, the 90th percentile 0.82.)
- :func:`grow`: a core grows by the cells whose smoothed score is below its threshold, within
  ``reach`` of it (nearest to it of the growing cores) and 4-connected to it.
- :func:`fit_thresholds`: each core's threshold is *fitted* to its blur. A blurred straight
  edge ``lam Phi(x / sigma)`` crosses half its height at the edge, but a small or convex obstacle
  blocks less than half the blur's mass at its edge (and a concave one more), so the half-height
  contour lies inside a small obstacle: on the regime sweep's development seeds (0-99, 74
  obstacles of 18 runs whose count was right) the half-height rule found 75 % of the obstacles'
  cells, with 96 % precision, 1.6 cm short of the edge on average, and a mean IoU of 0.72. So the
  candidate shapes are the level sets ``S_c = {smooth < c}`` (``c = (1 - b) lam_ring`` for the
  blocked fractions ``b`` of :data:`FIT_LEVELS`), and the one chosen is the one whose blurred
  indicator explains the smoothed score best: it minimises
  ``sum (smooth - lam_hat (1 - G * 1_S))^2`` over the core and its zone (the cells it may
  take), with ``G`` the map's blur (a Gaussian of ``sqrt(sigma_eff^2 + sigma_smooth^2)``: the
  records' blur and the smoothing) and ``lam_hat`` the free level fitted in closed form for
  each shape (least squares), the other regions held at their half-height shapes. On those
  seeds this finds 87 % of the cells with 88 % precision, 0.3 cm outside the edge on average,
  and a mean IoU of 0.77 (judging the fit over ``2 sigma`` beyond the zone as well: 0.755;
  holding the other regions at their grown shapes of the previous pass: 0.767).
- :func:`grow_to_edge` repeats the fit and the growth with ``lam_ring`` read on the ring of the
  grown region (a core deep inside its edge has its ring in the blur, so its first family of
  levels is too low). Grown regions never
  become 4-adjacent to each other or to cells to `avoid`, and interior regions never reach the
  grid border: a growth cell that would is dropped (with any cell it cut off), so the grown
  regions keep the topology of the cores.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .._digital import CROSS
from .._edt import distance_and_feature_transform

__all__ = ["FIT_LEVELS", "fit_thresholds", "grow", "grow_to_edge", "nearest_core", "ring_stats"]

#: Blocked fractions ``b`` of the blur at the edge that the fit tries (0.5 for a straight edge):
#: the candidate thresholds are ``(1 - b) lam_ring``.
FIT_LEVELS: tuple[float, ...] = tuple(float(v) for v in np.linspace(0.15, 0.75, 13))


def _crop(sl: tuple[slice, slice], pad: int, shape: tuple[int, ...]) -> tuple[slice, slice]:
    return (slice(max(sl[0].start - pad, 0), min(sl[0].stop + pad, shape[0])),
            slice(max(sl[1].start - pad, 0), min(sl[1].stop + pad, shape[1])))


def ring_stats(ids: np.ndarray, coverage: np.ndarray, smooth: np.ndarray, ring_cells: float,
               quantile: float | None) -> np.ndarray:
    """(n, 2) float64: each core's mean ring coverage and ``lam_ring``, its ring's level of the score.

    Parameters
    ----------
    ids : (ny, nx) ndarray of int32
        Cores ``1..n``.
    coverage, smooth : (ny, nx) ndarray of float64
        Coverage and smoothed score.
    ring_cells : float
        Ring width ``D`` in cells (distance between cell centres).
    quantile : float or None
        ``lam_ring`` is this quantile of the smoothed score over the ring (None: its mean).

    Returns
    -------
    (n, 2) ndarray of float64
        NaN for a core without ring cells (one that fills the grid).
    """
    slices = ndimage.find_objects(ids)
    out = np.full((len(slices), 2), np.nan)
    pad = int(math.ceil(ring_cells)) + 1
    for k, sl in enumerate(slices, start=1):
        if sl is None:
            continue
        box = _crop(sl, pad, ids.shape)
        inside = ids[box] == k
        ring = ~inside & (ndimage.distance_transform_edt(~inside) <= ring_cells)
        if ring.any():
            level = smooth[box][ring]
            lam = float(level.mean()) if quantile is None else float(np.quantile(level, quantile))
            out[k - 1] = (float(coverage[box][ring].mean()), lam)
    return out


def _attached(grown: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """`grown` keeping, for each id, only the cells 4-connected to its core through that id's cells."""
    out = np.where(ids != 0, ids, 0).astype(np.int32)
    for k, sl in enumerate(ndimage.find_objects(grown), start=1):
        if sl is None:
            continue
        comp, _ = ndimage.label(grown[sl] == k, structure=CROSS)
        keep = np.unique(comp[(ids[sl] == k) & (comp > 0)])
        sub = out[sl]
        sub[np.isin(comp, keep) & (comp > 0)] = k
    return out


def _conflicts(grown: np.ndarray, ids: np.ndarray, avoid: np.ndarray, interior: np.ndarray) -> np.ndarray:
    """Growth cells 4-adjacent to another region, to `avoid`, or (interior regions) on the grid border."""
    marked = np.where(avoid, -2, grown)
    pad = np.pad(marked, 1, constant_values=0)
    ny, nx = grown.shape
    bad = np.zeros(grown.shape, dtype=bool)
    for dy, dx in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        nb = pad[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx]
        bad |= (nb != 0) & (nb != grown)
    edge = np.zeros(grown.shape, dtype=bool)
    edge[0] = edge[-1] = True
    edge[:, 0] = edge[:, -1] = True
    bad |= edge & interior[grown]
    out: np.ndarray = bad & (grown != 0) & (ids == 0)
    return out


def nearest_core(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ny, nx) float64 distance (cells) from each cell to the nearest core cell, and that core's id."""
    dist, (iy, ix) = distance_and_feature_transform(ids == 0)
    return dist, ids[iy, ix]


def grow(ids: np.ndarray, thresholds: np.ndarray, smooth: np.ndarray, *, reach_cells: float, avoid: np.ndarray,
         interior: np.ndarray, nearest: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Grow cores to their thresholds of the smoothed score (see the module docstring).

    Parameters
    ----------
    ids : (ny, nx) ndarray of int32
        Cores ``1..n`` (disjoint, pairwise not 4-adjacent).
    thresholds : (n,) ndarray of float64
        Each core's threshold on the smoothed score (:func:`fit_thresholds`; NaN: no growth).
    smooth : (ny, nx) ndarray of float64
        Smoothed score.
    reach_cells : float
        Largest distance (cells, between centres) from a core cell to a growth cell.
    avoid : (ny, nx) ndarray of bool
        Cells no region may take or 4-touch (other, non-growing regions).
    interior : (n,) ndarray of bool
        Cores that must not reach the grid border.
    nearest : tuple of two (ny, nx) ndarrays, optional
        :func:`nearest_core` of `ids`, when already computed.

    Returns
    -------
    (ny, nx) ndarray of int32
        The grown regions, same ids; a superset of the cores.
    """
    cores = ids != 0
    if not cores.any():
        return ids.astype(np.int32, copy=True)
    dist, near = nearest_core(ids) if nearest is None else nearest
    thr = np.concatenate([[-np.inf], np.asarray(thresholds, dtype=np.float64)])
    cand = ~cores & ~avoid & (dist <= reach_cells) & (smooth < thr[near])
    grown = _attached(np.where(cores, ids, np.where(cand, near, 0)).astype(np.int32), ids)
    flags = np.concatenate([[False], np.asarray(interior, dtype=bool)])
    grown[_conflicts(grown, ids, avoid, flags)] = 0
    return _attached(grown, ids)


def fit_thresholds(ids: np.ndarray, lam: np.ndarray, smooth: np.ndarray, *, sigma_cells: float, reach_cells: float,
                   avoid: np.ndarray, nearest: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Each core's growth threshold on the smoothed score, fitted to the blur (module docstring).

    Parameters
    ----------
    ids : (ny, nx) ndarray of int32
        Cores ``1..n``.
    lam : (n,) ndarray of float64
        ``lam_ring`` of each core (NaN: no ring, no growth).
    smooth : (ny, nx) ndarray of float64
        Smoothed score.
    sigma_cells : float
        Standard deviation of the map's blur, cells (``> 0``).
    reach_cells : float
        Largest distance (cells, between centres) from a core cell to a growth cell.
    avoid : (ny, nx) ndarray of bool
        Cells no region may take.
    nearest : tuple of two (ny, nx) ndarrays
        :func:`nearest_core` of `ids`.

    Returns
    -------
    (n,) ndarray of float64
        ``(1 - b) lam_ring`` for the best ``b`` of :data:`FIT_LEVELS` (the first of equals), NaN
        where ``lam_ring`` is NaN or not positive.
    """
    lam = np.asarray(lam, dtype=np.float64)
    out = np.where(np.isfinite(lam) & (lam > 0), 0.5 * lam, np.nan)
    dist, near = nearest
    cores = ids != 0
    zone = ~cores & ~avoid & (dist <= reach_cells)
    half = cores | (zone & (smooth < np.concatenate([[-np.inf], 0.5 * lam])[near]))
    owned = np.where(zone | cores, near, 0)
    pad = int(math.ceil(4.0 * sigma_cells)) + 1
    for k, sl in enumerate(ndimage.find_objects(owned), start=1):
        if sl is None or not np.isfinite(out[k - 1]):
            continue
        box = _crop(sl, pad, ids.shape)
        mine = owned[box] == k
        fixed = (half[box] & ~mine) | (ids[box] == k)
        growable = mine & zone[box]
        sm = smooth[box]
        target = sm[mine]
        best = math.inf
        for b in FIT_LEVELS:
            c = (1.0 - b) * float(lam[k - 1])
            shape = (fixed | (growable & (sm < c))).astype(np.float64)
            w = 1.0 - ndimage.gaussian_filter(shape, sigma_cells, mode="nearest")[mine]
            ww = float(w @ w)
            level = float(target @ w) / ww if ww > 0.0 else 0.0
            err = float(np.sum((target - level * w) ** 2))
            if err < best:
                best, out[k - 1] = err, c
    return out


def grow_to_edge(ids: np.ndarray, lam: np.ndarray, coverage: np.ndarray, smooth: np.ndarray, *, ring_cells: float,
                 quantile: float | None, reach_cells: float, avoid: np.ndarray, interior: np.ndarray,
                 iterations: int, sigma_cells: float,
                 nearest: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """:func:`grow` from the cores to the :func:`fit_thresholds`, then again with ``lam_ring`` read
    on the ring of the grown regions.

    The first ``lam_ring`` (`lam`, on the cores' rings) is low when a core lies deep inside its
    edge, because the ring then lies in the blur; each pass moves the ring out to the grown edge,
    up to `iterations` passes or until nothing changes. `sigma_cells` is the map's blur, cells;
    `nearest` is :func:`nearest_core` of `ids`, when already computed.
    """
    if not (ids != 0).any():
        return ids.astype(np.int32, copy=True)
    near = nearest_core(ids) if nearest is None else nearest

    def once(levels: np.ndarray) -> np.ndarray:
        thr = fit_thresholds(ids, levels, smooth, sigma_cells=sigma_cells, reach_cells=reach_cells, avoid=avoid,
                             nearest=near)
        return grow(ids, thr, smooth, reach_cells=reach_cells, avoid=avoid, interior=interior, nearest=near)

    grown = once(lam)
    for _ in range(iterations - 1):
        again = ring_stats(grown, coverage, smooth, ring_cells, quantile)[:, 1]
        lam = np.where(np.isnan(again), lam, again)
        new = once(lam)
        if np.array_equal(new, grown):
            break
        grown = new
    return grown
