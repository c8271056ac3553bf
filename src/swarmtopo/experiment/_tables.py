"""The tables of an experiment: ``results.csv``, ``summary.csv`` and ``results.md``."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from .._io import atomic_write
from ..plot import write_success_figure
from ._aggregate import GROUP_KEYS, shortest_durations
from ._model import RUN_COLUMNS, Experiment
from ._regimes import PAPER_LIKE_COVERAGE, PAPER_ROBOT_PATH_M, REGIME_GROUP_KEYS

__all__ = ["markdown_table", "regime_table", "write_results"]

_FIGURE = "success_vs_robots.png"
_LEGEND = ("Rates and means are over the seeds. *N_O correct*: the number of obstacles found equals the true "
           "number; *map correct*: also the AGVD's loops enclose the true obstacles one to one; *mean IoU*: of "
           "the true obstacles with their best-matching obstacle of the map's best-estimate shapes "
           "(`maps.npz` `estimate`); *AGVD error*: "
           "mean distance from the AGVD cells to the true GVD; *planning*: fraction of random start/goal pairs "
           "planned on the roadmap; *safe paths*: fraction of those paths free of collisions with the true "
           "obstacles; *free → obstacle*: fraction of the true free area the map takes for obstacle; "
           "*gap crossed*: fraction of runs whose AGVD runs through the narrowest passage of the true map; "
           "*time*: wall-clock seconds per run (simulate, build, evaluate).")


def _cell(v: Any, spec: str = ".3f") -> str:
    """A CSV or Markdown cell: empty for None and NaN, ``true``/``false``, floats by `spec`
    (``"repr"``: the shortest exact form)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else (repr(v) if spec == "repr" else format(v, spec))
    return str(v)


def _csv_text(columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c), "repr") for c in columns])
    return buf.getvalue()


def _write_text(path: Path, text: str) -> Path:
    def write(fh: IO[Any]) -> None:
        fh.write(text.encode("utf-8"))

    return atomic_write(path, write, binary=True)


def _md(v: Any, spec: str = ".3f") -> str:
    s = _cell(v, spec)
    return s if s else "–"


def _shows_speed(exp: Experiment) -> bool:
    return exp.speeds != (None,)


_REGIME_LEGEND = (
    "One random regime per seed. Rates are over the runs of the group, with their Wilson 95 % "
    "intervals in brackets and the counts in parentheses. *N_O correct*: the number of obstacles found "
    "equals the true number; *confident & wrong*: the verdict is `confident` and the number is wrong; "
    "*uncertain*, *confident*: the build's verdict; *mean IoU*: mean over the runs whose number is right "
    "of the mean IoU of the true obstacles with their best-matching obstacle of the map's best-estimate "
    "shapes (`maps.npz` `estimate`); *keep-out IoU*: the same of the keep-out shapes (`obstacles`), which "
    "hold the estimates and on which the roadmap is built; *roadmap cells "
    "in obstacles*: AGVD cells inside true obstacles, summed over the runs (runs with any in "
    "parentheses); *path points in obstacles*: points of the planned paths (waypoints and every half "
    "cell along them) inside true obstacles, summed (runs with any); *cells plans may cross in "
    "obstacles*: true-obstacle cells among the cells the planner's paths may cross away from their ends "
    "(free and clear of the margin: the roadmap's and the connectors'), whatever pairs are drawn, summed "
    "(runs with any); *pairs planned*: the mean over the "
    "runs of the fraction of random start/goal pairs in true free space that planned on the roadmap (it "
    "refuses a start or goal in unknown space). *Coverage*: robots x duration x "
    f"speed per m^2 of free area; paper-like: at least {PAPER_LIKE_COVERAGE:g} robot-m/m^2 (50 robots "
    "x 160 s x 0.2 m/s per 4 m^2); *paths per robot*: duration x speed, against the paper's "
    f"{PAPER_ROBOT_PATH_M:g} m (the odometry drifts per metre). A run that failed with an error counts as wrong.")


def _rate_cell(g: Mapping[str, Any], key: str) -> str:
    """``"0.950 [0.912, 0.973] (190/200)"``; ``"–"`` for an empty group."""
    if not g["runs"]:
        return "–"
    return (f"{_md(g[f'{key}_rate'], '.3f')} [{_md(g[f'{key}_low'], '.3f')}, {_md(g[f'{key}_high'], '.3f')}] "
            f"({g[key]}/{g['runs']})")


def regime_table(groups: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown table of the regime report (the groups of :func:`regime_groups`)."""
    head = ["runs", "group", "N_O correct", "confident & wrong", "uncertain", "confident", "mean IoU (N_O correct)",
            "keep-out IoU", "roadmap cells in obstacles", "path points in obstacles",
            "cells plans may cross in obstacles", "pairs planned"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for g in groups:
        err = f" ({g['errors']} error{'s' if g['errors'] != 1 else ''})" if g["errors"] else ""
        cells = [f"{g['runs']}{err}", str(g["group"])] + [
            _rate_cell(g, k) for k in ("correct", "confident_wrong", "uncertain", "confident")] + [
            f"{_md(g['mean_iou_correct'])} ({g['iou_runs']})" if g["iou_runs"] else "–",
            _md(g["mean_keepout_iou_correct"]) if g["iou_runs"] else "–",
            f"{g['roadmap_cells_in_obstacles']} ({g['runs_with_roadmap_cells_in_obstacles']})",
            f"{g['path_points_in_obstacles']} ({g['runs_with_path_points_in_obstacles']})",
            f"{g['planner_cells_in_obstacles']} ({g['runs_with_planner_cells_in_obstacles']})",
            _md(g["planning_success"], ".2f") if g["planning_runs"] else "–"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_table(exp: Experiment, groups: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown table of ``results.md``: per combination, or the regime report (``per-seed``)."""
    if exp.regime == "per-seed":
        return regime_table(groups)
    show_speed = len(exp.speeds) > 1 or _shows_speed(exp)
    head = ["domain", "robots", "T [s]"] + (["v [m/s]"] if show_speed else []) + [
        "runs", "N_O correct", "map correct", "mean IoU", "AGVD error [m]", "planning", "safe paths",
        "free → obstacle", "gap crossed", "time [s]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for g in groups:
        runs = g["runs"]
        cells = [str(g["domain"]), str(g["robots"]), f"{g['duration_s']:g}"]
        if show_speed:
            cells.append(_md(g["speed_m_s"], "g"))
        err = f" ({g['errors']} error{'s' if g['errors'] != 1 else ''})" if g["errors"] else ""
        cells += [
            f"{runs}{err}",
            f"{_md(g['count_correct_rate'], '.2f')} ({round(g['count_correct_rate'] * runs)}/{runs})",
            f"{_md(g['map_correct_rate'], '.2f')}",
            _md(g["mean_iou"]),
            _md(g["agvd_error_mean_m"], ".4f"),
            _md(g["planning_success"], ".2f"),
            _md(g["planning_safe"], ".2f"),
            _md(g["free_as_obstacle_fraction"], ".3f"),
            _md(g["gap_crossed_rate"], ".2f"),
            _md(g["time_total_s"], ".1f"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _shortest_section(exp: Experiment, groups: Sequence[Mapping[str, Any]]) -> list[str]:
    """The ``results.md`` section on the shortest duration that gives the correct map."""
    speed = _shows_speed(exp)
    md = ["", "## Shortest duration giving the correct map", "",
          f"The shortest tested duration from which on the map is correct in at least "
          f"{exp.success_threshold:.0%} of the seeds (for it and every longer tested duration).", "",
          "| domain | robots | " + ("v [m/s] | " if speed else "") + "shortest T [s] | map-correct rate per T |",
          "|---|---|" + ("---|" if speed else "") + "---|---|"]
    for s in shortest_durations(exp, groups):
        rates = ", ".join(f"{t:g} s: {r:.2f}" for t, r in s["rates"].items())
        best = "not reached" if s["shortest_duration_s"] is None else f"{s['shortest_duration_s']:g}"
        md.append(f"| {s['domain']} | {s['robots']} | " + (f"{_md(s['speed_m_s'], 'g')} | " if speed else "")
                  + f"{best} | {rates} |")
    return md


def _seed_text(seeds: Sequence[int]) -> str:
    """``"seeds 1000-1199"`` for a range, else the list."""
    s = sorted(seeds)
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"seeds {s[0]}-{s[-1]}"
    return "seeds " + ", ".join(map(str, s))


def _counts_line(exp: Experiment, rows: Sequence[Mapping[str, Any]]) -> str:
    """``"8 runs: 1 domain(s) × 2 robot count(s) × ..."`` with the number of failed runs."""
    n_err = sum(1 for r in rows if r.get("error"))
    if exp.regime == "per-seed":
        where = "a random domain per seed" if exp.random_domains is not None else f"{len(exp.domains)} domain(s)"
        cap = "" if exp.max_robot_seconds is None else f", at most {exp.max_robot_seconds:g} robot-seconds"
        failed = f"; {n_err} failed with an error (see results.csv)" if n_err else ""
        return (f"{len(rows)} run{'' if len(rows) == 1 else 's'}: {where}, one of {len(exp.combinations)} "
                f"(robots, duration, speed) combinations{cap} drawn per seed; {_seed_text(exp.seeds)}{failed}.")
    counts = [f"{len(exp.domains)} domain(s)", f"{len(exp.robots)} robot count(s)",
              f"{len(exp.durations)} duration(s)"] + ([f"{len(exp.speeds)} speeds"] if len(exp.speeds) > 1 else []) \
        + [f"{len(exp.seeds)} seed(s)"]
    failed = f"; {n_err} failed with an error (see results.csv)" if n_err else ""
    return f"{len(rows)} run{'' if len(rows) == 1 else 's'}: {' × '.join(counts)}{failed}."


def write_results(exp: Experiment, rows: Sequence[Mapping[str, Any]], groups: Sequence[Mapping[str, Any]],
                  out_dir: str | Path) -> dict[str, Path]:
    """Write ``results.csv``, ``summary.csv``, ``results.md`` (and the figure) into `out_dir`.

    Returns
    -------
    dict of str to Path
        ``csv``, ``summary``, ``markdown`` and, when the experiment sweeps the number of robots,
        ``figure``.
    """
    out = Path(out_dir)
    files: dict[str, Path] = {}
    files["csv"] = _write_text(out / "results.csv", _csv_text(RUN_COLUMNS, rows))
    per_seed = exp.regime == "per-seed"
    gcols = list(groups[0].keys()) if groups else list(REGIME_GROUP_KEYS if per_seed else GROUP_KEYS)
    files["summary"] = _write_text(out / "summary.csv", _csv_text(gcols, groups))
    md = [f"# Experiment `{exp.name}`", ""]
    if exp.description:
        md += [exp.description.strip(), ""]
    md += [_counts_line(exp, rows), "", markdown_table(exp, groups), "", _REGIME_LEGEND if per_seed else _LEGEND]
    if per_seed:
        files["markdown"] = _write_text(out / "results.md", "\n".join(md) + "\n")
        return files
    if len(exp.robots) > 1 and groups:
        files["figure"] = write_success_figure(groups, out / _FIGURE, n_seeds=len(exp.seeds),
                                               show_speed=len(exp.speeds) != 1)
        md += ["", f"![success rate of N_O against the number of robots]({_FIGURE})"]
    if len(exp.durations) > 1 and groups:
        md += _shortest_section(exp, groups)
    files["markdown"] = _write_text(out / "results.md", "\n".join(md) + "\n")
    return files
