"""The build's parameters: one class per stage, gathered by :class:`BuildParams`, and their flat names."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from .._validate import check_choice, check_number
from ..confidence import ConfidenceParams
from ..errors import ParameterError
from ..gvd import GvdParams
from ..probability import ProbabilityParams
from ..topology import TopologyParams

__all__ = ["SCORES", "BuildParams"]

#: The scores a build can use: the evidence model with its confidence (default), or the paper's.
SCORES: tuple[str, ...] = ("evidence", "paper")

#: The flat parameter names of ``summary.json`` (and of experiment files), in their order, each
#: with the stage (a field of :class:`BuildParams`) and the stage parameter it stands for.
_FLAT: dict[str, tuple[str, str]] = {
    "rescale": ("probability", "rescale"),
    "quantile": ("probability", "quantile"),
    "C": ("probability", "C"),
    "support_sigmas": ("probability", "support_sigmas"),
    "truncate": ("probability", "truncate"),
    "kernel": ("probability", "kernel"),
    "segment_max_gap": ("probability", "segment_max_gap_s"),
    "delta_min": ("topology", "delta_min"),
    "delta_max": ("topology", "delta_max"),
    "gvd_method": ("gvd", "method"),
    "roadmap": ("gvd", "roadmap"),
    "robot_radius": ("gvd", "robot_radius"),
    "min_obstacle_area": ("gvd", "min_obstacle_area"),
    "ph_backend": ("topology", "backend"),
    "n_bootstrap": ("confidence", "n_bootstrap"),
    "confidence": ("confidence", "confidence"),
    "confidence_level": ("confidence", "level"),
    "bootstrap_seed": ("confidence", "seed"),
    "smallest_obstacle": ("confidence", "smallest_obstacle_m"),
    "roadmap_risk": ("confidence", "roadmap_risk"),
    "thinnest_obstacle": ("confidence", "thinnest_obstacle_m"),
}
#: Flat names of :class:`BuildParams`' own fields (not of a stage).
_TOP: tuple[str, ...] = ("resolution", "score")
_STAGES: dict[str, type[Any]] = {"probability": ProbabilityParams, "topology": TopologyParams, "gvd": GvdParams,
                                 "confidence": ConfidenceParams}


@dataclass(frozen=True)
class BuildParams:
    """Options of the mapping pipeline (paper Sec. IV-A): one parameter class per stage.

    Each stage class holds its own defaults (the paper's, see the README's evidence for the
    others) and validates itself on construction.

    Attributes
    ----------
    resolution : float or None
        Cell side in metres; None uses the domain's default (0.01 m on the 2 m domains, a map's
        own pixels for a map_server map).
    probability : ProbabilityParams
        The probability map (Eq. 2): support, truncation to the domain, rescaling, ``C``.
    topology : TopologyParams
        The persistent homology: the filtration range and the cubical backend.
    gvd : GvdParams
        The wave propagation (AGVD) method, the roadmap (``"corridors"`` or the paper's
        ``"gvd"``), the robot radius and the speck area of occupancy builds.
    score : {"evidence", "paper"}
        ``"evidence"`` (default): per-robot score tiles, coverage, significant persistent
        features with a bootstrap over robots, the three-state map and a roadmap that keeps out
        of unknown space. ``"paper"``: the paper's pipeline exactly (the H1 arrows at
        ``delta_max`` are the obstacles; no confidence, verdict ``"not assessed"``).
    confidence : ConfidenceParams
        The bootstrap (resamples, seed), the significance level and the confidence a verdict
        ``"confident"`` needs (``score="evidence"`` only).

    Flat names (``summary.json`` "parameters", experiment files): ``resolution``, ``rescale``,
    ``quantile``, ``C``, ``support_sigmas``, ``truncate``, ``delta_min``, ``delta_max``,
    ``gvd_method``, ``roadmap``, ``robot_radius`` (m), ``min_obstacle_area`` (m^2, None: the
    default of the map's resolution), ``ph_backend``, ``score``, ``n_bootstrap``, ``confidence`` (the verdict's
    threshold), ``confidence_level`` (the significance level of features and of the explored
    test) and ``bootstrap_seed``.

    Raises
    ------
    ParameterError
        For a resolution that is not a positive number of metres, an unknown score, or a stage
        field that is not an instance of its parameter class.

    Examples
    --------
    >>> p = BuildParams.from_flat({"rescale": "max", "gvd_method": "literal", "score": "paper"})
    >>> p.probability.rescale, p.gvd.method, p.topology.backend, p.score
    ('max', 'literal', 'cripser', 'paper')
    >>> BuildParams.from_flat(p.flat()) == p
    True
    >>> BuildParams.from_flat({"colour": 1})
    Traceback (most recent call last):
    ...
    swarmtopo.errors.ParameterError: colour: unknown build parameter; expected one of resolution, score, ...
    """

    #: The accepted values of ``score``.
    SCORES: ClassVar[tuple[str, ...]] = SCORES

    resolution: float | None = None
    probability: ProbabilityParams = field(default_factory=ProbabilityParams)
    topology: TopologyParams = field(default_factory=TopologyParams)
    gvd: GvdParams = field(default_factory=GvdParams)
    score: str = "evidence"
    confidence: ConfidenceParams = field(default_factory=ConfidenceParams)

    def __post_init__(self) -> None:
        if self.resolution is not None:
            object.__setattr__(self, "resolution", check_number(self.resolution, "resolution", low=0.0, low_open=True))
        check_choice(self.score, "score", SCORES)
        for name, cls in _STAGES.items():
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise ParameterError(f"{name}: expected a {cls.__name__}, got {type(value).__name__}")
        if self.score == "paper" and self.probability.kernel == "segment":
            raise ParameterError(f"kernel: the paper's score is Eq. 2 over the records, expected 'point' with "
                                 f"score 'paper', got {self.probability.kernel!r}")

    @property
    def kernel(self) -> str:
        """The kernel the score integrates: ``probability.kernel``, else ``"segment"`` for the
        evidence score and ``"point"`` for the paper's (Eq. 2 as the paper writes it)."""
        if self.probability.kernel is not None:
            return self.probability.kernel
        return "point" if self.score == "paper" else "segment"

    @classmethod
    def from_flat(cls, mapping: Mapping[str, Any]) -> BuildParams:
        """Build parameters from flat keys (those of :meth:`flat`); missing keys keep their defaults.

        Raises
        ------
        ParameterError
            For an unknown key (naming it) or an invalid value (naming its flat key).
        """
        unknown = [str(k) for k in mapping if k not in _TOP and k not in _FLAT]
        if unknown:
            raise ParameterError(f"{unknown[0]}: unknown build parameter; expected one of "
                                 f"{', '.join(_TOP)}, {', '.join(_FLAT)}")
        given: dict[str, dict[str, Any]] = {stage: {} for stage in _STAGES}
        for key, (stage, name) in _FLAT.items():
            if key in mapping:
                given[stage][name] = mapping[key]
        stages = {stage: _stage_params(stage, kwargs) for stage, kwargs in given.items()}
        top = {key: mapping[key] for key in _TOP if key in mapping}
        return cls(**top, **stages)

    def flat(self) -> dict[str, Any]:
        """The parameters under their flat names, in a fixed order (``summary.json`` "parameters")."""
        def values(confidence: bool) -> dict[str, Any]:
            return {key: getattr(getattr(self, stage), name) for key, (stage, name) in _FLAT.items()
                    if (stage == "confidence") == confidence}

        return {"resolution": self.resolution, **values(False), "score": self.score, **values(True)}


def _stage_params(stage: str, kwargs: dict[str, Any]) -> Any:
    """The parameter class of `stage` from its own field names; a message names the flat key."""
    try:
        return _STAGES[stage](**kwargs)
    except ParameterError as err:
        text = str(err)
        for key, (s, name) in _FLAT.items():
            for prefix in (f"{name}:", f"{_STAGES[stage].__name__}.{name}:"):
                if s == stage and key != name and text.startswith(prefix):
                    raise ParameterError(f"{key}:{text[len(prefix):]}") from None
        raise
