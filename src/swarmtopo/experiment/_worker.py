"""One run of an experiment (:func:`run_one`): simulate, build, evaluate; one ``results.csv`` row."""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..domain import Domain, load_domain
from ..errors import SwarmtopoError
from ..evaluate import Evaluation, evaluate_output, write_evaluation
from ..logs import write_log
from ..outputs import LOG, MAPS
from ..pipeline import build_map, write_outputs
from ..report import write_report
from ..swarm import SimulationParams, simulate
from ._model import RUN_COLUMNS, RunSpec
from ._random_domain import free_area, random_domain
from ._regimes import PAPER_LIKE_COVERAGE, coverage, seed_streams
from ._schema import build_params, sim_params

__all__ = ["init_worker", "run_domain", "run_one"]

#: The ``evaluation.json`` keys copied into a row as they are.
_EVALUATION_COLUMNS = ("true_obstacles", "n_obstacles", "count_correct", "map_correct", "mean_iou", "mean_keepout_iou",
                       "agvd_error_mean_m", "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells",
                       "agvd_cells_in_obstacles", "agvd_min_clearance_m", "agvd_topology_ok", "planning_success",
                       "planning_safe", "planning_method", "nees", "free_as_obstacle_fraction",
                       "obstacle_as_free_fraction", "narrowest_passage_m", "narrowest_passage_crossed",
                       "planning_points_in_obstacles", "planner_cells_in_obstacles")


def _nan_row(spec: RunSpec) -> dict[str, Any]:
    """The row of a run that has not produced anything yet (NaN metrics, a failed map)."""
    speed = SimulationParams().speed if spec.speed is None else spec.speed
    row: dict[str, Any] = {c: math.nan for c in RUN_COLUMNS}
    row.update(run=spec.run, domain=spec.domain_label, robots=spec.n_robots, duration_s=spec.duration,
               speed_m_s=float(speed), seed=spec.seed, count_correct=False, map_correct=False,
               agvd_topology_ok=False, narrowest_passage_crossed=None, planning_method="", verdict="",
               paper_like=False, error="")
    return row


def run_domain(spec: RunSpec) -> Domain:
    """The domain of a run: its random domain (from the domain stream of its seed) or its file/preset."""
    if spec.random_domain is None:
        return load_domain(spec.domain)
    rng, _ = seed_streams(spec.seed)
    return random_domain(rng, **dict(spec.random_domain), name=f"{spec.domain_label}-{spec.seed}")


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Simulate, build and evaluate one run; returns its ``results.csv`` row as a dict.

    A :class:`~swarmtopo.errors.SwarmtopoError` raised by a stage is recorded in the ``error``
    column (the run then counts as a failure); other exceptions propagate.
    """
    row = _nan_row(spec)
    t_start = time.perf_counter()
    tmp: str | None = None
    try:
        if spec.run_dir is None:
            tmp = tempfile.mkdtemp(prefix="swarmtopo-run-")
        _run_stages(spec, Path(spec.run_dir or str(tmp)), row)
    except SwarmtopoError as err:
        row["error"] = f"{type(err).__name__}: {err}"
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    row["time_total_s"] = time.perf_counter() - t_start
    return {c: row.get(c) for c in RUN_COLUMNS}


def _run_stages(spec: RunSpec, out: Path, row: dict[str, Any]) -> None:
    """The stages of :func:`run_one`, writing into `out` and filling `row` as they go."""
    outputs = dict(spec.outputs)
    domain = run_domain(spec)
    params = sim_params(spec.n_robots, spec.duration, spec.speed, dict(spec.simulation))
    row["speed_m_s"] = float(params.speed)
    area = free_area(domain)
    row["free_area_m2"] = area
    row["robot_m_per_m2"] = coverage(params.n_robots, params.duration, params.speed, area)
    row["paper_like"] = bool(row["robot_m_per_m2"] >= PAPER_LIKE_COVERAGE * (1 - 1e-9))
    t0 = time.perf_counter()
    log = simulate(domain, params, rng=spec.seed)
    row["time_simulate_s"] = time.perf_counter() - t0
    row["records"] = len(log)
    t0 = time.perf_counter()
    result = build_map(log, domain, build_params(dict(spec.build)))
    row["time_build_s"] = time.perf_counter() - t0
    row["delta_opt"] = None if result.barcode is None else float(result.barcode.delta_opt)
    summary = result.summary()
    row["verdict"] = str(summary.get("verdict") or "")
    row["n_obstacles_confidence"] = summary.get("n_obstacles_confidence")
    write_outputs(result, out, figures=bool(outputs.get("figures", False)))
    t0 = time.perf_counter()
    ev = evaluate_output(out, domain=domain, log=log, n_pairs=spec.pairs, seed=spec.planning_seed)
    row["time_evaluate_s"] = time.perf_counter() - t0
    write_evaluation(ev, out)
    if outputs.get("logs", False):
        write_log(log, out / LOG)
    if outputs.get("report", False):
        write_report(out, domain=domain, log=log)
    if spec.run_dir is not None and not outputs.get("maps", True):
        (out / MAPS).unlink(missing_ok=True)
    row.update(_evaluation_columns(ev))


def _evaluation_columns(ev: Evaluation) -> Mapping[str, Any]:
    d = ev.to_dict()
    cols = {key: d[key] for key in _EVALUATION_COLUMNS}
    cols["agvd_b0"], cols["agvd_b1"] = d["agvd_betti"]
    return cols


def init_worker(threads: int) -> None:
    """Initializer of a worker process: numba's thread count (the cores shared by the workers)."""
    try:
        import numba  # lazy: only worker processes set numba's threads

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    except Exception:  # pragma: no cover - numba missing or refusing: keep its default
        pass
