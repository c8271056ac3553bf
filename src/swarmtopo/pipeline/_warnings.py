"""Warnings of a build: inputs that do not match, and data too thin to support a map.

Each check returns one line (or None) for ``MapResult.warnings`` and ``summary.json``
``warnings``; ``swarmtopo build`` prints them on stderr, and ``--strict`` makes them an error
(exit status 2). The checks:

- :func:`domain_mismatch`: the log's metadata names another domain than the one given;
- :func:`estimates_outside`: more than :data:`MAX_OUTSIDE_FRACTION` (1 %) of the position
  estimates lie outside the domain or inside its known obstacles, by more than
  :data:`SIGMA_TOLERANCE` (3) of their standard deviations;
- :func:`thin_coverage`: fewer than :data:`MIN_EXPLORED_FRACTION` (90 %) of the domain's free
  cells are *explored*: their coverage (``maps.npz`` ``coverage``, see
  :func:`swarmtopo.probability.coverage_map`) reaches the confidence level that the
  segmentation's explored test uses (``ConfidenceParams.level``, 0.99); the verdict's ``advice``
  names the regions and the time they need;
- :func:`skipped_topics`: a ROS bag had robot-like topics that were not read (no messages, or
  ``PoseStamped`` without covariance).

:func:`with_warnings` adds them to a :class:`~swarmtopo.pipeline.MapResult` (after any it
already has).
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np
from scipy import ndimage

from ..domain import Domain
from ..grid import Grid
from ..logs import RobotLog
from ._result import MapResult

__all__ = ["MAX_OUTSIDE_FRACTION", "MIN_EXPLORED_FRACTION", "SIGMA_TOLERANCE", "build_warnings", "domain_mismatch",
           "estimates_outside", "skipped_topics", "thin_coverage", "with_warnings"]

#: Largest fraction of estimates outside the domain or in its known obstacles that passes quietly.
MAX_OUTSIDE_FRACTION = 0.01
#: An estimate counts as outside when it misses free space by more than this many standard deviations.
SIGMA_TOLERANCE = 3.0
#: Smallest fraction of the domain's free cells that must be explored for a quiet build.
MIN_EXPLORED_FRACTION = 0.9
_SIZE_TOL = 1e-6


def _same_size(meta: dict[str, Any], domain: Domain) -> bool:
    try:
        given = (float(meta["width"]), float(meta["height"]), *map(float, meta.get("origin", (0.0, 0.0))))
    except (KeyError, TypeError, ValueError):
        return True  # no size recorded: the name decides
    own = (domain.width, domain.height, *domain.origin)
    return all(math.isclose(a, b, rel_tol=_SIZE_TOL, abs_tol=_SIZE_TOL) for a, b in zip(given, own))


def domain_mismatch(log: RobotLog, domain: Domain) -> str | None:
    """A line when the log's metadata names another domain than `domain`.

    Two shapes domains are the same when their sizes and obstacles are (whatever their names);
    otherwise the name and the size decide.

    Examples
    --------
    >>> log = RobotLog(np.zeros(1, int), np.zeros(1), np.ones((1, 2)), np.zeros((1, 2, 2)),
    ...                metadata={"domain": {"name": "arena", "width": 1.5, "height": 2.1}})
    >>> domain_mismatch(log, Domain("square-3", 2.0, 2.0)).split(";")[0]
    "log metadata names the domain 'arena' (1.5 m x 2.1 m), but the map is built for 'square-3' (2 m x 2 m)"
    """
    meta = log.metadata.get("domain")
    if not isinstance(meta, dict) or "name" not in meta:
        return None
    own = domain.to_dict()
    if "obstacles" in meta and "obstacles" in own:  # shapes on both sides: the geometry decides, not the name
        if _same_size(meta, domain) and json.dumps(meta["obstacles"], sort_keys=True) == json.dumps(
                own["obstacles"], sort_keys=True):
            return None
    elif str(meta["name"]) == domain.name and _same_size(meta, domain):
        return None
    size = f" ({float(meta['width']):g} m x {float(meta['height']):g} m)" if "width" in meta and "height" in meta else ""
    return (f"log metadata names the domain {str(meta['name'])!r}{size}, but the map is built for {domain.name!r} "
            f"({domain.width:g} m x {domain.height:g} m); check --domain")


def _free_cells(domain: Domain, grid: Grid) -> np.ndarray:
    """(ny, nx) bool: the cells of `grid` whose centre is free in `domain`."""
    xc, yc = grid.centers()
    free: np.ndarray = domain.is_free(xc, yc)
    return free


def _distance_outside(points: np.ndarray, domain: Domain, grid: Grid, free: np.ndarray) -> np.ndarray:
    """Distance (m) from each point to the domain's free space, on `grid`: 0 for a point in a free cell.

    Outside the domain box: the distance to the box plus, from there, to the nearest free cell
    centre; inside: the distance from its cell's centre to the nearest free cell centre.
    """
    to_free = ndimage.distance_transform_edt(~free, sampling=grid.resolution) if free.any() else np.full(free.shape, np.inf)
    xmin, ymin, xmax, ymax = domain.bounds
    clamped = np.stack([np.clip(points[:, 0], xmin, xmax), np.clip(points[:, 1], ymin, ymax)], axis=1)
    iy, ix = grid.index_of(clamped[:, 0], clamped[:, 1])
    iy = np.clip(iy, 0, grid.ny - 1)
    ix = np.clip(ix, 0, grid.nx - 1)
    out: np.ndarray = np.hypot(*(points - clamped).T) + to_free[iy, ix]
    return out


def estimates_outside(log: RobotLog, domain: Domain, grid: Grid, *, free: np.ndarray | None = None) -> str | None:
    """A line when more than 1 % of the estimates lie outside `domain` or in its known obstacles, by more than
    :data:`SIGMA_TOLERANCE` standard deviations (their largest) plus a cell.

    Estimates of robots that drive along a wall lie outside it about half of the time by their
    own error (5-7 % of all records in the paper's runs), so only a miss beyond that error counts.
    `free` (the free cells of `grid`) is computed when not given.
    """
    n = len(log)
    if n == 0:
        return None
    c = log.cov
    half_tr, det = 0.5 * (c[:, 0, 0] + c[:, 1, 1]), c[:, 0, 0] * c[:, 1, 1] - c[:, 0, 1] ** 2
    sigma = np.sqrt(half_tr + np.sqrt(np.maximum(half_tr**2 - det, 0.0)))  # largest eigenvalue's root
    miss = _distance_outside(log.mean, domain, grid, _free_cells(domain, grid) if free is None else free)
    bad_mask = miss > SIGMA_TOLERANCE * sigma + grid.resolution
    bad = int(bad_mask.sum())
    if bad <= MAX_OUTSIDE_FRACTION * n:
        return None
    outside = int((bad_mask & ~domain.in_box(log.mean[:, 0], log.mean[:, 1])).sum())
    return (f"{bad} of {n} position estimates ({100.0 * bad / n:.1f} %) lie outside the domain ({outside}) or inside "
            f"its known obstacles ({bad - outside}) by more than {SIGMA_TOLERANCE:g} standard deviations; more than "
            f"{100 * MAX_OUTSIDE_FRACTION:g} % suggests the wrong --domain or robot frames that are not placed in the "
            "map frame (--initial-poses)")


def thin_coverage(result: MapResult, domain: Domain, *, free: np.ndarray | None = None) -> str | None:
    """A line when fewer than 90 % of the domain's free cells are explored (coverage >= the confidence level)."""
    if result.coverage is None or result.source != "log":
        return None
    free = _free_cells(domain, result.grid) if free is None else free
    if not free.any():
        return None
    level = result.params.confidence.level
    explored = float((result.coverage[free] >= level).mean())
    if explored >= MIN_EXPLORED_FRACTION:
        return None
    return (f"the data covers only {100.0 * explored:.0f} % of the domain's free cells (coverage >= {level:g}, "
            f"maps.npz 'coverage'); at least {100 * MIN_EXPLORED_FRACTION:g} % is needed to support a map: "
            "more robots or a longer run (see the verdict's advice)")


def skipped_topics(log: RobotLog) -> str | None:
    """A line naming the robot topics of a ROS bag that were not read, and why."""
    skipped = log.metadata.get("skipped_topics")
    if not isinstance(skipped, dict) or not skipped:
        return None
    named = "; ".join(f"{t}: {why}" for t, why in sorted(skipped.items()))
    return f"ROS bag robot topics skipped ({named})"


def build_warnings(log: RobotLog, domain: Domain, result: MapResult) -> tuple[str, ...]:
    """Every warning line of a build from `log` in `domain`, in a fixed order."""
    free = _free_cells(domain, result.grid)
    lines = (domain_mismatch(log, domain), estimates_outside(log, domain, result.grid, free=free),
             thin_coverage(result, domain, free=free), skipped_topics(log))
    return tuple(line for line in lines if line)


def with_warnings(result: MapResult, log: RobotLog, domain: Domain) -> MapResult:
    """`result` with :func:`build_warnings` appended to its ``warnings``."""
    found = build_warnings(log, domain, result)
    if not found:
        return result
    return dataclasses.replace(result, warnings=tuple(result.warnings) + found)
