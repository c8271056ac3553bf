"""What one build produced (:class:`MapResult`), its trust (:class:`Assessment`) and the ``summary.json`` contract."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ..domain import Domain
from ..grid import Grid
from ..gvd import AGVD
from ..probability import ProbabilityMap
from ..segmentation import Segmentation
from ..topology import Barcode
from ._params import BuildParams

__all__ = ["VERDICTS", "Assessment", "MapResult", "ObstacleReport", "domain_path", "obstacle_reports"]

#: The verdicts of a build: the count's confidence reaches the threshold and nothing large is
#: unexplored; it does not; or the build has no confidence model (the paper's score, occupancy).
VERDICTS: tuple[str, ...] = ("confident", "uncertain", "not assessed")


@dataclass(frozen=True)
class ObstacleReport:
    """One segmented obstacle as ``summary.json`` lists it.

    Attributes
    ----------
    label : int
        Its label in ``maps.npz`` ``obstacles`` (``1..N_O``).
    centroid : (float, float)
        Mean of its cells' centres, ``(x, y)`` in metres.
    area_m2 : float
        Number of its cells times the cell area, m^2 (of the keep-out shape, ``maps.npz``
        ``obstacles``).
    confidence : float or None
        Probability that it is a real obstacle (the bootstrap's ``q_f`` of its feature); None when
        the build has no confidence model.
    estimate_area_m2 : float or None
        The area of its best-estimate shape (``maps.npz`` ``estimate``), m^2; None (left out of
        :meth:`to_dict`) for builds without one.
    """

    label: int
    centroid: tuple[float, float]
    area_m2: float
    confidence: float | None
    estimate_area_m2: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{label, centroid: [x, y], area_m2, confidence}``, and ``estimate_area_m2`` when known."""
        out: dict[str, Any] = {"label": self.label, "centroid": [self.centroid[0], self.centroid[1]],
                               "area_m2": self.area_m2, "confidence": self.confidence}
        if self.estimate_area_m2 is not None:
            out["estimate_area_m2"] = self.estimate_area_m2
        return out


@dataclass(frozen=True)
class Assessment:
    """How far a build's map can be trusted.

    Attributes
    ----------
    distribution : dict of int to float
        Probability of each obstacle count (entries >= 1e-4, summing to 1 up to the dropped
        tail); empty when not assessed.
    confidence : float or None
        Probability of the reported count; None when not assessed.
    verdict : str
        One of :data:`VERDICTS`.
    reason : str
        Why the verdict (empty for ``"confident"``).
    advice : str
        What more data would help (empty for ``"confident"``).
    obstacles : tuple of ObstacleReport
        The segmented obstacles in label order.
    unknown_regions : tuple of dict
        The unknown regions of the three-state map (JSON-ready dicts), in label order.
    model : dict
        The numbers behind the confidence (``sigma_p``, the persistence threshold, ``sigma_eff``,
        the resamples); empty when not assessed.
    """

    distribution: dict[int, float]
    confidence: float | None
    verdict: str
    reason: str
    advice: str
    obstacles: tuple[ObstacleReport, ...]
    unknown_regions: tuple[dict[str, Any], ...] = ()
    model: dict[str, Any] = field(default_factory=dict)

    def line(self) -> str:
        """One line for a terminal: ``"verdict: confident (0.97): 3 obstacles"``.

        Examples
        --------
        >>> Assessment({3: 1.0}, 1.0, "confident", "", "", ()).line()
        'verdict: confident (1.00): 0 obstacles'
        >>> Assessment({}, None, "not assessed", "no confidence model", "", ()).line()
        'verdict: not assessed: no confidence model'
        """
        n = len(self.obstacles)
        count = f"{n} obstacle" + ("" if n == 1 else "s")
        conf = "" if self.confidence is None else f" ({self.confidence:.2f})"
        if self.verdict == "confident":
            return f"verdict: confident{conf}: {count}"
        text = f"verdict: {self.verdict}{conf}: {self.reason or count}"
        return f"{text}; {self.advice}" if self.advice else text

    def to_summary(self) -> dict[str, Any]:
        """The ``summary.json`` keys of the assessment (string keys for the distribution)."""
        return {
            "n_obstacles_distribution": {str(k): float(v) for k, v in sorted(self.distribution.items())},
            "n_obstacles_confidence": None if self.confidence is None else float(self.confidence),
            "verdict": self.verdict,
            "reason": self.reason,
            "advice": self.advice,
            "obstacles": [o.to_dict() for o in self.obstacles],
            "unknown_regions": list(self.unknown_regions),
            "confidence_model": dict(self.model),
        }


def obstacle_reports(labels: np.ndarray, grid: Grid, confidences: dict[int, float] | None = None
                     ) -> tuple[ObstacleReport, ...]:
    """The :class:`ObstacleReport` of every interior obstacle ``1..N`` of a label map.

    Parameters
    ----------
    labels : (ny, nx) ndarray of int
        Segmentation labels (0 free, ``1..N`` obstacles, -1 walls).
    grid : Grid
    confidences : dict of int to float, optional
        Confidence per label; None (default) gives ``confidence=None`` for every obstacle.

    Examples
    --------
    >>> g = Grid(resolution=0.5, origin=(0.0, 0.0), shape=(3, 3))
    >>> lab = np.zeros((3, 3), dtype=np.int32); lab[1, 1:] = 1
    >>> obstacle_reports(lab, g)[0]
    ObstacleReport(label=1, centroid=(1.0, 0.75), area_m2=0.5, confidence=None, estimate_area_m2=None)
    """
    n = int(max(0, labels.max(initial=0)))
    if n == 0:
        return ()
    iy, ix = np.nonzero(labels > 0)
    lab = labels[iy, ix]
    count = np.bincount(lab, minlength=n + 1).astype(np.float64)
    x0, y0 = grid.origin
    h = grid.resolution
    cx = np.bincount(lab, weights=x0 + (ix + 0.5) * h, minlength=n + 1) / np.maximum(count, 1.0)
    cy = np.bincount(lab, weights=y0 + (iy + 0.5) * h, minlength=n + 1) / np.maximum(count, 1.0)
    conf = {} if confidences is None else confidences
    return tuple(ObstacleReport(i, (float(cx[i]), float(cy[i])), float(count[i] * h * h),
                                None if confidences is None else float(conf[i])) for i in range(1, n + 1))


def domain_path(domain: Domain | None) -> str | None:
    """The domain's file as an absolute path (``summary.json`` ``domain_path``); None for a preset or no file.

    An output folder can then be evaluated from any working directory.

    Examples
    --------
    >>> domain_path(Domain("arena", 1.5, 2.1, source="preset:arena")) is None
    True
    >>> Path(domain_path(Domain("lab", 1.0, 1.0, source="lab.yaml"))).is_absolute()
    True
    """
    if domain is None or not domain.source or domain.source.startswith("preset:"):
        return None
    return str(Path(domain.source).expanduser().resolve())


@dataclass(frozen=True, eq=False)
class MapResult:
    """Everything one build produced.

    Attributes
    ----------
    grid : Grid
    p_free : (ny, nx) ndarray of float64
        Probability that each cell is free (row 0 the lowest y).
    segmentation : Segmentation
    agvd : AGVD
    barcode : Barcode or None
        None for an occupancy build (persistent homology is skipped).
    probability : ProbabilityMap or None
    params : BuildParams
    timings : dict
        Seconds per stage.
    source : str
        ``"log"`` or ``"occupancy"``.
    domain : Domain or None
        The known domain, when there is one (for figures over the ground truth).
    extra : dict
        Provenance copied into ``summary.json`` (log metadata, input paths).
    coverage : (ny, nx) ndarray of float64 or None
        How well the data constrains each cell, in [0, 1] (1 everywhere for an occupancy build).
    state : (ny, nx) ndarray of int8 or None
        0 free, 1 obstacle, 2 unknown (``swarmtopo.outputs.STATE_*``).
    assessment : Assessment or None
        The count's distribution and confidence, the verdict and each obstacle's confidence.
    clearance_margin_m : float
        Subtracted from the roadmap's edge clearances so that they are lower bounds (the
        positional uncertainty ``sigma_eff`` of an evidence build; 0 otherwise).
    warnings : tuple of str
        One line each: what about the input makes the map less trustworthy (``summary.json``
        ``warnings``).
    """

    grid: Grid
    p_free: np.ndarray
    segmentation: Segmentation
    agvd: AGVD
    barcode: Barcode | None
    probability: ProbabilityMap | None
    params: BuildParams
    timings: dict[str, float]
    source: str
    domain: Domain | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    coverage: np.ndarray | None = None
    state: np.ndarray | None = None
    assessment: Assessment | None = None
    clearance_margin_m: float = 0.0
    warnings: tuple[str, ...] = ()

    @property
    def n_obstacles(self) -> int:
        """Number of obstacles found."""
        return self.segmentation.n_obstacles

    def summary(self) -> dict[str, Any]:
        """The ``summary.json`` contract."""
        bc = self.barcode
        trust = {} if self.assessment is None else self.assessment.to_summary()
        return {
            "version": __version__,
            "source": self.source,
            "n_obstacles": int(self.segmentation.n_obstacles),
            **trust,
            "delta_opt": None if bc is None else float(bc.delta_opt),
            "alpha_opt": None if bc is None else float(bc.alpha_opt),
            "barcode": [] if bc is None else bc.to_list(),
            "grid": self.grid.to_dict(),
            "agvd": {"cells": int(self.agvd.mask.sum()), "method": self.agvd.method},
            "parameters": self.params.flat(),
            "timings_s": {k: round(v, 6) for k, v in self.timings.items()},
            "domain": None if self.domain is None else self.domain.to_dict(),
            "domain_path": domain_path(self.domain),
            "warnings": list(self.warnings),
            **self.extra,
        }
