"""The options of the confidence layer and their checks."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .._validate import check_int, check_number

__all__ = ["ConfidenceParams"]


@dataclass(frozen=True)
class ConfidenceParams:
    """Options of the bootstrap over robots and of the verdict.

    Attributes
    ----------
    n_bootstrap : int
        Number ``B >= 2`` of bootstrap resamples of the robot groups (default 50).
    confidence : float
        The verdict is ``"confident"`` when the probability of the reported obstacle count is at
        least this, in ``(0, 1]`` (default 0.9), and no large region is unknown.
    level : float
        Two-sided confidence level in ``(0, 1)`` of the significance rule ``persistence > pi*``
        (default 0.99); the segmentation's explored test uses the same level as coverage.
    seed : int
        Seed ``>= 0`` of the resampling (default 0): the same seed gives the same result.
    smallest_obstacle_m : float
        Width, metres (``> 0``), of the smallest obstacle the verdict must be able to see
        (default 0.3, the smallest obstacle of the paper's scenarios). The verdict is
        ``"uncertain"`` when the map's positional blur is wider (its FWHM, Rayleigh's resolution
        criterion): an obstacle that small may be blurred away without a trace in the barcode;
        and also when such an obstacle in explored free space would be counted with probability
        below ``confidence`` (:func:`~swarmtopo.confidence.detection_power`), and when a counted
        obstacle is smaller than it (:attr:`smallest_area_m2`): below the resolution vouched for,
        a counted hole may be a patch the robots happened to miss.
    roadmap_risk : float or None
        In ``(0, 1]``: a hole that is not counted but is an obstacle with probability ``q`` at
        least this (the candidates of the count's distribution) is marked unknown, grown as an
        obstacle is, so that the roadmap and planned paths keep out of it. It is the chance of
        meeting an obstacle that a route through such a hole may take. It is also the risk of
        the hidden-obstacle scan (:func:`~swarmtopo.confidence.hidden_obstacles`), which marks
        unknown the free cells an uncounted obstacle of ``smallest_obstacle_m`` may cover. Default
        (None): ``1 - confidence``, the doubt the verdict allows the count (0.1); 1 blocks none.
    thinnest_obstacle_m : float or None
        Thickness, metres (``> 0``), of the thinnest obstacle the map must resolve: a bar this
        thick and ``smallest_obstacle_m`` long. The detection power takes the harder of it and
        the disc, and the hidden-obstacle scan also tests such bars (at least
        ``smallest_obstacle_m``: the disc alone). Default (None): the disc alone. A bar leaves a
        shallower dip than a disc, so at a given data rate fewer maps are confident and far more
        free space cannot be cleared of one (see the README's regime section).

    Raises
    ------
    ParameterError
        On construction, naming the first invalid field.

    Examples
    --------
    >>> ConfidenceParams().n_bootstrap
    50
    >>> ConfidenceParams(level=1.0)
    Traceback (most recent call last):
    ...
    swarmtopo.errors.ParameterError: level: expected a number in (0, 1), got 1.0
    """

    n_bootstrap: int = 50
    confidence: float = 0.9
    level: float = 0.99
    seed: int = 0
    smallest_obstacle_m: float = 0.3
    roadmap_risk: float | None = None
    thinnest_obstacle_m: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_bootstrap", check_int(self.n_bootstrap, "n_bootstrap", low=2))
        object.__setattr__(self, "confidence", check_number(self.confidence, "confidence", low=0.0, high=1.0,
                                                            low_open=True))
        object.__setattr__(self, "level", check_number(self.level, "level", low=0.0, high=1.0, low_open=True,
                                                       high_open=True))
        object.__setattr__(self, "seed", check_int(self.seed, "seed", low=0))
        object.__setattr__(self, "smallest_obstacle_m", check_number(self.smallest_obstacle_m, "smallest_obstacle_m",
                                                                     low=0.0, low_open=True))
        if self.roadmap_risk is not None:
            object.__setattr__(self, "roadmap_risk", check_number(self.roadmap_risk, "roadmap_risk", low=0.0,
                                                                  high=1.0, low_open=True))
        if self.thinnest_obstacle_m is not None:
            object.__setattr__(self, "thinnest_obstacle_m", check_number(self.thinnest_obstacle_m,
                                                                         "thinnest_obstacle_m", low=0.0, low_open=True))

    @property
    def obstacle_text(self) -> str:
        """The smallest obstacle in words: ``"0.2 m"``, or ``"0.2 m (or 0.1 m thick)"`` when the
        thinnest obstacle is thinner than that (the bars are then tested too)."""
        thin = self.thinnest_obstacle_m
        bars = f" (or {thin:g} m thick)" if thin is not None and thin < self.smallest_obstacle_m else ""
        return f"{self.smallest_obstacle_m:g} m{bars}"

    @property
    def smallest_area_m2(self) -> float:
        """Area, m^2, of the smallest obstacle the verdict resolves: the disc of ``smallest_obstacle_m``
        (``pi w^2 / 4``), or the bar ``thinnest_obstacle_m`` thick and ``smallest_obstacle_m`` long when
        that is smaller."""
        w = self.smallest_obstacle_m
        area = math.pi * w * w / 4.0
        thin = self.thinnest_obstacle_m
        return min(area, thin * w) if thin is not None else area

    @property
    def risk(self) -> float:
        """The roadmap's risk in use: ``roadmap_risk``, or ``1 - confidence`` when it is None."""
        return round(1.0 - self.confidence, 12) if self.roadmap_risk is None else float(self.roadmap_risk)
