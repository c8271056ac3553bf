"""The verdict on a map: the count's distribution and confidence, why, and what data would help.

Inputs are plain records that the segmentation's results are turned into
(:func:`~swarmtopo.confidence.evidence_from_segmentation`):

- :class:`ObstacleEvidence`, one per candidate H1 feature: counted (``label >= 1``, its label in
  the segmentation) or not (``label == 0``), whether explored free space encloses it, and ``q``;
- the unknown regions of the three-state map (anything with ``bbox``, ``area_m2`` and
  ``mean_coverage``, such as :class:`swarmtopo.segmentation.UnknownRegion`).

The reported count is the number of counted obstacles; its distribution is the Poisson-binomial
of the ``q`` of the explored candidates with ``q > Q_MIN``. The verdict is ``"confident"`` iff
``P(K = count) >= confidence``, no unknown region is larger than the smallest counted obstacle
(0.01 m^2 when none is counted), the map is no noisier than the maps the count rule was
calibrated on, its positional blur is no wider than the smallest obstacle to resolve, an
obstacle that small would be counted with probability at least ``confidence``
(:func:`~swarmtopo.confidence.detection_power`), and no counted obstacle is smaller than it
(:attr:`~swarmtopo.confidence.ConfidenceParams.smallest_area_m2`: the disc of that width, or
the bar of the thinnest obstacle). The last is the resolution the verdict vouches for: a
counted hole below it is as small as the patches that a random walk leaves unvisited in well
visited space, and its depth cannot tell which it is (on the preset ``square-1``, held-out seed
1026, a 0.014 m^2 pocket of ``p_free`` down to 0.31 was counted with ``q = 0.99``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from .._validate import check_bool, check_int, check_number
from ..errors import ParameterError
from ._bootstrap import Q_MIN
from ._count import count_distribution
from ._params import ConfidenceParams

__all__ = [
    "DISTRIBUTION_MIN",
    "FWHM_PER_SIGMA",
    "MIN_UNKNOWN_AREA_M2",
    "ObstacleEvidence",
    "RegionLike",
    "UnknownRegion",
    "Verdict",
    "verdict",
    "where",
]

#: Counts less probable than this are left out of ``n_obstacles_distribution``.
DISTRIBUTION_MIN: float = 1e-4
#: The largest unknown region tolerated by a confident verdict when no obstacle is counted, m^2.
MIN_UNKNOWN_AREA_M2: float = 0.01
_SHOWN = 3  # features / regions named in a reason or advice
#: Full width at half maximum of a Gaussian per standard deviation, ``2 sqrt(2 ln 2)``.
FWHM_PER_SIGMA: float = 2.0 * math.sqrt(2.0 * math.log(2.0))


@dataclass(frozen=True)
class ObstacleEvidence:
    """One candidate obstacle (an H1 feature), as the verdict sees it.

    Attributes
    ----------
    label : int
        ``>= 1``: a counted obstacle, its label in the segmentation; ``0``: a candidate that is not
        counted (not significant, or not explored).
    centroid : tuple of float
        ``(x, y)``, metres (of the obstacle's cells; of the feature's death cell when not counted).
    area_m2 : float
        Area of the obstacle's cells, m^2 (0 when not counted).
    q : float
        Probability in ``[0, 1]`` that the feature is a real obstacle (``FeatureBootstrap.q``).
    explored : bool
        Explored free space encloses it (the segmentation's explored test). A counted obstacle is
        always explored.
    """

    label: int
    centroid: tuple[float, float]
    area_m2: float
    q: float
    explored: bool

    def __post_init__(self) -> None:
        object.__setattr__(self, "label", check_int(self.label, "label", low=0))
        object.__setattr__(self, "q", check_number(self.q, "q", low=0.0, high=1.0))
        object.__setattr__(self, "area_m2", check_number(self.area_m2, "area_m2", low=0.0))
        object.__setattr__(self, "explored", check_bool(self.explored, "explored"))
        object.__setattr__(self, "centroid", (check_number(self.centroid[0], "centroid[0]"),
                                              check_number(self.centroid[1], "centroid[1]")))
        if self.label > 0 and not self.explored:
            raise ParameterError(f"explored: expected True for counted obstacle {self.label}, got False")

    def where(self) -> str:
        """``"(x, y)"`` in metres, two decimals."""
        return f"({self.centroid[0]:.2f}, {self.centroid[1]:.2f})"


class RegionLike(Protocol):
    """What :func:`verdict` reads of an unknown region (:class:`swarmtopo.segmentation.UnknownRegion` is one)."""

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of its cells, metres."""

    @property
    def area_m2(self) -> float:
        """Its area, m^2."""

    @property
    def mean_coverage(self) -> float:
        """Mean coverage of its cells, in ``[0, 1]``."""


@dataclass(frozen=True)
class UnknownRegion:
    """A plain :class:`RegionLike`: a connected region of unknown cells.

    Attributes
    ----------
    bbox : tuple of float
        ``(xmin, xmax, ymin, ymax)`` of its cells, metres.
    area_m2 : float
        Its area, m^2.
    mean_coverage : float
        Mean coverage of its cells, in ``[0, 1]``.
    """

    bbox: tuple[float, float, float, float]
    area_m2: float
    mean_coverage: float


def where(region: RegionLike) -> str:
    """``"x in [a, b], y in [c, d]"`` of a region's box, metres, two decimals.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> where(SimpleNamespace(bbox=(0.0, 0.4, 1.55, 2.0)))
    'x in [0.00, 0.40], y in [1.55, 2.00]'
    """
    x0, x1, y0, y1 = region.bbox
    return f"x in [{x0:.2f}, {x1:.2f}], y in [{y0:.2f}, {y1:.2f}]"


@dataclass(frozen=True)
class Verdict:
    """The verdict on a map and the figures behind it (the ``summary.json`` fields).

    Attributes
    ----------
    verdict : str
        ``"confident"`` or ``"uncertain"``.
    reason : str
        Why, in one line.
    advice : str
        What more data would help ("" when confident).
    n_obstacles : int
        The reported count (the counted obstacles).
    confidence : float
        ``P(K = n_obstacles)``.
    distribution : dict of int to float
        ``{k: P(K = k)}`` for the counts with probability at least :data:`DISTRIBUTION_MIN`.
    obstacles : tuple of ObstacleEvidence
        The counted obstacles, in label order.
    """

    verdict: str
    reason: str
    advice: str
    n_obstacles: int
    confidence: float
    distribution: dict[int, float] = field(default_factory=dict)
    obstacles: tuple[ObstacleEvidence, ...] = ()

    def to_summary(self) -> dict[str, Any]:
        """The ``summary.json`` fields: ``n_obstacles_distribution`` (``{"k": p}``),
        ``n_obstacles_confidence``, ``verdict``, ``reason``, ``advice`` and ``obstacles``
        (``[{label, centroid, area_m2, confidence}]``)."""
        return {
            "n_obstacles_distribution": {str(k): float(v) for k, v in self.distribution.items()},
            "n_obstacles_confidence": float(self.confidence),
            "verdict": self.verdict,
            "reason": self.reason,
            "advice": self.advice,
            "obstacles": [{"label": int(o.label), "centroid": [float(o.centroid[0]), float(o.centroid[1])],
                           "area_m2": float(o.area_m2), "confidence": float(o.q)} for o in self.obstacles],
        }


def _more_seconds(region: RegionLike, duration_s: float | None, level: float) -> str:
    """Advice for one unknown region: about how many more seconds would bring it to `level`.

    Coverage is ``1 - exp(-lambda A)`` with a record rate ``lambda`` that grows in proportion to
    the exploration time, so reaching ``level`` from coverage ``c`` takes
    ``T ln(1 - level) / ln(1 - c)`` in all, i.e. ``T (ln(1 - level) / ln(1 - c) - 1)`` more.
    """
    c = float(region.mean_coverage)
    if duration_s is None:
        return f"{where(region)} has too little coverage ({c:.2f}); more records there"
    if c < 0.01:
        return (f"{where(region)} was hardly reached (coverage {c:.2f}); robots that reach it, "
                f"or far more than {100 * duration_s:.2g} more seconds")
    total = duration_s * math.log1p(-level) / math.log1p(-min(c, level))
    T = max(total - duration_s, 0.0)
    return f"{where(region)} has too little coverage ({c:.2f}); about {float(f'{T:.2g}'):.0f} more seconds"


def _check_evidence(evidence: Sequence[ObstacleEvidence], unknown: Sequence[RegionLike]) -> None:
    for e in evidence:
        if not isinstance(e, ObstacleEvidence):
            raise ParameterError(f"evidence: expected ObstacleEvidence items, got {type(e).__name__}")
    for u in unknown:
        if not all(hasattr(u, a) for a in ("bbox", "area_m2", "mean_coverage")):
            raise ParameterError(f"unknown: expected regions with bbox, area_m2 and mean_coverage, got {type(u).__name__}")
    labels = [e.label for e in evidence if e.label > 0]
    if len(set(labels)) != len(labels):
        raise ParameterError(f"evidence: expected each obstacle label once, got labels {sorted(labels)}")


#: The largest ``sigma_p`` of the development runs on which the finite-bar threshold
#: (:data:`~swarmtopo.topology.FINITE_SIGMA_FACTOR`) was calibrated. In a noisier map a missed
#: obstacle leaves no significant hole, so the count cannot be confident however few candidates
#: it shows.
SIGMA_P_CALIBRATED: float = 0.11


def _noise_advice(sigma_p: float, duration_s: float | None) -> str:
    """More data to bring the noise down: ``sigma_p`` falls as ``1/sqrt(records)``."""
    factor = (sigma_p / SIGMA_P_CALIBRATED) ** 2
    if duration_s is None:
        return f"about {factor:.2g} times as many records (more robots or a longer run)"
    more = duration_s * (factor - 1.0)
    return f"about {float(f'{more:.2g}'):.0f} more seconds, or {factor:.2g} times as many robots"


def _blur_advice(blur_m: float, smallest_m: float) -> str:
    """Less positional uncertainty: the blur's width scales with the records' standard deviation."""
    factor = (blur_m / smallest_m) ** 2
    return (f"records with less position uncertainty (covariances about {factor:.2g} times smaller, for a blur "
            f"below {smallest_m:g} m: shorter runs, better odometry or position resets)")


def verdict(evidence: Sequence[ObstacleEvidence], unknown: Sequence[RegionLike], *,
            duration_s: float | None = None, params: ConfidenceParams | None = None,
            sigma_p: float | None = None, blur_fwhm_m: float | None = None,
            detection: float | None = None) -> Verdict:
    """The count, its distribution and confidence, the verdict, its reason and advice.

    Parameters
    ----------
    evidence : sequence of ObstacleEvidence
        Every candidate feature (counted or not); see :func:`evidence_from_segmentation`.
    unknown : sequence of RegionLike
        The unknown regions (``Segmentation.unknown_regions``).
    duration_s : float, optional, keyword-only
        The log's duration, seconds (from its metadata), for the "about T more seconds" advice.
    params : ConfidenceParams, keyword-only
        ``confidence`` is the threshold of the verdict (default ``ConfidenceParams()``).
    sigma_p : float, optional, keyword-only
        The map's noise (bootstrap standard deviation of ``p_free``). Above
        :data:`SIGMA_P_CALIBRATED` the verdict is "uncertain": the significance rule was
        calibrated on maps no noisier, and a noisier map can hide whole obstacles.
    blur_fwhm_m : float, optional, keyword-only
        Width, metres, of the map's positional blur: :data:`FWHM_PER_SIGMA` ``sigma_eff``, the
        full width at half maximum of the Gaussian that the records' uncertainty convolves free
        space with. Wider than ``params.smallest_obstacle_m``, the verdict is "uncertain": at its
        centre an obstacle narrower than the blur keeps more than half the free space's evidence
        (Rayleigh's criterion), so it can vanish from the map.

    Returns
    -------
    Verdict

    Examples
    --------
    >>> ev = [ObstacleEvidence(1, (0.5, 0.5), 0.1, 0.99, True), ObstacleEvidence(0, (1.2, 0.3), 0.0, 0.02, True)]
    >>> v = verdict(ev, [])
    >>> v.verdict, v.n_obstacles, round(v.confidence, 4)
    ('confident', 1, 0.9704)
    """
    cp = ConfidenceParams() if params is None else params
    duration = None if duration_s is None else check_number(duration_s, "duration_s", low=0.0, low_open=True)
    _check_evidence(evidence, unknown)
    counted = tuple(sorted((e for e in evidence if e.label > 0), key=lambda e: e.label))
    n = len(counted)
    live = [e for e in evidence if e.explored and e.q > Q_MIN]
    full = count_distribution([e.q for e in live])
    conf = full.get(n, 0.0)
    dist = {k: v for k, v in full.items() if v >= DISTRIBUTION_MIN}
    area = min(e.area_m2 for e in counted) if counted else MIN_UNKNOWN_AREA_M2
    big = sorted((u for u in unknown if u.area_m2 > area), key=lambda u: -u.area_m2)
    noisy = sigma_p is not None and check_number(sigma_p, "sigma_p", low=0.0) > SIGMA_P_CALIBRATED
    blurred = (blur_fwhm_m is not None
               and check_number(blur_fwhm_m, "blur_fwhm_m", low=0.0) > cp.smallest_obstacle_m)
    faint = detection is not None and check_number(detection, "detection", low=0.0, high=1.0) < cp.confidence
    # a counted hole smaller than the smallest obstacle resolved is below the resolution vouched for
    tiny = [e for e in counted if e.area_m2 < cp.smallest_area_m2]
    if conf >= cp.confidence and not big and not noisy and not blurred and not faint and not tiny:
        reason = (f"P(N_O = {n}) = {conf:.3f} >= {cp.confidence:g} and no unknown region is larger than "
                  f"{area:.3g} m^2")
        return Verdict("confident", reason, "", n, conf, dist, counted)
    reasons, advice = [], []
    if conf < cp.confidence:
        doubt = sorted(live, key=lambda e: -min(e.q, 1.0 - e.q))[:_SHOWN]
        named = ", ".join(f"{'obstacle' if e.label else 'candidate'} at {e.where()} m with q = {e.q:.2f}" for e in doubt)
        reasons.append(f"P(N_O = {n}) = {conf:.2f} < {cp.confidence:g}" + (f"; least certain: {named}" if named else ""))
        advice += [f"more records around {e.where()} m" for e in doubt]
    if big:
        shown = "; ".join(f"{where(u)} ({u.area_m2:.3g} m^2, coverage {u.mean_coverage:.2f})" for u in big[:_SHOWN])
        more = f"; and {len(big) - _SHOWN} more" if len(big) > _SHOWN else ""
        reasons.append(f"unknown regions larger than {area:.3g} m^2: {shown}{more}")
        advice += [_more_seconds(u, duration, cp.level) for u in big[:_SHOWN]]
    if noisy:
        reasons.append(f"the map is too noisy to rule out missed obstacles (sigma_p = {sigma_p:.3f} > "
                       f"{SIGMA_P_CALIBRATED:g}, the noise of the maps the count rule was calibrated on)")
        advice.append(_noise_advice(float(sigma_p or 0.0), duration))
    if blurred:
        reasons.append(f"the positional blur (FWHM {blur_fwhm_m:.2f} m) is wider than the smallest obstacle to "
                       f"resolve ({cp.smallest_obstacle_m:g} m): obstacles that small may be blurred away")
        advice.append(_blur_advice(float(blur_fwhm_m or 0.0), cp.smallest_obstacle_m))
    if tiny:
        shown = ", ".join(f"{e.where()} m ({e.area_m2:.3g} m^2)" for e in tiny[:_SHOWN])
        reasons.append(f"counted obstacles smaller than the smallest obstacle resolved ({cp.obstacle_text}: "
                       f"{cp.smallest_area_m2:.3g} m^2) at {shown}: below that size a counted hole may be a "
                       f"patch the robots happened to miss")
        advice += [f"more records around {e.where()} m" for e in tiny[:_SHOWN]]
    if faint:
        reasons.append(f"an obstacle of {cp.obstacle_text} in the explored space would be counted with "
                       f"probability {detection:.2f} < {cp.confidence:g}: its hole would be too shallow against "
                       f"the noise, so one may be missed")
        if not blurred:
            advice.append("records with less position uncertainty (shorter runs, better odometry or position "
                          "resets), or more robots for less noise")
    return Verdict("uncertain", "; ".join(reasons), "; ".join(advice), n, conf, dist, counted)
