"""The bootstrap over robots: the spread of ``p_free`` and of every H1 feature's persistence.

The Eq. 2 score is a sum over robots, so resampling robots (Efron's bootstrap; for persistence
diagrams, Fasy et al. 2014, "Confidence sets for persistence diagrams") costs a weighted sum of
the per-group tiles of :func:`~swarmtopo.probability.robot_score_tiles` per resample. Each
resample ``b`` draws multinomial group weights ``w ~ Mult(G, 1/G)``, forms ``s* = w @ tiles``,
rescales it exactly as the build did into ``p*`` and computes its located barcode.

The bootstrap is used only for *spreads*. A resample holds about 63 % distinct robots and so has
more noise holes than the data: resample counts and resample mean persistences are biased and
are never used.

- ``sigma_p``: the median, over the cells with ``p_free >= 0.5`` (well visited, free), of the
  per-cell standard deviation of ``p*`` over the resamples (Welford's update, no (B, ny, nx)
  stack). With no such cell or fewer than two groups there is no spread to measure and
  ``sigma_p = 0.5`` (above any standard deviation of ``p_free``, so no feature is significant).
- ``tau_f``: for every H1 feature ``f`` of the data, the robust spread (half the 16-84 % range)
  over the resamples of the persistence of its match in the resample: for the 24 most persistent features, the most
  persistent resample bar that dies inside ``f``'s mid-life hole region (the cells above
  ``(birth + death) / 2`` around its death cell: a large hole's last cell can be anywhere in it);
  for the others the bar whose death cell is nearest to ``f``'s (Euclidean, in cells) within
  ``R = max(3, 3 sigma_eff / h)`` cells; 0 when there is none; at least ``sigma_p / 4``.
- ``q_f`` for a significant feature (persistence above its threshold: ``pi* = z sqrt(2) sigma_p``
  for an arrow, at least 4.5 ``sigma_p`` for a finite bar; :func:`~swarmtopo.topology.feature_threshold`)
  is the larger of ``Phi((persistence_f - threshold_f) / tau_f)``, the probability that a
  replicate deployment would again lift it above the threshold, and ``exp(-exp(-(x - mu) / beta))``
  (below), the probability that the largest noise hole stays below its persistence ``x``: that it
  is not noise. The first alone answers whether the count would be repeated, not whether the
  obstacle is real: a real obstacle just above the threshold gets 0.5 however far above the noise
  it stands. On the regime sweep's development seeds 0-99, 12 of the 18 runs at paper-like
  coverage whose count was right were uncertain, most of them for counted obstacles with ``q``
  of 0.54-0.9; and no run of those seeds or of held-out seeds 7000-7199 (300 runs) counted too
  many obstacles, so a counted feature's doubt lay in its repetition, not in its reality.
- The features below the threshold are noise holes, hundreds of them: what can change the count
  is the largest of them crossing ``pi*`` in a replicate, not any one of them. Their upper tail is
  modelled as the maximum of many light-tailed values (Gumbel domain of attraction): with
  ``x_(1) >= x_(2) >= ...`` their persistences, the scale is estimated from the top ``k``
  spacings, ``beta = mean(x_(i) - x_(k+1), i <= k)``, the location ``mu = x_(k+1) + beta ln k``
  (so that ``k`` of them lie above ``x_(k+1)`` on average), and the number of noise features
  above ``pi*`` is Poisson with mean ``Lambda = exp(-(pi* - mu) / beta)``. ``Lambda`` is spread
  over the top ``k`` noise features in proportion to ``exp(x_(i) / beta)`` and each gets
  ``q_i = min(1/2, that share)``; the other noise features get 0. Their Poisson-binomial then
  adds about ``Poisson(Lambda)`` spurious obstacles to the count distribution. A feature below
  the threshold but above the tail's 95th percentile ``mu + 3 beta`` (fitted without the top
  value) stands out of the noise: a real obstacle that the blur has made faint. The noise model
  does not explain it, so it is taken for real with the probability ``1 - P(max noise >= x) =
  exp(-exp(-(x - mu) / beta))`` that the largest noise hole stays below its persistence ``x``
  (at least 0.95 there), or ``Phi((persistence - pi*) / tau)`` when that is larger. It is not
  counted (it is below the threshold), so the count that leaves it out becomes unlikely and the
  verdict says so and where. On development seeds 0-99 of the regime sweep, two of the three
  runs that were confident and one obstacle short had their missed obstacle as such an outlier
  (3.3 and 2.8 ``sigma_p``, against noise holes below 1.5 ``sigma_p``).

Standard deviations are population ones (divided by ``B``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree
from scipy.special import ndtr

from .._digital import CROSS
from .._validate import check_array, check_int, check_number
from ..errors import ParameterError
from ..probability import ProbabilityParams, ScoreTiles, rescale_score
from ..topology import (
    Barcode,
    Feature,
    feature_threshold,
    filtration_values,
    h1_death_cells,
    significance_threshold,
    significant_features,
)
from ._params import ConfidenceParams

__all__ = ["Q_MIN", "SIGMA_P_NONE", "FeatureBootstrap", "bootstrap_features", "detection_probability",
           "noise_exceedance", "noise_tail"]

#: ``sigma_p`` when the bootstrap cannot measure a spread (no well-visited cell, or one group).
SIGMA_P_NONE: float = 0.5
_K_NEAR = 32  # nearest resample bars examined per feature (ties within the radius)
_K_TAIL = 10  # top noise features that estimate the Gumbel tail
_K_REGION = 24  # most persistent features matched by their mid-life region instead of their death cell
#: Features with ``q <= Q_MIN`` are negligible candidates (left out of the count distribution).
Q_MIN: float = 1e-3


@dataclass(frozen=True, eq=False)
class FeatureBootstrap:
    """The bootstrap's spreads and every H1 feature's probability of being a real obstacle.

    Attributes
    ----------
    features : tuple of Feature
        The H1 features of the data's barcode (:func:`~swarmtopo.topology.significant_features`
        with this `sigma_p`), in the barcode's order.
    sigma_p : float
        Bootstrap standard deviation of ``p_free`` over well-visited free cells.
    pi_star : float
        The significance threshold ``z sqrt(2) sigma_p`` on persistence (``delta`` units).
    tau : numpy.ndarray
        (n_features,) float64 bootstrap standard deviation of each feature's persistence
        (at least ``sigma_p / 4``). Read-only.
    q : numpy.ndarray
        (n_features,) float64: ``Phi((persistence - pi*) / tau)`` for the significant features,
        the noise-tail share (:func:`noise_exceedance`) for the others. Read-only.
    p_sd : numpy.ndarray
        (ny, nx) float64 per-cell bootstrap standard deviation of ``p_free``. Read-only.
    n_bootstrap : int
        Number of resamples ``B``.
    match_radius : float
        ``R``, cells, within which a resample bar is matched to a feature by its death cell.
    """

    features: tuple[Feature, ...]
    sigma_p: float
    pi_star: float
    tau: np.ndarray
    q: np.ndarray
    p_sd: np.ndarray
    n_bootstrap: int
    match_radius: float

    def candidates(self) -> tuple[int, ...]:
        """Indices of the features with ``q > Q_MIN`` (those that can change the count)."""
        return tuple(int(i) for i in np.flatnonzero(self.q > Q_MIN))


def detection_probability(persistence: np.ndarray, *, pi_star: float, tau: np.ndarray) -> np.ndarray:
    """``q = Phi((persistence - pi*) / tau)``, elementwise (``tau > 0``).

    Examples
    --------
    >>> detection_probability(np.array([0.2, 0.4, 0.6]), pi_star=0.4, tau=np.array([0.1, 0.1, 0.1])).round(3).tolist()
    [0.023, 0.5, 0.977]
    """
    pers = np.asarray(persistence, dtype=np.float64)
    t = np.asarray(tau, dtype=np.float64)
    if np.any(~(t > 0.0)):
        raise ParameterError(f"tau: expected positive standard deviations, got minimum {float(np.min(t))!r}")
    out: np.ndarray = ndtr((pers - float(pi_star)) / t)
    return out


def noise_tail(persistence: np.ndarray) -> tuple[float, float]:
    """Gumbel location and scale ``(mu, beta)`` of the largest of the noise persistences.

    ``beta = mean(x_(i) - x_(k+1), i <= k)`` over the top ``k = min(10, m - 1)`` order statistics
    and ``mu = x_(k+1) + beta ln k``; ``(inf, 0)`` when ``m < 3`` or the top values are all equal.
    """
    x = np.sort(np.asarray(persistence, dtype=np.float64))[::-1]
    if x.size < 3:
        return math.inf, 0.0
    k = min(_K_TAIL, x.size - 1)
    beta = float(np.mean(x[:k] - x[k]))
    if beta <= 0.0:
        return math.inf, 0.0
    return float(x[k]) + beta * math.log(k), beta


def noise_exceedance(persistence: np.ndarray, *, pi_star: float) -> np.ndarray:
    """Each noise feature's share of ``Lambda``, the expected number of noise features above `pi_star`.

    Parameters
    ----------
    persistence : (m,) ndarray of float64
        Persistences of the features below the threshold (noise holes).
    pi_star : float
        The significance threshold.

    Returns
    -------
    (m,) ndarray of float64
        ``q_i`` in ``[0, 1/2]``, non-zero only for the top ``k = min(10, m - 1)`` features, summing
        to ``Lambda`` unless capped (see the module docstring); all 0 when ``m < 3``.

    Examples
    --------
    Five hundred exponential noise persistences of scale 0.03 (their maximum is near
    ``0.03 ln 500 = 0.19``) rarely reach a threshold of 0.45:

    >>> x = np.random.default_rng(0).exponential(0.03, 500)
    >>> q = noise_exceedance(x, pi_star=0.45)
    >>> int(np.count_nonzero(q)), bool(q.sum() < 0.01)
    (10, True)
    """
    x = np.asarray(persistence, dtype=np.float64)
    out = np.zeros(x.shape)
    mu, beta = noise_tail(x)
    if beta <= 0.0:
        return out
    k = min(_K_TAIL, x.size - 1)
    order = np.argsort(-x, kind="stable")[:k]
    lam = math.exp(-(float(pi_star) - mu) / beta)
    w = np.exp((x[order] - x[order[0]]) / beta)
    out[order] = np.minimum(0.5, lam * w / w.sum())
    return out


def _feature_q(pers: np.ndarray, significant: np.ndarray, thresholds: np.ndarray, tau: np.ndarray,
               noise_threshold: float) -> np.ndarray:
    """``q`` of every feature: the larger of the measurement model and "not noise" above its
    threshold (the noise tail of all the features below it), the noise tail below.

    `thresholds` holds each feature's own threshold (:func:`~swarmtopo.topology.feature_threshold`);
    the noise features' tail is measured against `noise_threshold`, the finite-bar threshold. A
    feature below its threshold that stands out of the noise tail (above the 95th percentile
    ``mu + 3 beta`` of the tail fitted without the top value) may be a faint real obstacle: it keeps
    its own measurement-model probability when that is larger.
    """
    q: np.ndarray = ndtr((pers - thresholds) / tau)
    noise = ~significant
    mu_all, beta_all = noise_tail(pers[noise])
    if beta_all > 0.0:  # a counted feature is real unless the largest noise hole reaches it
        with np.errstate(over="ignore", invalid="ignore"):
            real = np.exp(-np.exp(-(pers[significant] - mu_all) / beta_all))
        q[significant] = np.maximum(q[significant], real)
    tail = noise_exceedance(pers[noise], pi_star=noise_threshold)
    below = np.sort(pers[noise])[::-1]
    mu, beta = noise_tail(below[1:])  # the tail without its top value, which may be the outlier
    x = pers[noise]
    outlier = x > mu + 3.0 * beta
    # 1 - P(the largest noise hole reaches x): the noise model does not explain an outlier, so it
    # is taken for real with that probability (a count that leaves it out is then unlikely)
    with np.errstate(over="ignore", invalid="ignore"):
        unexplained = np.exp(-np.exp(-(x - mu) / beta)) if beta > 0.0 else np.zeros(x.shape)
    q[noise] = np.where(outlier, np.maximum.reduce([tail, q[noise], unexplained]), tail)
    return q


def _check_inputs(tiles: ScoreTiles | np.ndarray, p_free: np.ndarray, barcode: Barcode) -> tuple[np.ndarray, np.ndarray]:
    stack = tiles.tiles if isinstance(tiles, ScoreTiles) else tiles
    t = check_array(stack, "tiles", ndim=3, dtype="float64", finite=True)
    p = check_array(p_free, "p_free", shape=t.shape[1:], dtype="float64", finite=True)
    if not isinstance(barcode, Barcode):
        raise ParameterError(f"barcode: expected a swarmtopo.topology.Barcode, got {type(barcode).__name__}")
    return np.ascontiguousarray(t), p


def _resample(tiles: np.ndarray, w: np.ndarray, barcode: Barcode, opts: ProbabilityParams
              ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """One bootstrap replicate with group weights `w`: ``p*`` and its H1 bars (death cells, persistences)."""
    s = np.tensordot(w, tiles, axes=1)
    p, _ = rescale_score(s, method=opts.rescale, C=opts.C, quantile=opts.quantile)
    return p, h1_death_cells(p, delta_min=barcode.delta_min, delta_max=barcode.delta_max)


def _replicates(tiles: np.ndarray, barcode: Barcode, opts: ProbabilityParams, cp: ConfidenceParams,
                n_threads: int) -> Iterator[tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]]:
    """The B replicates in order. The weights are drawn first, in order, from one generator, so the
    replicates (and everything computed from them) do not depend on `n_threads`."""
    G = tiles.shape[0]
    rng = np.random.default_rng(cp.seed)
    weights = [rng.multinomial(G, np.full(G, 1.0 / G)).astype(np.float64) for _ in range(cp.n_bootstrap)]
    if n_threads == 1:
        for w in weights:
            yield _resample(tiles, w, barcode, opts)
        return
    with ThreadPoolExecutor(max_workers=n_threads) as pool:  # numpy releases the GIL; cripser 0.0.37 holds it (measured)
        for start in range(0, len(weights), 2 * n_threads):  # bounded memory: 2 replicates per thread
            yield from pool.map(lambda w: _resample(tiles, w, barcode, opts), weights[start:start + 2 * n_threads])


def _matched_persistence(cells: np.ndarray, bars: tuple[np.ndarray, np.ndarray], radius: float) -> np.ndarray:
    """Persistence of the resample bar whose death cell is nearest to each of `cells` (0 beyond `radius`).

    Ties in distance go to the first bar in the resample barcode's order (among the
    :data:`_K_NEAR` nearest, which holds every tie that can occur within the radii used here).
    """
    rc, rp = bars
    out = np.zeros(cells.shape[0])
    if cells.shape[0] == 0 or rc.shape[0] == 0:
        return out
    k = min(_K_NEAR, rc.shape[0])
    d, j = cKDTree(rc).query(cells, k=k, distance_upper_bound=radius * (1.0 + 1e-12))
    d, j = d.reshape(cells.shape[0], k), j.reshape(cells.shape[0], k)
    found = np.isfinite(d[:, 0])
    first = np.where(d <= d[:, :1], j, rc.shape[0]).min(axis=1)  # squared integer offsets: exact ties
    out[found] = rp[first[found]]
    return out


def _regions(p_free: np.ndarray, barcode: Barcode, features: tuple[Feature, ...]) -> dict[int, np.ndarray]:
    """Mid-life hole regions of the :data:`_K_REGION` most persistent features, by feature index.

    The region of feature ``f`` is the 4-connected component, containing its death cell, of the
    cells whose filtration value exceeds ``(birth_f + death_f) / 2``: the hole half-way through its
    life, which holds wherever a resample's version of the same hole dies.
    """
    f = filtration_values(p_free, delta_min=barcode.delta_min, delta_max=barcode.delta_max)
    top = np.argsort([-ft.persistence for ft in features], kind="stable")[:_K_REGION]
    out: dict[int, np.ndarray] = {}
    for i in top.tolist():
        ft = features[i]
        lab, _ = ndimage.label(f > 0.5 * (ft.birth + ft.death_clipped), structure=CROSS)
        k = lab[ft.death_cell]
        if k:
            out[i] = lab == k
    return out


def _region_persistence(regions: dict[int, np.ndarray], bars: tuple[np.ndarray, np.ndarray]) -> dict[int, float]:
    """For each region, the largest persistence of the resample bars that die inside it (0 if none)."""
    rc, rp = bars
    cells = rc.astype(np.int64)
    out: dict[int, float] = {}
    for i, mask in regions.items():
        inside = mask[cells[:, 0], cells[:, 1]] if cells.shape[0] else np.zeros(0, dtype=bool)
        out[i] = float(rp[inside].max()) if inside.any() else 0.0
    return out


def _spreads(tiles: np.ndarray, shape: tuple[int, ...], cells: np.ndarray, barcode: Barcode, opts: ProbabilityParams,
             cp: ConfidenceParams, radius: float, n_threads: int,
             regions: dict[int, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per-cell sd of ``p*`` (ny, nx) and per-feature robust spread of the matched persistence (n,).

    The spread is half the range between the 15.9 % and 84.1 % quantiles over the ``B``
    resamples (the standard deviation for a normal sample), so the few resamples in which a
    hole's match fails (persistence 0) do not inflate it.

    With fewer than two groups every resample is the data: both spreads are zero.
    """
    B = cp.n_bootstrap
    mean, m2 = np.zeros(shape), np.zeros(shape)
    matched = np.zeros((B, cells.shape[0]))
    if tiles.shape[0] < 2:
        return m2, np.zeros(cells.shape[0])
    for b, (ps, bars) in enumerate(_replicates(tiles, barcode, opts, cp, n_threads), start=1):
        delta = ps - mean  # Welford's update of the per-cell mean and sum of squares
        mean += delta / b
        m2 += delta * (ps - mean)
        mp = _matched_persistence(cells, bars, radius)
        for i, v in _region_persistence(regions or {}, bars).items():
            mp[i] = v
        matched[b - 1] = mp
    p_sd = np.sqrt(np.maximum(m2 / B, 0.0))
    # robust spread (half the 16-84 % range): a resample where the match fails (0) is an outlier
    lo, hi = np.quantile(matched, [0.15865525393145707, 0.8413447460685429], axis=0)
    return p_sd, 0.5 * (hi - lo)


def bootstrap_features(
    tiles: ScoreTiles | np.ndarray,
    p_free: np.ndarray,
    barcode: Barcode,
    *,
    rescale: str = ProbabilityParams.rescale,
    quantile: float = ProbabilityParams.quantile,
    C: float = ProbabilityParams.C,
    sigma_eff_cells: float = 0.0,
    params: ConfidenceParams | None = None,
    n_threads: int = 1,
) -> FeatureBootstrap:
    """Bootstrap over robot groups: ``sigma_p``, ``pi*`` and each H1 feature's ``tau_f`` and ``q_f``.

    Parameters
    ----------
    tiles : ScoreTiles or array_like, shape (G, ny, nx)
        Per-group Eq. 2 scores (:func:`~swarmtopo.probability.robot_score_tiles`).
    p_free : array_like, shape (ny, nx)
        The build's free-space probability, from ``tiles.sum(0)`` rescaled with the options below.
    barcode : Barcode
        The build's barcode of `p_free`, computed with ``locations=True``; its ``delta_min`` and
        ``delta_max`` are used for every resample.
    rescale, quantile, C : keyword-only
        The build's rescaling (see :func:`~swarmtopo.probability.rescale_score`).
    sigma_eff_cells : float, keyword-only
        ``sigma_eff / h`` (:attr:`~swarmtopo.probability.Coverage.sigma_eff_m` over the
        resolution); the match radius is ``R = max(3, 3 sigma_eff_cells)`` cells. Default 0.
    params : ConfidenceParams, keyword-only
        ``n_bootstrap``, ``level`` and ``seed`` (default ``ConfidenceParams()``).
    n_threads : int, keyword-only
        Threads that compute resamples concurrently (default 1); the result does not depend on it.

    Returns
    -------
    FeatureBootstrap
        Deterministic for a given seed.

    Raises
    ------
    ParameterError
        For arrays of the wrong shape, a barcode without cells, or invalid options.
    """
    opts = ProbabilityParams(rescale=rescale, quantile=quantile, C=C)
    cp = ConfidenceParams() if params is None else params
    if not isinstance(cp, ConfidenceParams):
        raise ParameterError(f"params: expected a ConfidenceParams, got {type(cp).__name__}")
    radius = max(3.0, 3.0 * check_number(sigma_eff_cells, "sigma_eff_cells", low=0.0))
    threads = check_int(n_threads, "n_threads", low=1)
    t, p = _check_inputs(tiles, p_free, barcode)
    every = significant_features(barcode, sigma_p=0.0, level=cp.level)
    cells = np.array([f.death_cell for f in every], dtype=np.float64).reshape(-1, 2)
    p_sd, pers_sd = _spreads(t, p.shape, cells, barcode, opts, cp, radius, threads, _regions(p, barcode, every))
    good = p >= 0.5
    sigma_p = float(np.median(p_sd[good])) if good.any() and t.shape[0] >= 2 else SIGMA_P_NONE
    pi_star = significance_threshold(sigma_p, level=cp.level)
    features = significant_features(barcode, sigma_p=sigma_p, level=cp.level)
    tau = np.maximum(pers_sd, max(sigma_p / 4.0, math.ulp(1.0)))
    pers = np.array([f.persistence for f in features], dtype=np.float64)
    arrow = np.array([f.death_clipped >= barcode.delta_max for f in features], dtype=bool)
    thresholds = np.array([feature_threshold(pi_star, sigma_p, arrow=bool(a)) for a in arrow], dtype=np.float64)
    q = _feature_q(pers, np.array([f.significant for f in features], dtype=bool), thresholds, tau,
                   feature_threshold(pi_star, sigma_p, arrow=False))
    for a in (tau, q, p_sd):
        a.flags.writeable = False
    return FeatureBootstrap(features=features, sigma_p=sigma_p, pi_star=pi_star, tau=tau, q=q, p_sd=p_sd,
                            n_bootstrap=cp.n_bootstrap, match_radius=radius)
