"""Would the map have counted the smallest obstacle? The detection power of a score map.

The verdict's blur condition (Rayleigh's criterion) asks whether the smallest obstacle keeps less
than half the free space's evidence at its centre. That is necessary, not sufficient: ``p_free``
saturates (``1 - exp(-C min(1, s / scale))``), so an obstacle whose centre keeps a third of the
evidence can still look free enough that its hole is shallower than the count's threshold.
:func:`detection_power` predicts, from the map's own score, noise and blur, the probability that
an obstacle of the smallest width placed in explored free space would be counted.

The model, for an obstacle at a free cell of score ``s``:

- The records' positional uncertainty convolves the robots' true density with the Gaussian of
  standard deviation ``sigma_eff``; the true density is zero inside the obstacle. For the most
  compact obstacle of width ``w``, the disc of radius ``R = w / 2``, the fraction of the free
  density left at its centre is ``g = 1 - P(|X| < R) = exp(-R^2 / (2 sigma_eff^2))`` (Rayleigh
  distribution of ``|X|``); any other shape at least ``w`` across in every direction blocks
  more of the Gaussian. An obstacle thinner than that can block less: a bar ``t`` thick and
  ``w`` long leaves ``g = 1 - (1 - 2 Phi(-t / 2 sigma_eff)) (1 - 2 Phi(-w / 2 sigma_eff))``
  (:func:`bar_fraction`), and with a thinnest obstacle ``t`` the harder of the two is used.
- The score at its centre is then ``g s``; its hole is born near the surrounding free level
  ``p(s)`` (at most ``delta_max``) and dies at ``p(g s)`` (at least ``delta_min``), so its
  expected persistence is ``p(s) - p(g s)``.
- It is counted when that exceeds its threshold (:func:`~swarmtopo.topology.feature_threshold`:
  ``pi*`` for an arrow, whose centre stays below ``delta_min``, else ``max(pi*, 4.5 sigma_p)``).
  Birth and death each carry the map's noise ``sigma_p``, so the persistence carries
  ``sqrt(2) sigma_p`` and the chance of counting it is
  ``Phi((p(s) - p(g s) - threshold) / (sqrt(2) sigma_p))``.

The detection power is the mean of that chance over the explored free cells: the probability
that the count would include an obstacle of that width placed anywhere in them. Nothing in it is
fitted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from .._validate import check_array, check_number
from ..probability import scaled_probability
from ..topology import feature_threshold

__all__ = ["Detection", "bar_fraction", "bar_score", "centre_fraction", "counted_chance", "detection_power"]


def centre_fraction(width_m: float, sigma_eff_m: float) -> float:
    """Fraction ``g = exp(-(w/2)^2 / (2 sigma_eff^2))`` of the free density left at the centre of a
    disc obstacle of diameter `width_m` under a Gaussian blur of standard deviation `sigma_eff_m`.

    Examples
    --------
    >>> round(centre_fraction(0.2, 0.1), 4)  # exp(-1/2)
    0.6065
    >>> centre_fraction(0.2, 0.0)
    0.0
    """
    w = check_number(width_m, "width_m", low=0.0, low_open=True)
    s = check_number(sigma_eff_m, "sigma_eff_m", low=0.0)
    if s == 0.0:
        return 0.0
    return math.exp(-((0.5 * w) ** 2) / (2.0 * s * s))


def bar_score(u: np.ndarray, v: np.ndarray, t: float, length: float, sigma: float) -> np.ndarray:
    """The blurred free density around a bar `t` thick and `length` long, at ``(u, v)`` in its frame
    (``u`` across, ``v`` along; all in one unit): ``1 - [Phi((t/2 - u)/sigma) - Phi((-t/2 - u)/sigma)]
    [Phi((L/2 - v)/sigma) - Phi((-L/2 - v)/sigma)]``, the indicator of the outside when ``sigma = 0``."""
    if sigma == 0.0:
        return np.where((np.abs(u) <= 0.5 * t) & (np.abs(v) <= 0.5 * length), 0.0, 1.0)
    across = ndtr((0.5 * t - u) / sigma) - ndtr((-0.5 * t - u) / sigma)
    along = ndtr((0.5 * length - v) / sigma) - ndtr((-0.5 * length - v) / sigma)
    out: np.ndarray = 1.0 - across * along
    return out


def bar_fraction(thickness_m: float, length_m: float, sigma_eff_m: float) -> float:
    """Fraction ``g`` of the free density left at the centre of a bar obstacle `thickness_m` thick
    and `length_m` long under a Gaussian blur of standard deviation `sigma_eff_m`:
    ``1 - (1 - 2 Phi(-t / 2 sigma)) (1 - 2 Phi(-L / 2 sigma))``.

    Examples
    --------
    >>> bar_fraction(0.1, 0.2, 0.0)
    0.0
    >>> round(bar_fraction(0.1, 1e9, 0.05), 4)  # an endless bar: 2 Phi(-1)
    0.3173
    """
    t = check_number(thickness_m, "thickness_m", low=0.0, low_open=True)
    length = check_number(length_m, "length_m", low=0.0, low_open=True)
    s = check_number(sigma_eff_m, "sigma_eff_m", low=0.0)
    return float(bar_score(np.zeros(1), np.zeros(1), t, length, s)[0])


@dataclass(frozen=True)
class Detection:
    """The detection power of a map for its smallest obstacle.

    Attributes
    ----------
    power : float
        Mean over the explored free cells of the probability that a disc obstacle of width
        ``width_m`` (or the bar of the thinnest obstacle, when it is harder) centred there would be
        counted, in ``[0, 1]`` (0 when no cell is explored).
    width_m : float
        The obstacle's width, metres (``ConfidenceParams.smallest_obstacle_m``).
    centre_fraction : float
        ``g``: the fraction of the free evidence left at its centre (:func:`centre_fraction`, or
        :func:`bar_fraction` for the bar).
    cells : int
        Number of explored free cells averaged over.
    """

    power: float
    width_m: float
    centre_fraction: float
    cells: int


def detection_power(score: np.ndarray, explored_free: np.ndarray, *, scale: float, C: float, sigma_eff_m: float,
                    width_m: float, sigma_p: float, pi_star: float, delta_min: float = 0.1,
                    delta_max: float = 0.9, thickness_m: float | None = None) -> Detection:
    """The probability that an obstacle of width `width_m` in explored free space would be counted.

    With `thickness_m` below the width, the obstacle is the harder of a disc of diameter
    `width_m` and a bar `thickness_m` thick and `width_m` long: the one whose centre keeps more
    of the free density (``max`` of :func:`centre_fraction` and :func:`bar_fraction`).

    Parameters
    ----------
    score : numpy.ndarray
        (ny, nx) float64, the map's non-negative score (``ProbabilityMap.score``).
    explored_free : numpy.ndarray
        (ny, nx) bool, the cells averaged over: free (``state`` 0) and covered (coverage at least the
        level).
    scale : float, keyword-only
        The score mapped to ``C`` (``ProbabilityMap.scale``, ``> 0``); ``p(s) = 1 - exp(-C min(1, s / scale))``.
    C : float, keyword-only
        Upper end of the rescaled score (``ProbabilityMap.C``).
    sigma_eff_m : float, keyword-only
        Standard deviation of the positional blur, metres (``Coverage.sigma_eff_m``).
    width_m : float, keyword-only
        Width of the smallest obstacle the count must see, metres.
    sigma_p : float, keyword-only
        The map's noise, the bootstrap standard deviation of ``p_free`` (``>= 0``).
    pi_star : float, keyword-only
        The significance threshold of an arrow (``FeatureBootstrap.pi_star``).
    delta_min, delta_max : float, keyword-only
        The filtration's range (defaults 0.1 and 0.9): a centre below ``delta_min`` never enters
        (an arrow), and births are clipped at ``delta_max``.
    thickness_m : float, optional, keyword-only
        Thickness of the thinnest obstacle, metres (default None: the disc alone).

    Returns
    -------
    Detection

    Examples
    --------
    A sharp map (blur far below the width) sees the obstacle wherever the free level is high:

    >>> s = np.full((4, 4), 2.0)
    >>> d = detection_power(s, s > 0, scale=2.0, C=math.log(10), sigma_eff_m=0.02, width_m=0.3,
    ...                     sigma_p=0.03, pi_star=0.11)
    >>> round(d.power, 3), d.cells
    (1.0, 16)
    """
    sc = check_array(score, "score", ndim=2, dtype="float64", finite=True)
    mask = check_array(explored_free, "explored_free", shape=sc.shape, dtype="bool")
    scl = check_number(scale, "scale", low=0.0, low_open=True)
    Cf = check_number(C, "C", low=0.0, low_open=True)
    sp = check_number(sigma_p, "sigma_p", low=0.0)
    ps = check_number(pi_star, "pi_star", low=0.0)
    g = centre_fraction(width_m, sigma_eff_m)
    if thickness_m is not None and check_number(thickness_m, "thickness_m", low=0.0, low_open=True) < width_m:
        g = max(g, bar_fraction(thickness_m, width_m, sigma_eff_m))
    s = sc[mask]
    if s.size == 0:
        return Detection(0.0, float(width_m), g, 0)
    chance = counted_chance(s, g, scale=scl, C=Cf, sigma_p=sp, pi_star=ps, delta_min=delta_min,
                            delta_max=delta_max)
    return Detection(float(np.mean(chance)), float(width_m), g, int(s.size))


def counted_chance(free_score: np.ndarray, g: float, *, scale: float, C: float, sigma_p: float, pi_star: float,
                   delta_min: float = 0.1, delta_max: float = 0.9) -> np.ndarray:
    """Per cell, the probability that a disc obstacle whose surroundings have score `free_score`
    and whose centre keeps the fraction `g` of it would be counted (the model of the module).

    Parameters
    ----------
    free_score : numpy.ndarray
        Float64 array (any shape) of non-negative free-level scores.
    g : float
        :func:`centre_fraction` of the obstacle under the map's blur, in ``[0, 1]``.
    scale, C, sigma_p, pi_star, delta_min, delta_max
        As :func:`detection_power` (already checked there).

    Returns
    -------
    numpy.ndarray
        Float64, the shape of `free_score`, in ``[0, 1]``:
        ``Phi((min(p(s), delta_max) - max(p(g s), delta_min) - threshold) / (sqrt(2) sigma_p))``
        (a step at 0 when ``sigma_p == 0``).
    """
    free = np.minimum(scaled_probability(free_score, scale, C=C), delta_max)
    centre = scaled_probability(g * free_score, scale, C=C)
    arrow = centre < delta_min
    threshold = np.where(arrow, feature_threshold(pi_star, sigma_p, arrow=True),
                         feature_threshold(pi_star, sigma_p, arrow=False))
    depth = free - np.maximum(centre, delta_min) - threshold
    if sigma_p == 0.0:
        out: np.ndarray = (depth > 0.0).astype(np.float64)
    else:
        out = ndtr(depth / (math.sqrt(2.0) * sigma_p))
    return out
