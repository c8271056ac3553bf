"""The regime sweep: one random regime per seed, the coverage of a run, and the report's groups.

An experiment with ``regime: per-seed`` draws, for every seed, one combination (robots,
duration, speed) uniformly from those its lists allow (``max_robot_seconds`` leaves out the
combinations with more robot-seconds); with ``random_domains`` every seed also gets its own
random domain (:func:`~swarmtopo.experiment.random_domain`). Both draws come from streams of
:class:`numpy.random.SeedSequence` spawned from the seed, independent of the simulation (which
takes the seed itself), so the domain and the regime of a seed never change with the other
seeds or the lists' order of runs.

The **coverage** of a run is the path the swarm travels per unit of free area,
``robots * duration * speed / free_area`` in robot-metres per m^2. The paper's simulations (50
robots for 160 s at 0.2 m/s on 2 m x 2 m domains) have 400 robot-m/m^2 before subtracting the
obstacles; a run with at least :data:`PAPER_LIKE_COVERAGE` is *paper-like*. Coverage counts
robot-metres, not their quality: the odometry drifts per metre a robot travels, so ten robots for
1,600 s have the coverage of 100 robots for 160 s and ten times the drift of each. The report
splits the paper-like runs by the path of each robot, ``duration * speed``: at most
:data:`PAPER_ROBOT_PATH_M` (the paper's 160 s at 0.2 m/s: its drift) or longer.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ._stats import wilson_interval

__all__ = ["PAPER_LIKE_COVERAGE", "PAPER_ROBOT_PATH_M", "REGIME_GROUP_KEYS", "allowed_combinations", "coverage", "draw_regime",
           "regime_groups", "seed_streams"]

#: Robot-metres per m^2 of free area of the paper's simulations: 50 robots x 160 s x 0.2 m/s / 4 m^2.
PAPER_LIKE_COVERAGE = 50 * 160 * 0.2 / 4.0
#: Metres one robot of the paper's simulations travels (160 s x 0.2 m/s), which sets its drift.
PAPER_ROBOT_PATH_M = 160 * 0.2
#: The rates of a group of the regime report, each with its count and Wilson 95 % interval.
_RATES = ("correct", "confident_wrong", "uncertain", "confident")
#: The columns of a group of the regime report (``summary.csv``).
REGIME_GROUP_KEYS: tuple[str, ...] = (
    "group", "runs", "errors",
    *(f"{r}{s}" for r in _RATES for s in ("", "_rate", "_low", "_high")),
    "mean_iou_correct", "iou_runs", "mean_keepout_iou_correct", "roadmap_cells_in_obstacles", "runs_with_roadmap_in_obstacles",
    "path_points_in_obstacles", "runs_with_path_points_in_obstacles",
    "planner_cells_in_obstacles", "runs_with_planner_cells_in_obstacles",
)


def seed_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """``(domain_rng, regime_rng)``: two independent generators spawned from `seed`.

    Examples
    --------
    >>> a, _ = seed_streams(3)
    >>> b, _ = seed_streams(3)
    >>> a.random() == b.random()
    True
    """
    children = np.random.SeedSequence(int(seed)).spawn(2)
    return np.random.default_rng(children[0]), np.random.default_rng(children[1])


def allowed_combinations(robots: Sequence[int], durations: Sequence[float], speeds: Sequence[float | None],
                         max_robot_seconds: float | None) -> list[tuple[int, float, float | None]]:
    """Every (robots, duration, speed) in list order, without those over `max_robot_seconds`.

    Examples
    --------
    >>> allowed_combinations([4, 300], [80.0, 1600.0], [0.2], 48000.0)
    [(4, 80.0, 0.2), (4, 1600.0, 0.2), (300, 80.0, 0.2)]
    """
    return [(n, t, v) for n, t, v in itertools.product(robots, durations, speeds)
            if max_robot_seconds is None or n * t <= max_robot_seconds * (1 + 1e-12)]


def draw_regime(seed: int, combinations: Sequence[tuple[int, float, float | None]]) -> tuple[int, float, float | None]:
    """The combination of a seed, drawn uniformly with the regime stream of :func:`seed_streams`."""
    _, rng = seed_streams(seed)
    return combinations[int(rng.integers(len(combinations)))]


def coverage(n_robots: int, duration: float, speed: float, free_area_m2: float) -> float:
    """Robot-metres travelled per m^2 of free area (NaN without free area).

    Examples
    --------
    >>> coverage(50, 160.0, 0.2, 4.0) == PAPER_LIKE_COVERAGE
    True
    """
    return n_robots * duration * speed / free_area_m2 if free_area_m2 > 0 else math.nan


# --------------------------------------------------------------------------- the report's groups


def _true(v: Any) -> bool:
    return v is True or v == "true"


def _finite(values: Iterable[Any]) -> list[float]:
    """The finite numbers among `values` (:func:`_number` of each)."""
    return [x for x in map(_number, values) if math.isfinite(x)]


def _number(v: Any) -> float:
    """`v` as a float (CSV text or a value), NaN when missing or not a number."""
    if v is None or isinstance(v, bool) or v == "":
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _group(name: str, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The counts, rates, intervals and totals of one group of runs."""
    n = len(rows)
    correct = [_true(r.get("count_correct")) for r in rows]
    verdict = [str(r.get("verdict") or "") for r in rows]
    flags = {
        "correct": correct,
        "confident_wrong": [v == "confident" and not c for v, c in zip(verdict, correct)],
        "uncertain": [v == "uncertain" for v in verdict],
        "confident": [v == "confident" for v in verdict],
    }
    g: dict[str, Any] = {"group": name, "runs": n, "errors": sum(1 for r in rows if r.get("error"))}
    for key, values in flags.items():
        k = sum(values)
        lo, hi = wilson_interval(k, n)
        g.update({key: k, f"{key}_rate": k / n if n else math.nan, f"{key}_low": lo, f"{key}_high": hi})
    ious = _finite(r.get("mean_iou") for r, c in zip(rows, correct) if c)
    g["mean_iou_correct"] = sum(ious) / len(ious) if ious else math.nan
    g["iou_runs"] = len(ious)
    # rows of older sweeps have no keep-out IoU: their only shapes were the keep-out ones
    keep = _finite(r.get("mean_keepout_iou", r.get("mean_iou")) for r, c in zip(rows, correct) if c)
    g["mean_keepout_iou_correct"] = sum(keep) / len(keep) if keep else math.nan
    for key, col in (("roadmap_cells_in_obstacles", "agvd_cells_in_obstacles"),
                     ("path_points_in_obstacles", "planning_points_in_obstacles"),
                     ("planner_cells_in_obstacles", "planner_cells_in_obstacles")):
        amounts = [_number(r.get(col)) for r in rows]
        g[key] = int(sum(v for v in amounts if math.isfinite(v)))
        g[f"runs_with_{key}"] = sum(1 for v in amounts if math.isfinite(v) and v > 0)
    planned = _finite(r.get("planning_success") for r in rows)
    g["planning_success"] = sum(planned) / len(planned) if planned else math.nan
    g["planning_runs"] = len(planned)
    return g


def _short_path(row: Mapping[str, Any]) -> bool:
    """Whether each robot of the run travels at most :data:`PAPER_ROBOT_PATH_M` (False without figures)."""
    return _number(row.get("duration_s")) * _number(row.get("speed_m_s")) <= PAPER_ROBOT_PATH_M * (1 + 1e-9)


def regime_groups(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The groups of the regime report: all runs, paper-like coverage or not, the paper-like runs
    whose robots travel at most :data:`PAPER_ROBOT_PATH_M` each (``duration_s * speed_m_s``: the
    paper's drift) and those whose robots travel farther, then each robot count.

    Each group (keys :data:`REGIME_GROUP_KEYS`) has, for ``correct`` (the number of obstacles
    is right), ``confident_wrong`` (verdict ``confident`` and the number wrong), ``uncertain``
    and ``confident``, the count, the rate and its Wilson 95 % interval; the mean IoU over the
    runs whose number of obstacles is right; the totals of roadmap (AGVD) cells and of
    planned-path points in true obstacles, with the number of runs that have any; and
    ``planning_success``, the mean over the runs with a figure (``planning_runs``) of the fraction
    of random start/goal pairs that planned (what keeping out of doubtful space costs). A run that
    failed with an error counts in ``runs`` and as wrong, neither confident nor uncertain.

    Examples
    --------
    >>> rows = [{"count_correct": True, "verdict": "confident", "robots": 50, "paper_like": True,
    ...          "duration_s": 160.0, "speed_m_s": 0.2,
    ...          "mean_iou": 0.9, "agvd_cells_in_obstacles": 0, "planning_points_in_obstacles": 0},
    ...         {"count_correct": False, "verdict": "confident", "robots": 4, "paper_like": False,
    ...          "mean_iou": 0.2, "agvd_cells_in_obstacles": 3, "planning_points_in_obstacles": 1}]
    >>> for g in regime_groups(rows):
    ...     print(g["group"], g["runs"], g["correct"], g["confident_wrong"], g["roadmap_cells_in_obstacles"])
    all runs 2 1 1 3
    paper-like coverage 1 1 0 0
    below paper-like coverage 1 0 1 3
    paper-like, paths <= 32 m per robot 1 1 0 0
    paper-like, longer paths 0 0 0 0
    4 robots 1 0 1 3
    50 robots 1 1 0 0
    """
    rows = list(rows)
    paper = [r for r in rows if _true(r.get("paper_like"))]
    below = [r for r in rows if not _true(r.get("paper_like"))]
    short = [r for r in paper if _short_path(r)]
    longer = [r for r in paper if not _short_path(r)]
    groups = [_group("all runs", rows), _group("paper-like coverage", paper),
              _group("below paper-like coverage", below),
              _group(f"paper-like, paths <= {PAPER_ROBOT_PATH_M:g} m per robot", short),
              _group("paper-like, longer paths", longer)]
    counts = sorted({int(_number(r.get("robots"))) for r in rows if math.isfinite(_number(r.get("robots")))})
    for n in counts:
        groups.append(_group(f"{n} robots", [r for r in rows if _number(r.get("robots")) == n]))
    return groups
