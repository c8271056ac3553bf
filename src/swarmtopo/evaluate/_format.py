"""The short plain-text evaluation table (``swarmtopo evaluate`` and the HTML report)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ._result import Evaluation

__all__ = ["evaluation_rows", "format_evaluation"]


def _fmt(v: Any, spec: str = ".3f") -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else format(v, spec)
    return str(v)


def evaluation_rows(ev: Evaluation | Mapping[str, Any]) -> list[tuple[str, str]]:
    """``(metric, value)`` rows of the short evaluation table (from an Evaluation or its dict)."""
    d = ev.to_dict() if isinstance(ev, Evaluation) else dict(ev)

    def g(k: str) -> Any:
        v = d.get(k)
        return math.nan if v is None and k not in ("nees", "narrowest_passage_crossed") else v

    iou = ", ".join(_fmt(x if x is not None else math.nan, ".2f") for x in d.get("iou") or []) or "-"
    planned = d.get("planning_planned", 0)
    pairs = d.get("planning_pairs", 0)
    errors = " / ".join(_fmt(g(k), ".4f") for k in ("agvd_error_mean_m", "agvd_error_p95_m", "agvd_error_max_m"))
    return [
        ("obstacles (map / true)", f"{d.get('n_obstacles')} / {d.get('true_obstacles')}"
                                   f" ({'correct' if d.get('count_correct') else 'wrong'})"),
        ("segmentation IoU per obstacle", iou),
        ("mean IoU", _fmt(g("mean_iou"))),
        ("mean IoU of the keep-out shapes", _fmt(g("mean_keepout_iou"))),
        ("AGVD error mean / p95 / max [m]", errors),
        ("AGVD cells in true obstacles", f"{d.get('agvd_cells_in_obstacles')} of {d.get('agvd_cells')}"),
        ("true-obstacle cells plans may cross", _fmt(d.get("planner_cells_in_obstacles"))),
        ("AGVD min clearance [m]", _fmt(g("agvd_min_clearance_m"), ".4f")),
        ("AGVD Betti (b0, b1)", str(tuple(d.get("agvd_betti") or ()))),
        ("AGVD loops match obstacles", _fmt(d.get("agvd_topology_ok"))),
        ("planning success", f"{_fmt(g('planning_success'))} ({planned}/{pairs}, {d.get('planning_method')})"),
        ("planned paths collision-free", f"{_fmt(g('planning_safe'))} ({d.get('planning_safe_paths')}/{planned})"),
        ("true free area taken for obstacle", _fmt(g("free_as_obstacle_fraction"))),
        ("narrowest passage [m] / AGVD through it", f"{_fmt(g('narrowest_passage_m'))} / "
                                                    f"{_fmt(d.get('narrowest_passage_crossed'))}"),
        ("NEES (2 dof, ideal 2)", _fmt(d.get("nees"))),
    ]


def format_evaluation(ev: Evaluation | Mapping[str, Any]) -> str:
    """The short plain-text table that ``swarmtopo evaluate`` prints."""
    rows = evaluation_rows(ev)
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k.ljust(w)}  {v}" for k, v in rows)
