"""One error hierarchy for the whole package.

Every error raised on purpose by swarmtopo derives from :class:`SwarmtopoError`. Messages say
what was expected and what arrived, and name the file, line or field where there is one, so
that the command-line interface can print them as a single line and exit with status 2.
"""

from __future__ import annotations

__all__ = [
    "SwarmtopoError",
    "DomainError",
    "LogFormatError",
    "ParameterError",
    "TopologyError",
    "PlanningError",
]


class SwarmtopoError(Exception):
    """Base class of every deliberate swarmtopo error."""


class DomainError(SwarmtopoError):
    """A domain file, map_server map or preset is missing, malformed or inconsistent."""


class LogFormatError(SwarmtopoError):
    """A robot log is missing, malformed or violates a rule (NaN, non-PSD covariance, ...)."""


class ParameterError(SwarmtopoError, ValueError):
    """A parameter or array argument is out of range or of the wrong shape or dtype."""


class TopologyError(SwarmtopoError):
    """An internal topological invariant failed (for example the duality count in segmentation)."""


class PlanningError(SwarmtopoError):
    """A planning request cannot be served (start in an obstacle, goal unreachable, ...)."""
