"""Running an experiment: its runs in this process or spread over a pool of worker processes."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._validate import check_int
from ._aggregate import aggregate
from ._model import Experiment, RunSpec
from ._regimes import regime_groups
from ._resume import ROWS_FILE, finished_rows, record_row
from ._schema import load_experiment
from ._tables import write_results
from ._worker import init_worker, run_one

__all__ = ["ExperimentResult", "Progress", "available_cores", "run_experiment"]

#: ``progress(runs_done, runs_total)``.
Progress = Callable[[int, int], None]
Runner = Callable[[RunSpec], dict[str, Any]]


def available_cores() -> int:
    """CPU cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class ExperimentResult:
    """The rows of an experiment and the files written.

    Attributes
    ----------
    experiment : Experiment
    rows : tuple of dict
        One per run, in run order (``results.csv``).
    groups : tuple of dict
        One per combination, aggregated over seeds (``summary.csv``); for a ``per-seed``
        experiment, the groups of the regime report (:func:`regime_groups`).
    files : dict of str to Path
        ``csv``, ``summary``, ``markdown`` and, when drawn, ``figure``.
    """

    experiment: Experiment
    rows: tuple[dict[str, Any], ...]
    groups: tuple[dict[str, Any], ...]
    files: Mapping[str, Path]


def run_experiment(experiment: Experiment | str | Path, out_dir: str | Path, *, jobs: int | None = None,
                   progress: Progress | None = None, runner: Runner | None = None,
                   resume: bool = False) -> ExperimentResult:
    """Run every combination of an experiment and write its tables.

    Parameters
    ----------
    experiment : Experiment, str or Path
        The experiment, its file or a shipped name.
    out_dir : str or Path
        Output folder (created).
    jobs : int, optional
        Worker processes; default the available cores, never more than the runs. 1 runs in
        this process. Results do not depend on it (timing columns aside).
    progress : callable, optional
        ``progress(runs_done, runs_total)`` after each finished run.
    runner : callable, optional
        The function run per :class:`RunSpec` (default :func:`run_one`); it must be picklable
        (a module-level function) for ``jobs > 1``.
    resume : bool, keyword-only
        Skip the runs already finished in `out_dir` with the same settings (their rows are
        kept in ``runs.jsonl``, :mod:`._resume`) and run only the others; default False
        starts afresh.

    Returns
    -------
    ExperimentResult

    Raises
    ------
    ParameterError
        For `jobs` that is not a positive integer, and as :func:`load_experiment`.
    """
    exp = experiment if isinstance(experiment, Experiment) else load_experiment(experiment)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = exp.runs(out)
    fn = runner or run_one
    cores = available_cores()
    jobs = check_int(cores if jobs is None else jobs, "jobs", low=1)
    done = finished_rows(out, specs) if resume else {}
    if not resume:
        (out / ROWS_FILE).unlink(missing_ok=True)
    todo = [s for s in specs if s.index not in done]
    tally = _Tally(out, len(specs), len(done), progress)
    jobs = min(jobs, max(1, len(todo)))
    if jobs == 1:
        rows = _run_serial(fn, todo, tally)
    else:
        rows = _run_parallel(fn, todo, tally, jobs=jobs, threads=max(1, cores // jobs))
    by_index = {**done, **{s.index: r for s, r in zip(todo, rows) if r is not None}}
    final = tuple(by_index[s.index] for s in specs if s.index in by_index)
    groups = tuple(regime_groups(final) if exp.regime == "per-seed" else aggregate(final))
    files = write_results(exp, final, groups, out)
    return ExperimentResult(exp, final, groups, files)


class _Tally:
    """Counts finished runs (those resumed included) for `progress` and records each row (``runs.jsonl``)."""

    def __init__(self, out: Path, total: int, done: int, progress: Progress | None) -> None:
        self.out, self.total, self.done, self.progress = out, total, done, progress
        if progress is not None:
            progress(done, total)

    def finished(self, spec: RunSpec, row: dict[str, Any]) -> None:
        record_row(self.out, spec, row)
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total)


def _run_serial(fn: Runner, specs: Sequence[RunSpec], tally: _Tally) -> list[dict[str, Any] | None]:
    rows: list[dict[str, Any] | None] = [None] * len(specs)
    for i, spec in enumerate(specs):
        rows[i] = row = fn(spec)
        tally.finished(spec, row)
    return rows


def _run_parallel(fn: Runner, specs: Sequence[RunSpec], tally: _Tally, *, jobs: int,
                  threads: int) -> list[dict[str, Any] | None]:
    """The runs over `jobs` worker processes of `threads` numba threads each, rows in run order."""
    rows: list[dict[str, Any] | None] = [None] * len(specs)
    # spawn, not fork: the parent may hold numba/OpenMP threads, which fork does not copy safely
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=init_worker, initargs=(threads,))
    try:
        futures = {pool.submit(fn, spec): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            i = futures[fut]
            rows[i] = row = fut.result()
            tally.finished(specs[i], row)
    except BaseException:
        # an interrupt or a failed run: drop the queued runs instead of finishing them
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return rows
