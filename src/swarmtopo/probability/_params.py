"""The options of the probability-map stage and their checks, each written once.

:class:`ProbabilityParams` holds the defaults of Sec. IV-A1 (Eq. 2) and validates itself; the
``check_*`` helpers below are the one place where each option is checked, so the stage
functions (:func:`~swarmtopo.probability.probability_map`,
:func:`~swarmtopo.probability.rescale_score`, ...) and the parameter class agree on every rule
and message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from .._validate import check_bool, check_choice, check_number

__all__ = ["ProbabilityParams", "check_C", "check_quantile", "check_rescale", "check_support"]

_RESCALES: tuple[str, ...] = ("quantile", "max")
_KERNELS: tuple[str, ...] = ("point", "segment")


def check_rescale(value: Any, name: str = "rescale") -> str:
    """`value` if it is one of :attr:`ProbabilityParams.RESCALES`, else ParameterError."""
    return check_choice(value, name, _RESCALES)


def check_quantile(value: Any, name: str = "quantile") -> float:
    """`value` as a float in ``(0, 1]``, else ParameterError."""
    return check_number(value, name, low=0.0, high=1.0, low_open=True)


def check_C(value: Any, name: str = "C") -> float:
    """`value` as a positive finite float (the upper end of the rescaled score), else ParameterError."""
    return check_number(value, name, low=0.0, low_open=True)


def check_support(value: Any, name: str = "support_sigmas") -> float:
    """`value` as a positive finite number of standard deviations, else ParameterError."""
    return check_number(value, name, low=0.0, low_open=True)


@dataclass(frozen=True)
class ProbabilityParams:
    """Options of the free-space probability map (paper Sec. IV-A1, Eq. 2).

    Attributes
    ----------
    support_sigmas : float
        Each Gaussian record is integrated over the cells within this many marginal standard
        deviations of its mean (default 6, leaving out at most ``4 Phi(-6) ~ 3.9e-9`` of its mass).
    truncate : bool
        Condition each Gaussian on the robot being inside the known domain (default True); False
        gives the paper's plain cell integrals.
    rescale : {"quantile", "max"}
        How the Eq. 2 score is rescaled to ``[0, C]``: ``"max"`` is the paper's linear rescaling by
        the maximum, ``"quantile"`` (default) divides by a high quantile of the positive scores and
        clips at ``C``.
    quantile : float
        The quantile in ``(0, 1]`` used by ``rescale="quantile"`` (default 0.95).
    C : float
        Upper end of the rescaled score (default ``ln 10``, so ``p_free`` spans ``[0, 0.9]``).
    kernel : {"point", "segment"} or None
        What the score integrates: ``"point"``, one Gaussian per record as in Eq. 2;
        ``"segment"``, one Gaussian per record for the path segment that led to it from its
        robot's previous record (:func:`~swarmtopo.probability.path_segments`), so that a
        well-localised robot's path is not a string of beads. Default (None): the score's own
        (:attr:`~swarmtopo.pipeline.BuildParams.kernel`: ``"segment"`` for the evidence score,
        ``"point"`` for the paper's, which is always Eq. 2).
    segment_max_gap_s : float
        Records of one robot at most this many seconds apart are joined by a segment (default
        2.0; the simulator logs every second).

    Raises
    ------
    ParameterError
        On construction, naming the first invalid field.

    Examples
    --------
    >>> ProbabilityParams().rescale
    'quantile'
    >>> ProbabilityParams(quantile=1.5)
    Traceback (most recent call last):
    ...
    swarmtopo.errors.ParameterError: quantile: expected a number in (0, 1], got 1.5
    """

    #: The rescaling methods accepted by ``rescale``.
    RESCALES: ClassVar[tuple[str, ...]] = _RESCALES

    support_sigmas: float = 6.0
    truncate: bool = True
    rescale: str = "quantile"
    quantile: float = 0.95
    C: float = math.log(10.0)
    kernel: str | None = None
    segment_max_gap_s: float = 2.0

    #: The kernels accepted by ``kernel``.
    KERNELS: ClassVar[tuple[str, ...]] = _KERNELS

    def __post_init__(self) -> None:
        object.__setattr__(self, "support_sigmas", check_support(self.support_sigmas))
        object.__setattr__(self, "truncate", check_bool(self.truncate, "truncate"))
        object.__setattr__(self, "rescale", check_rescale(self.rescale))
        object.__setattr__(self, "quantile", check_quantile(self.quantile))
        object.__setattr__(self, "C", check_C(self.C))
        if self.kernel is not None:
            object.__setattr__(self, "kernel", check_choice(self.kernel, "kernel", _KERNELS))
        object.__setattr__(self, "segment_max_gap_s", check_number(self.segment_max_gap_s, "segment_max_gap_s",
                                                                   low=0.0, low_open=True))
