"""The three-state segmentation from significant H1 features: :func:`segment_features`.

Phases (each a plain function of explicit data, see :mod:`~swarmtopo.segmentation._cores` and
:mod:`~swarmtopo.segmentation._grow`):

1. :func:`~._cores.feature_cores`: the core of each significant feature at its mid-life level;
2. :func:`~._cores.wall_cores`: the low-probability regions attached to the grid boundary;
3. :func:`explored`: the explored test on each core's outer ring;
4. :func:`~._grow.grow_to_edge`: growth of the explored cores to the edge level of the smoothed
   score that best explains its blur;
5. :func:`assemble`: labels, boundaries, the three-state map and the unknown regions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .._digital import CROSS
from .._validate import check_array, check_int, check_number
from ..errors import ParameterError
from ..grid import Grid
from ..topology import TopologyParams, filtration_values
from ._cores import Cores, FeatureLike, feature_cores, wall_cores
from ._grow import grow_to_edge, nearest_core, ring_stats
from ._model import OBSTACLE, UNKNOWN, WALL, Segmentation, UnknownRegion
from ._threshold import obstacle_boundary

__all__ = ["assemble", "explored", "extra_cores", "segment_features", "smoothed_score", "uncertain_cells", "unknown_regions"]

#: Ring width ``D = max(RING_CELLS h, RING_SIGMAS sigma_eff)`` of the explored test.
RING_CELLS = 2.0
RING_SIGMAS = 2.0
#: Growth reach, in ``sigma_eff``.
REACH_SIGMAS = 3.0
#: ``lam_ring`` is this quantile of the smoothed score on the ring (None: the ring's mean; see
#: :mod:`~swarmtopo.segmentation._grow`).
RING_QUANTILE: float | None = 0.9
#: The score is smoothed by a Gaussian of this many ``sigma_eff`` before the growth.
SMOOTH_SIGMAS: float = 0.5
#: The blur of the smoothed score in ``sigma_eff``: the records' blur ``sigma_eff`` and the
#: smoothing add in quadrature.
BLUR_SMOOTHED: float = math.sqrt(1.0 + SMOOTH_SIGMAS ** 2)
#: At most this many growth passes (:func:`~swarmtopo.segmentation._grow.grow_to_edge`).
GROW_PASSES = 3


def segment_features(p_free: np.ndarray, features: Sequence[FeatureLike], *, score: np.ndarray,
                     coverage: np.ndarray, sigma_eff_m: float, grid: Grid, level: float = 0.99,
                     delta_min: float = TopologyParams.delta_min, delta_max: float = TopologyParams.delta_max,
                     uncertain: Sequence[int] | None = None, candidates: Sequence[int] = (),
                     shape_sigma_m: float | None = None) -> Segmentation:
    """Segment the obstacles of the significant H1 features, with walls and unknown space.

    Parameters
    ----------
    p_free : (ny, nx) ndarray of float64
        Probability that each cell is free, in [0, 1] (the map the features were computed on).
    features : sequence of FeatureLike
        The H1 features (:func:`swarmtopo.topology.significant_features`); only the significant
        ones can become obstacles.
    score : (ny, nx) ndarray of float64, keyword-only
        The Eq. 2 score (before rescaling and clipping), ``>= 0``.
    coverage : (ny, nx) ndarray of float64, keyword-only
        Coverage in [0, 1] (:func:`swarmtopo.probability.coverage_map`).
    sigma_eff_m : float, keyword-only
        The positional blur of the map ``sigma_eff``, metres (``> 0``).
    grid : Grid, keyword-only
        The grid of every array.
    level : float, keyword-only
        Confidence level in (0, 1) (default 0.99): a core is explored when the mean coverage of
        its outer ring is at least `level`, and a cell with coverage below it is unknown.
    delta_min, delta_max : float, keyword-only
        The filtration range of the features.
    uncertain : sequence of int, optional, keyword-only
        Indices of features that are not significant but not clearly noise either: their
        regions (found as for a significant feature) become unknown instead of free, so the
        roadmap keeps out of them. Default (None): the non-significant *arrows*, the pockets no
        record reached (they never enter the filtration) whose enclosing loop closes too late to
        count them; ``()`` for none.
    candidates : sequence of int, keyword-only
        Indices of explored candidate holes that are not significant (not counted) but may be
        obstacles (for the evidence build, every feature with ``q > Q_MIN`` that is neither
        significant nor a default `uncertain` arrow). Their regions are found and grown exactly
        as an obstacle's, then become unknown (``state`` 2, ``labels`` 0) and ``candidates``:
        the roadmap keeps out of every hole that has a chance of being an obstacle. Unlike the
        unknown space they are explored (``explored_state`` gives them back as free) and are
        left out of ``unknown_regions``: their doubt is in the count's distribution already.
        Default ``()``.
    shape_sigma_m : float, optional, keyword-only
        The blur of the true edges in the score, metres (``> 0``): for the evidence build the
        records' own ``sqrt(2) sigma`` (:func:`~swarmtopo.probability.blur_sigma` of the log),
        smaller than `sigma_eff_m` when that is the blur of path segments. When given, a
        second growth fits each region's edge with this blur (and the same smoothing), and its
        result, within the grown region of the same label, is ``Segmentation.estimate``: the
        best estimate of each obstacle's shape, while ``labels`` stay the keep-out shapes the
        roadmap is built on (see Notes, 5). Default None: ``estimate`` is ``labels``.

    Returns
    -------
    Segmentation
        ``labels`` ``1..N`` the grown obstacles of the explored significant features (numbered
        by lowest flat index, ``feature_index`` naming each one's feature), -1 the explored wall
        regions, ``state`` 0/1/2, ``unknown_regions``, ``core`` the obstacles before growth,
        ``estimate`` the best-estimate shapes and ``alpha = 1 - w``, the wall threshold, and
        ``candidates`` the grown candidate holes.

    Raises
    ------
    ParameterError
        Arrays of the wrong shape or values, a feature with a death cell outside the grid, or a
        bad option.

    Notes
    -----
    1. *Cores.* The region of significant feature ``f`` is the 4-component holding its death
       cell of the cells with filtration value above the mid-life level
       ``(birth_f + death_f) / 2`` (raised past any other significant feature nested in it).
       The wall regions are the 4-components of ``{value > w}``, ``w = delta_max`` (the cells
       that never enter the filtration), that touch the grid boundary.
    2. *Explored test.* The outer ring of a region is the cells outside it within
       ``D = max(2 h, 2 sigma_eff)``. The region is an obstacle (or a wall) iff the ring's mean
       coverage is at least `level` and (for a feature) it does not touch the grid boundary;
       otherwise its cells are unknown: explored free space must enclose an obstacle.
    3. *Growth.* ``lam_ring`` is the level of the smoothed score (the score smoothed by a
       Gaussian of ``sigma_eff / 2``) on the ring, its 90th percentile (the ring's inner cells
       lie in the blur of the edge); within ``3 sigma_eff`` the region takes the cells connected
       to it below the threshold whose level set, blurred, best explains the smoothed score
       (least squares; ``lam_ring / 2``, the half-maximum edge of a blurred step, for a straight
       edge; see :func:`~._grow.fit_thresholds`). The growth is repeated (at most 3 passes) with
       ``lam_ring`` read on the ring of the grown region.
    4. *State.* 1 on obstacles and walls, 2 on the other cells whose coverage is below `level`,
       on unexplored regions, on the regions of `uncertain` features and on the grown
       `candidates`, 0 elsewhere. (On
       dev seeds 0-4 of the paper's experiment, 4 robots x 800 s, the regions of non-significant
       arrows are where 29-42 AGVD cells entered a true obstacle; blocked as unknown, none do;
       on ``square-3`` with 50 robots x 160 s there are none. On the regime experiment's dev
       seeds 0-99, blocking the grown candidate holes of ``q >= 0.1`` as well cut the roadmap cells
       inside true obstacles from 719 to 449 and the planned-path points inside them from 32,736
       to 19,468.)
    5. *Two shapes.* The keep-out shape (``labels``) is fitted with the blur `sigma_eff_m`, for
       path segments ``sigma_eff^2 = 2 sigma^2 + d^2 / 12`` with ``d`` the step: the segment's spread along
       the path counted as blur across the edge, the worst orientation. But a segment's spread
       follows the robot's path (its true positions between the two records), so against the
       true edge the score is blurred only by the records' error and their kernel,
       ``2 sigma^2`` (`shape_sigma_m`). A fit with the larger blur explains the soft edge with
       a larger shape: on the regime sweep's development seeds 9000-9199 (36 paper-like runs
       whose count was right, 145 obstacles) the keep-out shapes cover 94 % of the true cells
       with 79 % precision. The roadmap keeps this margin; the ``estimate`` drops it.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> yy, xx = np.mgrid[0:40, 0:40]
    >>> disc = ((yy - 20) ** 2 + (xx - 20) ** 2 <= 36).astype(float)
    >>> p = 1.0 - ndimage.gaussian_filter(disc, 2.0)
    >>> hole = SimpleNamespace(birth=0.1, death_clipped=0.9, death_cell=(20, 20), significant=True)
    >>> seg = segment_features(p, [hole], score=p, coverage=np.ones_like(p), sigma_eff_m=0.02,
    ...                        grid=Grid(0.01, (0.0, 0.0), (40, 40)))
    >>> seg.n_obstacles, seg.feature_index, sorted(np.unique(seg.state).tolist())
    (1, (0,), [0, 1])
    """
    values, sc, cov, sigma, lv = _check(p_free, score, coverage, sigma_eff_m, grid, level, delta_min, delta_max)
    shape_sigma = None if shape_sigma_m is None else check_number(shape_sigma_m, "shape_sigma_m", low=0.0,
                                                                  low_open=True)
    feats = _check_features(features, grid)
    h = grid.resolution
    smooth = smoothed_score(sc, SMOOTH_SIGMAS * sigma / h)
    w = float(delta_max)
    cores = feature_cores(values, feats)
    if uncertain is None:
        uncertain = [j for j, f in enumerate(feats) if not f.significant and float(f.death_clipped) >= delta_max]
    doubt = uncertain_cells(values, feats, uncertain, cores)
    cands = extra_cores(values, feats, candidates, "candidates", (cores.ids != 0) | doubt)
    walls = wall_cores(values, w, (cores.ids != 0) | doubt | (cands.ids != 0))
    ring = max(RING_CELLS, RING_SIGMAS * sigma / h)
    ok_f, lam_f = explored(cores, cov, smooth, ring, lv, interior=True)
    ok_w, lam_w = explored(walls, cov, smooth, ring, lv, interior=False)
    ok_c, lam_c = explored(cands, cov, smooth, ring, lv, interior=True)
    n_f, n_w = int(ok_f.sum()), int(ok_w.sum())
    growing = _keep(cores.ids, ok_f) + _keep(walls.ids, ok_w, offset=n_f) + _keep(cands.ids, ok_c, offset=n_f + n_w)
    avoid = (np.concatenate([[False], ~ok_f])[cores.ids] | np.concatenate([[False], ~ok_w])[walls.ids]
             | np.concatenate([[False], ~ok_c])[cands.ids] | doubt)
    lam = np.concatenate([lam_f[ok_f], lam_w[ok_w], lam_c[ok_c]])
    index = np.arange(lam.size)

    ids = growing.astype(np.int32)
    near = nearest_core(ids) if (ids != 0).any() else None  # shared by both growths

    def grown_with(blur_m: float) -> np.ndarray:
        """The regions grown with the fit's blur `blur_m` (the smoothed score's, metres)."""
        return grow_to_edge(ids, lam, cov, smooth, ring_cells=ring, quantile=RING_QUANTILE,
                            reach_cells=REACH_SIGMAS * sigma / h, avoid=avoid,
                            interior=(index < n_f) | (index >= n_f + n_w), iterations=GROW_PASSES,
                            sigma_cells=blur_m / h, nearest=near)

    grown = grown_with(BLUR_SMOOTHED * sigma)
    # the records' blur and the smoothing add in quadrature
    estimate = None if shape_sigma is None else grown_with(math.hypot(shape_sigma, SMOOTH_SIGMAS * sigma))
    owners = np.asarray(cores.owner, dtype=np.int64)[ok_f]
    held = grown > n_f + n_w
    grown = np.where(held, 0, grown)
    if estimate is not None:
        estimate = np.where(estimate == grown, grown, 0)
    return assemble(grown, np.where(growing > n_f + n_w, 0, growing), owners, avoid, cov, lv, grid, alpha=1.0 - w,
                    candidates=held, estimate=estimate)


@dataclass(frozen=True)
class _Marked:
    birth: float
    death_clipped: float
    death_cell: tuple[int, int]
    significant: bool


def extra_cores(values: np.ndarray, features: Sequence[FeatureLike], chosen: Sequence[int], name: str,
                taken: np.ndarray) -> Cores:
    """The cores, found as for significant features, of the `chosen` non-significant features
    that neither meet nor 4-touch the `taken` cells (the significant features' cores).

    Parameters
    ----------
    values : (ny, nx) ndarray of float64
        Filtration values.
    features : sequence of FeatureLike
    chosen : sequence of int
        Feature indices (checked, named `name` in errors); significant ones get no extra core.
    name : str
    taken : (ny, nx) ndarray of bool

    Returns
    -------
    Cores
        Numbered in the order of the features; ``owner`` the feature of each.
    """
    n = len(features)
    picked = {check_int(j, name, low=0, high=n - 1) for j in chosen} if n else set()
    if not picked:
        return Cores(np.zeros(values.shape, dtype=np.int32), (), ())
    marked = [_Marked(float(f.birth), float(f.death_clipped), (int(f.death_cell[0]), int(f.death_cell[1])),
                      j in picked and not bool(f.significant)) for j, f in enumerate(features)]
    extra = feature_cores(values, marked)
    near = ndimage.binary_dilation(taken, structure=CROSS)
    keep = np.bincount(extra.ids[near], minlength=extra.n + 1)[1:] == 0
    return Cores(_keep(extra.ids, keep), tuple(o for o, k in zip(extra.owner, keep) if k),
                 tuple(v for v, k in zip(extra.levels, keep) if k))


def uncertain_cells(values: np.ndarray, features: Sequence[FeatureLike], uncertain: Sequence[int], cores: Cores
                    ) -> np.ndarray:
    """(ny, nx) bool: the regions of the `uncertain` features that neither meet nor 4-touch a core."""
    out: np.ndarray = extra_cores(values, features, uncertain, "uncertain", cores.ids != 0).ids != 0
    return out


def _keep(ids: np.ndarray, ok: np.ndarray, offset: int = 0) -> np.ndarray:
    """Renumber `ids` so that the cores with ``ok`` become ``offset + 1..`` in order, the others 0."""
    lut = np.zeros(ok.size + 1, dtype=np.int64)
    lut[1:][ok] = offset + np.arange(1, int(ok.sum()) + 1)
    out: np.ndarray = lut[ids]
    return out


def smoothed_score(score: np.ndarray, sigma_cells: float) -> np.ndarray:
    """The score smoothed by a Gaussian of `sigma_cells` cells (``mode="nearest"``).

    It takes the record noise off and leaves the half-maximum of a straight blurred edge where
    it was (a symmetric blur of a blurred step still crosses half its height at the step).
    """
    out: np.ndarray = ndimage.gaussian_filter(np.asarray(score, dtype=np.float64), sigma=sigma_cells,
                                              mode="nearest")
    return out


def explored(cores: Cores, coverage: np.ndarray, smooth: np.ndarray, ring_cells: float, level: float, *,
             interior: bool) -> tuple[np.ndarray, np.ndarray]:
    """Phase 3: which cores explored free space encloses, and each core's ``lam_ring``.

    Returns
    -------
    ok : (n,) ndarray of bool
        Ring mean coverage ``>= level`` (and, with `interior`, the core does not touch the grid
        border).
    lam : (n,) ndarray of float64
        ``lam_ring``: the :data:`RING_QUANTILE` quantile of the smoothed score on the ring.
    """
    if cores.n == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    means = ring_stats(cores.ids, coverage, smooth, ring_cells, RING_QUANTILE)
    ok = np.nan_to_num(means[:, 0], nan=-1.0) >= level
    if interior:
        ids = cores.ids
        border = np.unique(np.concatenate([ids[0], ids[-1], ids[:, 0], ids[:, -1]]))
        ok[border[border > 0] - 1] = False
    return ok, np.nan_to_num(means[:, 1], nan=0.0)


def assemble(grown: np.ndarray, core: np.ndarray, owners: np.ndarray, unexplored: np.ndarray, coverage: np.ndarray,
             level: float, grid: Grid, *, alpha: float, candidates: np.ndarray | None = None,
             estimate: np.ndarray | None = None) -> Segmentation:
    """Phase 5: the :class:`Segmentation` of the grown regions.

    Parameters
    ----------
    grown, core : (ny, nx) ndarray of int
        Regions ``1..n_f`` (features, ``owners[k - 1]`` the feature index of region ``k``) then
        ``n_f + 1..`` (walls), after and before growth.
    owners : (n_f,) ndarray of int64
    unexplored : (ny, nx) ndarray of bool
        The cells of unexplored regions.
    coverage : (ny, nx) ndarray of float64
    level : float
    grid : Grid
    alpha : float
    candidates : (ny, nx) ndarray of bool, optional
        The grown candidate holes (not in `grown`): unknown in ``state``, left out of the unknown
        regions.
    estimate : (ny, nx) ndarray of int, optional
        The best-estimate regions, numbered as `grown` and within it (``estimate`` of the
        result; default: `grown`).
    """
    n_f = int(owners.size)
    held = np.zeros(grown.shape, dtype=bool) if candidates is None else np.asarray(candidates, dtype=bool)
    firsts = np.full(n_f, np.iinfo(np.int64).max, dtype=np.int64)
    flat = np.flatnonzero((grown > 0) & (grown <= n_f))
    np.minimum.at(firsts, grown.ravel()[flat] - 1, flat)
    order = np.argsort(firsts, kind="stable")
    lut = np.full(int(max(grown.max(initial=0), n_f)) + 1, WALL, dtype=np.int32)
    lut[0] = 0
    lut[1 + order] = np.arange(1, n_f + 1, dtype=np.int32)
    labels = lut[grown]
    core_labels = lut[np.asarray(core)]
    core_labels[core_labels == WALL] = 0
    held = held & (labels == 0)
    unknown = (labels == 0) & (unexplored | (coverage < level))
    state = np.where(labels != 0, OBSTACLE, np.where(unknown | held, UNKNOWN, 0)).astype(np.int8)
    boundary = np.where(obstacle_boundary(labels != 0), labels, 0).astype(np.int32)
    regions, region_labels = unknown_regions(unknown, coverage, grid)
    held = held & ~unknown
    best = labels if estimate is None else lut[np.asarray(estimate)]
    for a in (labels, boundary, state, region_labels, core_labels, held, best):
        a.setflags(write=False)
    return Segmentation(labels=labels, boundary=boundary, n_obstacles=n_f, alpha=float(alpha), state=state,
                        feature_index=tuple(int(owners[i]) for i in order), unknown_regions=regions,
                        unknown_labels=region_labels, core=core_labels, candidates=held, estimate=best)


def unknown_regions(unknown: np.ndarray, coverage: np.ndarray, grid: Grid
                    ) -> tuple[tuple[UnknownRegion, ...], np.ndarray]:
    """The 4-connected regions of `unknown`, numbered by lowest flat index, and their label array."""
    comp, n = ndimage.label(unknown, structure=CROSS)
    comp = comp.astype(np.int32)
    if n == 0:
        return (), comp
    h = grid.resolution
    counts = np.bincount(comp.ravel(), minlength=n + 1)[1:]
    sums = np.bincount(comp.ravel(), weights=coverage.ravel(), minlength=n + 1)[1:]
    xe, ye = grid.x_edges, grid.y_edges
    out = []
    for k, sl in enumerate(ndimage.find_objects(comp), start=1):
        assert sl is not None  # ndimage.label numbers 1..n without gaps
        bbox = (float(xe[sl[1].start]), float(xe[sl[1].stop]), float(ye[sl[0].start]), float(ye[sl[0].stop]))
        out.append(UnknownRegion(label=k, bbox=bbox, area_m2=float(counts[k - 1]) * h * h,
                                 mean_coverage=float(sums[k - 1] / counts[k - 1])))
    return tuple(out), comp


# --------------------------------------------------------------------------- checks


def _check(p_free: np.ndarray, score: np.ndarray, coverage: np.ndarray, sigma_eff_m: float, grid: Grid,
           level: float, delta_min: float, delta_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid: expected a swarmtopo.grid.Grid, got {type(grid).__name__}")
    params = TopologyParams(delta_min=delta_min, delta_max=delta_max)  # checks the range
    values = filtration_values(p_free, delta_min=params.delta_min, delta_max=params.delta_max)
    if values.shape != grid.shape:
        raise ParameterError(f"p_free: expected shape {grid.shape} (the grid), got {values.shape}")
    sc = check_array(score, "score", shape=grid.shape, dtype=np.float64, finite=True)
    if sc.size and sc.min() < 0:
        raise ParameterError(f"score: expected values >= 0, got min {float(sc.min())!r}")
    cov = check_array(coverage, "coverage", shape=grid.shape, dtype=np.float64, finite=True)
    if cov.size and (cov.min() < 0 or cov.max() > 1):
        raise ParameterError(f"coverage: expected values in [0, 1], got [{float(cov.min())!r}, {float(cov.max())!r}]")
    sigma = check_number(sigma_eff_m, "sigma_eff_m", low=0.0, low_open=True)
    lv = check_number(level, "level", low=0.0, high=1.0, low_open=True, high_open=True)
    return values, sc, cov, sigma, lv


def _check_features(features: Sequence[FeatureLike], grid: Grid) -> Sequence[FeatureLike]:
    ny, nx = grid.shape
    out = list(features)
    for j, f in enumerate(out):
        try:
            iy, ix = (int(v) for v in f.death_cell)
            b, d = float(f.birth), float(f.death_clipped)
        except (AttributeError, TypeError, ValueError) as err:
            raise ParameterError(f"features[{j}]: expected a feature with birth, death_clipped, death_cell "
                                 f"(iy, ix) and significant, got {f!r}") from err
        if not (0 <= iy < ny and 0 <= ix < nx):
            raise ParameterError(f"features[{j}]: expected a death cell inside the grid {grid.shape}, got ({iy}, {ix})")
        if not (math.isfinite(b) and math.isfinite(d) and b <= d):
            raise ParameterError(f"features[{j}]: expected finite birth <= death_clipped, got {b!r}, {d!r}")
    return out
