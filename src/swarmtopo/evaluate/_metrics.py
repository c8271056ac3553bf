"""The metrics of one map against the ground truth on the same grid (:func:`evaluate_map`)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import ndimage

from .._digital import SQUARE, betti_numbers, interior_components
from .._validate import check_int
from ._planning import DEFAULT_PAIRS, DEFAULT_PLANNING_SEED, Planner, make_planner, planning_counts
from ._result import Evaluation, Passage
from ._truth import GroundTruth, bool_mask, ground_truth, label_array

if TYPE_CHECKING:  # pragma: no cover
    from ..domain import OccupancyGrid
    from ..logs import RobotLog

__all__ = ["agvd_betti", "evaluate_map"]

#: ``(b0, b1)`` of a discrete AGVD: 8-connected components of its cells and holes (4-connected
#: components of the other cells that do not touch the grid boundary), as
#: :func:`swarmtopo._digital.betti_numbers`.
agvd_betti = betti_numbers

#: The true GVD that :func:`evaluate_map` measures the AGVD against.
AGVD_REFERENCE = "swarmtopo.gvd.reference_gvd"


def evaluate_map(obstacles: np.ndarray, agvd: np.ndarray, truth: GroundTruth | OccupancyGrid, *,
                 n_obstacles: int | None = None, planner: Planner | None | str = "auto",
                 log: RobotLog | None = None, n_pairs: int = DEFAULT_PAIRS,
                 seed: int = DEFAULT_PLANNING_SEED, estimate: np.ndarray | None = None) -> Evaluation:
    """Compare a map with the ground truth on the same grid.

    Parameters
    ----------
    obstacles : (ny, nx) array_like of int
        The map's obstacle labels: 0 free, ``1..N_O`` segmented obstacles, -1 wall-attached
        low-probability cells (``maps.npz["obstacles"]``): the keep-out shapes the roadmap is
        built on.
    agvd : (ny, nx) array_like of bool
        The map's AGVD cells (``maps.npz["agvd"]``).
    truth : GroundTruth or OccupancyGrid
        The exact map on the same grid (``rasterize(domain, h)`` or :func:`ground_truth`).
    n_obstacles : int, optional
        The map's ``N_O``; default the largest label of `obstacles`.
    planner : object with ``plan(start, goal)``, ``"auto"`` or None, optional
        The roadmap planner to test. ``"auto"`` (default) builds the roadmap of
        :mod:`swarmtopo.topomap` on the map (``TopoMap.from_arrays``); None skips the planning
        metric (NaN).
    log : RobotLog, optional
        The log, for the NEES.
    n_pairs : int, optional
        Number of random start/goal pairs (cell centres of true free cells).
    seed : int, optional
        Seed of the start/goal pairs.
    estimate : (ny, nx) array_like of int, optional
        The best-estimate shapes, labelled as `obstacles` (``maps.npz["estimate"]``): the IoU
        (``iou``) is theirs, ``keepout_iou`` that of `obstacles`. Default: `obstacles` for both.

    Returns
    -------
    Evaluation

    Raises
    ------
    ParameterError
        For arrays of the wrong shape or dtype, or an unknown `planner` string.

    Examples
    --------
    >>> import numpy as np
    >>> from swarmtopo.grid import Grid
    >>> occ = np.zeros((20, 20), bool); occ[8:12, 8:12] = True
    >>> truth = ground_truth(occ, Grid(0.1, (0.0, 0.0), (20, 20)))
    >>> ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, planner=None)
    >>> ev.count_correct, ev.iou, ev.agvd_error_max_m, ev.agvd_betti
    (True, (1.0,), 0.0, (1, 1))
    """
    if not isinstance(truth, GroundTruth):
        truth = ground_truth(truth.occupied, truth.grid, name=getattr(truth, "name", ""))
    grid = truth.grid
    seg = label_array(obstacles, "obstacles", grid.shape)
    mask = bool_mask(agvd, "agvd", grid.shape)
    n_pairs = check_int(n_pairs, "n_pairs", low=0)
    n_map = int(seg.max(initial=0)) if n_obstacles is None else int(n_obstacles)
    keepout = _iou(truth, seg)
    iou = keepout if estimate is None else _iou(truth, label_array(estimate, "estimate", grid.shape))
    planner_obj, method = make_planner(planner, mask, seg, grid)
    counts = planning_counts(planner_obj, truth, n_pairs=n_pairs, seed=seed)
    pairs, planned, safe = counts.pairs, counts.planned, counts.safe
    passages = _passages(truth, mask)
    narrow = passages[0] if passages else None
    return Evaluation(
        domain=truth.name,
        resolution=grid.resolution,
        true_obstacles=truth.n_obstacles,
        n_obstacles=n_map,
        count_correct=n_map == truth.n_obstacles,
        iou=iou,
        mean_iou=float(np.mean(iou)) if iou else math.nan,
        keepout_iou=keepout,
        mean_keepout_iou=float(np.mean(keepout)) if keepout else math.nan,
        **_agvd_metrics(mask, truth),
        planning_pairs=pairs,
        planning_planned=planned,
        planning_safe_paths=safe,
        planning_success=planned / pairs if pairs else math.nan,
        planning_safe=safe / planned if planned else math.nan,
        planning_method=method,
        planning_points=counts.points,
        planning_points_in_obstacles=counts.points_in_obstacles,
        planner_cells_in_obstacles=_exposed(planner_obj, truth),
        nees=_nees(log),
        **_area_metrics(seg, truth),
        passages=passages,
        narrowest_passage_m=math.nan if narrow is None else narrow.width_m,
        narrowest_passage_crossed=None if narrow is None else narrow.crossed,
    )


# --------------------------------------------------------------------------- phases


def _agvd_metrics(mask: np.ndarray, truth: GroundTruth) -> dict[str, Any]:
    """The AGVD's geometry (distance to the true GVD, clearance) and topology (Betti, loops)."""
    h = truth.grid.resolution
    ref_mask = truth.gvd
    cells = int(mask.sum())
    if cells and ref_mask.any():
        to_ref = ndimage.distance_transform_edt(~ref_mask, sampling=h)[mask]
        err = (float(to_ref.mean()), float(np.percentile(to_ref, 95)), float(to_ref.max()))
    else:
        err = (math.nan, math.nan, math.nan)
    betti = betti_numbers(mask)
    loops, loops_ok = _loops(mask, truth)
    return {
        "agvd_cells": cells,
        "agvd_error_mean_m": err[0],
        "agvd_error_p95_m": err[1],
        "agvd_error_max_m": err[2],
        "agvd_reference": AGVD_REFERENCE,
        "agvd_cells_in_obstacles": int((mask & truth.occupied).sum()),
        "agvd_min_clearance_m": float(truth.clearance[mask].min()) if cells else math.nan,
        "agvd_betti": betti,
        "agvd_loops": loops,
        "agvd_topology_ok": bool(betti[0] == _free_regions_with(mask, truth) and loops_ok),
    }


def _exposed(planner: Planner | None, truth: GroundTruth) -> int | None:
    """True occupied cells among the planner's ``safe_cells`` (None without them)."""
    safe = getattr(planner, "safe_cells", None)
    if safe is None:
        return None
    return int(np.count_nonzero(bool_mask(safe, "safe_cells", truth.grid.shape) & truth.occupied))


def _area_metrics(seg: np.ndarray, truth: GroundTruth) -> dict[str, Any]:
    """The fractions of true free area taken for obstacle and of true obstacle area taken for free."""
    true_free = ~truth.occupied
    map_obst = seg != 0
    true_int = truth.labels > 0
    return {
        "free_as_obstacle_fraction": float(map_obst[true_free].mean()) if true_free.any() else math.nan,
        "obstacle_as_free_fraction": float((seg[true_int] == 0).mean()) if true_int.any() else math.nan,
    }


def _nees(log: RobotLog | None) -> float | None:
    """Mean NEES of `log`, None without a log with true positions (or a non-finite NEES)."""
    if log is None or not log.has_truth:
        return None
    v = log.nees()
    return None if not math.isfinite(v) else float(v)


def _iou(truth: GroundTruth, seg: np.ndarray) -> tuple[float, ...]:
    """Per true obstacle, the IoU with its best-matching segmented obstacle (0 without overlap)."""
    n = truth.n_obstacles
    if n == 0:
        return ()
    t = truth.labels.ravel()
    s = np.where(seg > 0, seg, 0).ravel()
    m = int(s.max()) if s.size else 0
    t_size = np.bincount(np.where(t > 0, t, 0), minlength=n + 1)
    s_size = np.bincount(s, minlength=m + 1)
    both = (t > 0) & (s > 0)
    if not both.any():
        return tuple(0.0 for _ in range(n))
    pair = t[both].astype(np.int64) * (m + 1) + s[both]
    keys, inter = np.unique(pair, return_counts=True)
    ti, sj = keys // (m + 1), keys % (m + 1)
    iou = inter / (t_size[ti] + s_size[sj] - inter)
    best = np.zeros(n + 1)
    np.maximum.at(best, ti, iou)
    return tuple(float(v) for v in best[1:])


def _loops(agvd: np.ndarray, truth: GroundTruth) -> tuple[tuple[int, ...], bool]:
    """Per hole of the AGVD, the number of true obstacles in it; and whether they match 1:1."""
    holes, n_holes = interior_components(~agvd)
    both = (holes > 0) & (truth.labels > 0)
    pairs = np.unique(np.stack([holes[both], truth.labels[both]]), axis=1) if both.any() else np.zeros((2, 0), int)
    per_hole = np.bincount(pairs[0], minlength=n_holes + 1)[1:]
    per_obstacle = np.bincount(pairs[1], minlength=truth.n_obstacles + 1)[1:]
    ok = bool((per_hole == 1).all() and (per_obstacle == 1).all())
    return tuple(int(v) for v in per_hole), ok


def _free_regions_with(mask: np.ndarray, truth: GroundTruth) -> int:
    """Number of 8-connected components of the true free space that hold AGVD cells."""
    regions, _ = ndimage.label(~truth.occupied, structure=SQUARE)
    return int(np.count_nonzero(np.unique(regions[mask])))


def _neighbour_pairs(free: np.ndarray, sites: np.ndarray) -> Iterator[tuple[tuple[np.ndarray, np.ndarray],
                                                                             tuple[np.ndarray, np.ndarray]]]:
    """Yield index pairs ``(a, b)`` of 4-adjacent free cells with different sites (per axis)."""
    # vertical neighbours (iy, iy+1) and horizontal neighbours (ix, ix+1)
    for axis in (0, 1):
        lo: list[slice] = [slice(None), slice(None)]
        hi: list[slice] = [slice(None), slice(None)]
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        lo_t, hi_t = tuple(lo), tuple(hi)
        diff = free[lo_t] & free[hi_t] & (sites[lo_t] != sites[hi_t])
        yy, xx = np.nonzero(diff)
        if axis == 0:
            yield (yy, xx), (yy + 1, xx)
        else:
            yield (yy, xx), (yy, xx + 1)


def _passages(truth: GroundTruth, mask: np.ndarray) -> tuple[Passage, ...]:
    """Narrowest stretch of the true GVD per pair of sites (not two walls), narrowest first."""
    free = ~truth.occupied
    h = truth.grid.resolution
    a_list, b_list = [], []
    for (ay, ax), (by, bx) in _neighbour_pairs(free, truth.sites):
        a_list.append(np.ravel_multi_index((ay, ax), free.shape))
        b_list.append(np.ravel_multi_index((by, bx), free.shape))
    if not a_list:
        return ()
    agvd_dist = ndimage.distance_transform_edt(~mask, sampling=h) if mask.any() else np.full(mask.shape, np.inf)
    a = np.concatenate(a_list)
    b = np.concatenate(b_list)
    clr = truth.clearance.ravel()
    dist = agvd_dist.ravel()
    sa, sb = truth.sites.ravel()[a], truth.sites.ravel()[b]
    lo, hi = np.minimum(sa, sb), np.maximum(sa, sb)
    keep = hi > 0  # at least one obstacle
    out = []
    for key in np.unique(np.stack([lo[keep], hi[keep]]), axis=1).T:
        sel = keep & (lo == key[0]) & (hi == key[1])
        ca, cb = a[sel], b[sel]
        width = clr[ca] + clr[cb]
        wmin = float(width.min())
        throat = np.unique(np.concatenate([ca[width <= wmin + 2 * h], cb[width <= wmin + 2 * h]]))
        crossed = bool((dist[throat] <= clr[throat] + 1e-9 * h).all())
        out.append(Passage((int(key[0]), int(key[1])), wmin, crossed))
    out.sort(key=lambda p: (p.width_m, p.sites))
    return tuple(out)
