"""Where could an obstacle that the count missed be hiding? The roadmap's hidden-obstacle scan.

:func:`~swarmtopo.confidence.detection_power` asks, for the whole map, whether an obstacle of
the smallest width would have been counted. Where it would not, the count's silence proves
nothing, and a roadmap drawn through that space may lead into an obstacle that the blur closed
(on the regime experiment's seeds 8000-8199, 38 of the 40 runs whose roadmap crossed a true
obstacle were of that kind). :func:`hidden_obstacles` marks the free cells that such an
obstacle may cover, so that the roadmap keeps out of them as it keeps out of unknown space.

The test, for each free cell ``x`` as the centre of a disc obstacle of radius ``R = w / 2``
(the most compact obstacle of width ``w``, as in the detection model):

- *Was it counted?* Around ``x`` the free level is ``s_a(x)``, the mean score over the free
  cells of the annulus ``R < |y - x| <= R_a`` with ``R_a = R + max(2 sigma_eff, 2 h)`` (the
  blur's flank). An obstacle there would have been counted with probability
  ``c(x) = counted_chance(s_a(x), g)`` (:func:`~swarmtopo.confidence.counted_chance`). Where
  ``c(x) >= confidence`` the count would have seen it, and it did not: ``x`` is cleared. This
  is the risk the verdict already accepts for the count.
- *Do the data rule it out?* Elsewhere the records must: with no robot inside the disc, the
  blur alone puts mass there. For a free density that is uniform outside the disc, the score at
  distance ``r`` from its centre is ``P(|r e + Z| > R)``, ``Z ~ N(0, sigma_eff^2 I)``, the
  survival function of the noncentral chi-square ``chi'^2_2((R / sigma_eff)^2; (r /
  sigma_eff)^2)``. Its mean over the disc divided by its mean over the annulus is the ratio
  ``rho`` that an obstacle would leave (:func:`dip_ratio`, with the grid's own disc and
  annulus). The data give ``ratio(x) = s_in(x) / s_a(x)``, ``s_in`` the mean score over the
  disc; its spread ``tau`` is read from the data (the median minus the 15.87th percentile of
  ``ratio`` over the cells tested: one standard deviation for a normal spread). The obstacle is
  ruled out when ``ratio(x) >= rho + z tau`` with ``z = Phi^-1(1 - risk)``, ``risk`` the
  roadmap's (:attr:`~swarmtopo.confidence.ConfidenceParams.risk`, default 0.1): the same risk
  the roadmap takes with an uncounted candidate hole.
- A cell ``x`` that neither clears is a centre where an obstacle may hide, and every free cell
  within ``R`` of it is marked.

Only centres whose disc stays clear of the map's obstacles and walls (``state`` 1) are tested,
with at least half their annulus free: an obstacle touching a segmented one would be part of
it, and its edge is the growth's business. Nothing in the test is fitted: ``rho`` follows from
the blur, ``tau`` from the data, ``z`` from the risk and the gate from the detection model.

**Thin obstacles.** A disc is the most compact obstacle of width ``w``, not the hardest to see:
a bar ``t < w`` thick leaves a shallower dip, and a disc of width ``w`` laid over it takes in free
space on both sides (a missed L arm or sliver 0.1 m thick is what the roadmap still crossed on the
regime experiment's seeds 9000-9199). With a thickness ``t`` the same test is also made for a bar
``t`` thick and ``w`` long at :data:`BAR_ORIENTATIONS` orientations (:func:`bar_kernels`): the
inside is the bar, the flanks are the strips ``t / 2 < |u| <= t / 2 + F`` along its length, and
under a Gaussian blur the score at ``(u, v)`` in the bar's frame is ``1 - [Phi((t/2 - u)/sigma) -
Phi((-t/2 - u)/sigma)] [Phi((w/2 - v)/sigma) - Phi((-w/2 - v)/sigma)]`` (:func:`bar_ratio`), the
centre keeping ``g = 1 - (1 - 2 Phi(-t / 2 sigma)) (1 - 2 Phi(-w / 2 sigma))``. Each orientation
reads its own spread; a bar that neither test clears marks the free cells it covers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.special import ndtr, ndtri
from scipy.stats import ncx2

from .._validate import check_array, check_number
from ._resolution import bar_fraction, bar_score, centre_fraction, counted_chance

__all__ = ["BAR_ORIENTATIONS", "HiddenObstacles", "bar_kernels", "bar_ratio", "dip_ratio", "disc_kernels",
           "hidden_obstacles"]

#: The percentile of ``ratio`` one standard deviation below the median of a normal spread.
ONE_SIGMA_PERCENTILE = 100.0 * float(ndtr(-1.0))
#: Orientations of the bar test, evenly spaced over 180 degrees (22.5 degrees apart: a bar twice
#: as long as it is thick, turned by half a step, keeps 90 % of its cells in the tested bar).
BAR_ORIENTATIONS = 8


@dataclass(frozen=True)
class HiddenObstacles:
    """The free cells that an uncounted obstacle of the smallest width may cover.

    Attributes
    ----------
    cells : numpy.ndarray
        (ny, nx) bool, read-only: the free cells within ``R`` of a centre that neither test
        cleared.
    centres : int
        Number of such centres.
    tested : int
        Number of centres tested.
    rho : float
        :func:`dip_ratio`: the disc-to-annulus score ratio an obstacle would leave.
    tau : float
        The spread of the data's ratio (one standard deviation), from the tested centres.
    threshold : float
        ``rho + z tau``: a tested centre below it whose obstacle would not be counted is marked.
    width_m : float
        The obstacle's width, metres.
    thickness_m : float or None
        The bar's thickness, metres (None: the disc alone was tested).
    bar_rho : float
        :func:`bar_ratio` (NaN without a bar).
    bar_centres : int
        Number of (centre, orientation) pairs whose bar neither test cleared.
    """

    cells: np.ndarray
    centres: int
    tested: int
    rho: float
    tau: float
    threshold: float
    width_m: float
    thickness_m: float | None = None
    bar_rho: float = math.nan
    bar_centres: int = 0

    def area_m2(self, resolution: float) -> float:
        """Area of :attr:`cells` in m^2 on a grid of `resolution` metres."""
        return float(np.count_nonzero(self.cells)) * resolution ** 2


def disc_kernels(radius_cells: float, outer_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """The disc ``|d| <= radius`` and the annulus ``radius < |d| <= outer`` as float64 0/1 kernels
    of one shape ``(2 n + 1, 2 n + 1)``, ``n = ceil(outer)``; distances between cell centres.

    Examples
    --------
    >>> disc, ring = disc_kernels(1.0, 2.0)
    >>> int(disc.sum()), int(ring.sum()), disc.shape
    (5, 8, (5, 5))
    """
    n = int(math.ceil(outer_cells))
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1]
    r = np.hypot(yy, xx)
    return (r <= radius_cells).astype(np.float64), ((r > radius_cells) & (r <= outer_cells)).astype(np.float64)


def dip_ratio(radius_cells: float, outer_cells: float, sigma_cells: float) -> float:
    """The mean score over a disc obstacle of radius `radius_cells` divided by its mean over the
    annulus out to `outer_cells`, for a free density uniform outside it blurred by a Gaussian of
    standard deviation `sigma_cells` (all in cells; the grid's own kernels, :func:`disc_kernels`).

    The score at distance ``r`` from the centre is ``ncx2.sf((R / sigma)^2, 2, (r / sigma)^2)``;
    with no blur it is 0 inside the disc and 1 outside, and the ratio is 0.

    Examples
    --------
    >>> dip_ratio(10.0, 14.0, 0.0)
    0.0
    >>> 0.3 < dip_ratio(10.0, 20.0, 5.0) < 0.7
    True
    """
    R = check_number(radius_cells, "radius_cells", low=0.0, low_open=True)
    Ra = check_number(outer_cells, "outer_cells", low=R, low_open=True)
    s = check_number(sigma_cells, "sigma_cells", low=0.0)
    disc, ring = disc_kernels(R, Ra)
    n = disc.shape[0] // 2
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1]
    r = np.hypot(yy, xx)
    if s == 0.0:
        f = (r > R).astype(np.float64)
    else:
        f = ncx2.sf((R / s) ** 2, 2, (r / s) ** 2)
    outside = float((f * ring).sum() / ring.sum())
    return 0.0 if outside <= 0.0 else float((f * disc).sum() / disc.sum()) / outside


def _bar_frame(length_cells: float, outer_cells: float, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets ``(u, v)`` of the cell centres of a square kernel in the frame of a bar turned by
    `angle` radians (``u`` across the bar, ``v`` along it), big enough for the bar and its flanks."""
    n = int(math.ceil(math.hypot(0.5 * length_cells, outer_cells)))
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1].astype(np.float64)
    c, s = math.cos(angle), math.sin(angle)
    return -s * xx + c * yy, c * xx + s * yy


def bar_kernels(thickness_cells: float, length_cells: float, flank_cells: float, angle: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """The bar ``|u| <= t / 2, |v| <= L / 2`` and its flanks ``t / 2 < |u| <= t / 2 + F, |v| <= L / 2``
    as float64 0/1 kernels of one shape, for a bar turned by `angle` radians (distances between
    cell centres, in cells; ``u`` across the bar, ``v`` along it).

    Examples
    --------
    >>> bar, flank = bar_kernels(2.0, 4.0, 1.0, 0.0)  # rows -1..1 and the rows +-2, 5 long
    >>> int(bar.sum()), int(flank.sum())
    (15, 10)
    """
    t = check_number(thickness_cells, "thickness_cells", low=0.0, low_open=True)
    length = check_number(length_cells, "length_cells", low=0.0, low_open=True)
    f = check_number(flank_cells, "flank_cells", low=0.0, low_open=True)
    u, v = _bar_frame(length, 0.5 * t + f, angle)
    along = np.abs(v) <= 0.5 * length
    inside = along & (np.abs(u) <= 0.5 * t)
    flank = along & (np.abs(u) > 0.5 * t) & (np.abs(u) <= 0.5 * t + f)
    return inside.astype(np.float64), flank.astype(np.float64)


def bar_ratio(thickness_cells: float, length_cells: float, flank_cells: float, sigma_cells: float,
              angle: float = 0.0) -> float:
    """The mean score over a bar obstacle divided by its mean over the bar's flanks
    (:func:`bar_kernels`), for a free density uniform outside the bar blurred by a Gaussian of
    standard deviation `sigma_cells` (all in cells).

    Examples
    --------
    >>> bar_ratio(10.0, 20.0, 4.0, 0.0)
    0.0
    >>> 0.3 < bar_ratio(10.0, 20.0, 10.0, 5.0) < 0.8
    True
    """
    s = check_number(sigma_cells, "sigma_cells", low=0.0)
    bar, flank = bar_kernels(thickness_cells, length_cells, flank_cells, angle)
    u, v = _bar_frame(length_cells, 0.5 * thickness_cells + flank_cells, angle)
    f = bar_score(u, v, thickness_cells, length_cells, s)
    outside = float((f * flank).sum() / flank.sum())
    return 0.0 if outside <= 0.0 else float((f * bar).sum() / bar.sum()) / outside


def _shape_test(sc: np.ndarray, fr: np.ndarray, occ: np.ndarray, inside: np.ndarray, around: np.ndarray, rho: float,
                g: float, z: float, conf: float, count: dict[str, float]) -> tuple[np.ndarray, int, float, float]:
    """One obstacle shape: the centres neither test clears, the number tested, ``tau`` and the
    threshold ``rho + z tau`` (see the module docstring)."""
    freef = fr.astype(np.float64)
    around_free = signal.fftconvolve(freef, around, mode="same")
    s_a = np.maximum(signal.fftconvolve(sc * freef, around, mode="same"), 0.0) / np.maximum(around_free, 1e-12)
    # the outside of the grid counts as blocked (a convex shape reaching out covers the first ring)
    padded = np.pad(occ, 1, constant_values=True).astype(np.float64)
    clear = signal.fftconvolve(padded, inside, mode="same")[1:-1, 1:-1] < 0.5
    tested = fr & clear & (around_free >= 0.5 * around.sum()) & (s_a > 0.0)
    centres = np.zeros(sc.shape, dtype=bool)
    if not tested.any():
        return centres, 0, 0.0, -math.inf
    s_in = np.maximum(signal.fftconvolve(sc, inside, mode="same"), 0.0) / inside.sum()
    ratio = s_in[tested] / s_a[tested]
    median, low = np.percentile(ratio, [50.0, ONE_SIGMA_PERCENTILE])
    tau = float(max(median - low, 0.0))
    threshold = rho + z * tau
    chance = counted_chance(s_a[tested], g, **count)
    centres[tested] = (ratio < threshold) & (chance < conf)
    return centres, int(tested.sum()), tau, float(threshold)


def _covered(centres: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """The cells that the shape `inside` (point-symmetric, as every kernel here) covers when placed
    at any of `centres`."""
    if not centres.any():
        return np.zeros(centres.shape, dtype=bool)
    out: np.ndarray = signal.fftconvolve(centres.astype(np.float64), inside, mode="same") > 0.5
    return out


def hidden_obstacles(score: np.ndarray, free: np.ndarray, blocked: np.ndarray, *, resolution: float,
                     sigma_eff_m: float, width_m: float, scale: float, C: float, sigma_p: float, pi_star: float,
                     confidence: float, risk: float, delta_min: float = 0.1, delta_max: float = 0.9,
                     thickness_m: float | None = None) -> HiddenObstacles:
    """The free cells that an obstacle of width `width_m` which the count missed may cover.

    Parameters
    ----------
    score : numpy.ndarray
        (ny, nx) float64, the map's non-negative score (``ProbabilityMap.score``).
    free : numpy.ndarray
        (ny, nx) bool, the explored free cells (``state`` 0); only they are tested and marked.
    blocked : numpy.ndarray
        (ny, nx) bool, the obstacles and walls (``state`` 1): a tested disc keeps clear of them.
    resolution : float, keyword-only
        Cell size, metres.
    sigma_eff_m : float, keyword-only
        The positional blur's standard deviation, metres (``Coverage.sigma_eff_m``).
    width_m : float, keyword-only
        Width of the smallest obstacle, metres (``ConfidenceParams.smallest_obstacle_m``).
    scale, C, sigma_p, pi_star, delta_min, delta_max : float, keyword-only
        The map's rescaling, noise and count threshold (:func:`~swarmtopo.confidence.detection_power`).
    confidence : float, keyword-only
        A centre whose obstacle would be counted with at least this probability is cleared.
    risk : float, keyword-only
        In ``(0, 1]``: the test's risk; 1 marks nothing.
    thickness_m : float, optional, keyword-only
        Thickness of the thinnest obstacle, metres: below `width_m`, bars this thick and
        `width_m` long are tested too (default None: the disc alone).

    Returns
    -------
    HiddenObstacles

    Examples
    --------
    Evidence that is flat except for a dip the blur left where no robot went:

    >>> from scipy import ndimage
    >>> yy, xx = np.mgrid[0:80, 0:80]
    >>> inside = np.hypot(yy - 40, xx - 40) <= 10
    >>> s = 1.0 - ndimage.gaussian_filter(inside.astype(float), 4.0)
    >>> rng = np.random.default_rng(0)
    >>> s = s * rng.uniform(0.9, 1.1, s.shape)
    >>> border = np.ones((80, 80), bool); border[2:-2, 2:-2] = False
    >>> h = hidden_obstacles(s, ~border, border, resolution=0.01, sigma_eff_m=0.04, width_m=0.2,
    ...                      scale=1.0, C=math.log(10), sigma_p=0.2, pi_star=0.5, confidence=0.9, risk=0.1)
    >>> bool(h.cells[40, 40]), bool(h.cells[10, 10])
    (True, False)
    """
    sc = check_array(score, "score", ndim=2, dtype="float64", finite=True)
    fr = check_array(free, "free", shape=sc.shape, dtype="bool")
    occ = check_array(blocked, "blocked", shape=sc.shape, dtype="bool")
    h = check_number(resolution, "resolution", low=0.0, low_open=True)
    sig = check_number(sigma_eff_m, "sigma_eff_m", low=0.0)
    w = check_number(width_m, "width_m", low=0.0, low_open=True)
    conf = check_number(confidence, "confidence", low=0.0, high=1.0, low_open=True)
    rk = check_number(risk, "risk", low=0.0, high=1.0, low_open=True)
    scale = check_number(scale, "scale", low=0.0, low_open=True)
    C = check_number(C, "C", low=0.0, low_open=True)
    sigma_p = check_number(sigma_p, "sigma_p", low=0.0)
    pi_star = check_number(pi_star, "pi_star", low=0.0)
    t = None if thickness_m is None else check_number(thickness_m, "thickness_m", low=0.0, low_open=True)
    bar_t = t if t is not None and t < w else None  # the bars are tested only when thinner than the disc
    R = 0.5 * w / h
    flank = max(2.0 * sig / h, 2.0)
    rho = dip_ratio(R, R + flank, sig / h)
    disc, ring = disc_kernels(R, R + flank)
    bar_rho = math.nan if bar_t is None else bar_ratio(bar_t / h, 2.0 * R, flank, sig / h)
    none = np.zeros(sc.shape, dtype=bool)
    none.setflags(write=False)
    nothing = HiddenObstacles(none, 0, 0, rho, 0.0, -math.inf, w, t, bar_rho)
    if rk >= 1.0 or not fr.any():
        return nothing
    z = float(ndtri(1.0 - rk))
    count = {"scale": scale, "C": C, "sigma_p": sigma_p, "pi_star": pi_star, "delta_min": delta_min,
             "delta_max": delta_max}
    centres, tested, tau, threshold = _shape_test(sc, fr, occ, disc, ring, rho, centre_fraction(w, sig), z, conf,
                                                  count)
    if tested == 0:
        return nothing
    cells = _covered(centres, disc)
    n_bars = 0
    if bar_t is not None:
        g_bar = bar_fraction(bar_t, w, sig)
        for k in range(BAR_ORIENTATIONS):
            angle = math.pi * k / BAR_ORIENTATIONS
            inside, around = bar_kernels(bar_t / h, 2.0 * R, flank, angle)
            rho_k = bar_ratio(bar_t / h, 2.0 * R, flank, sig / h, angle)
            at, _, _, _ = _shape_test(sc, fr, occ, inside, around, rho_k, g_bar, z, conf, count)
            n_bars += int(at.sum())
            cells |= _covered(at, inside)
    cells &= fr
    cells.setflags(write=False)
    return HiddenObstacles(cells, int(centres.sum()), tested, rho, tau, threshold, w, t, bar_rho, n_bars)
