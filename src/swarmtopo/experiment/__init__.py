"""Experiments: rerun the paper's study over domains, robot counts, durations and seeds.

An experiment file (YAML) lists the sweep; every combination is one run (simulate, build,
evaluate against the true map). Runs are independent and seeded, so they are spread over
worker processes and the results do not depend on the number of workers (only the wall-clock
timing columns do). The output folder gets:

- ``results.csv``: one row per run (:data:`RUN_COLUMNS`);
- ``summary.csv`` and ``results.md``: one row per combination, aggregated over the seeds
  (success rate of ``N_O``, mean IoU, AGVD error, planning success, time, ...);
- ``success_vs_robots.png`` when the experiment sweeps the number of robots;
- the shortest duration that gives the correct map, in ``results.md``, when it sweeps durations;
- ``runs/<run>/`` with each run's ``summary.json``, ``maps.npz`` and ``evaluation.json``.

File format
-----------
::

    name: paper                      # optional, default: the file name
    description: ...                 # optional
    domains: [square-1, arena]       # preset names or domain files (relative to this file)
    robots: 50                       # an integer or a list of integers
    durations: [80, 160]             # seconds: a number or a list
    seeds: 10                        # N (seeds 0..N-1) or a list of integers
    speed: 0.2                       # optional, m/s: a number or a list
    simulation: {p_turn: 0.2}        # optional, further SimulationParams fields (fixed)
    build: {resolution: 0.02}        # optional, BuildParams flat keys (fixed; see BuildParams.flat)
    evaluation: {pairs: 100, seed: 0}  # optional, the planning metric
    success_threshold: 1.0           # optional, rate that counts as "gives the correct map"
    outputs: {maps: true, logs: false, figures: false, report: false}   # optional, per run

``seeds`` may also be a quoted range ``"A:B"`` (seeds A to B-1; quote it, YAML 1.1 reads some
unquoted ``a:b`` as base-60 numbers). :meth:`Experiment.with_seeds` and :func:`parse_seeds`
replace the seeds of a file (``--seeds A:B``).

The regime sweep
----------------
Three more fields turn an experiment into a sweep over random settings (the shipped
``regimes``)::

    random_domains: {width: [1.5, 4.0], n_obstacles: [1, 8], min_passage: 0.15}
                                     # instead of domains: a random domain per seed
                                     # (options of random_domain)
    regime: per-seed                 # one (robots, duration, speed) drawn per seed (default: grid,
                                     # every combination for every seed)
    max_robot_seconds: 48000         # leave out combinations with more robots x duration

A ``per-seed`` experiment's ``summary.csv`` and ``results.md`` hold the regime report
(:func:`regime_groups`, :func:`regime_table`): the fraction of runs whose number of obstacles is
right, confident and wrong, uncertain and confident, each with its Wilson 95 % interval
(:func:`wilson_interval`); the mean IoU where the number is right; and the roadmap cells and
planned-path points inside true obstacles; over all runs, the runs of paper-like coverage
(:data:`PAPER_LIKE_COVERAGE` robot-metres per m^2 of free area or more), those split by each
robot's path (at most :data:`PAPER_ROBOT_PATH_M`, the paper's drift, or longer) and per robot count.

Unknown keys, missing fields and values of the wrong type raise
:class:`~swarmtopo.errors.ParameterError` naming the file and the field.

Modules: ``_model`` (:class:`Experiment`, :class:`RunSpec`, the columns), ``_schema`` (finding,
reading and checking files), ``_worker`` (one run), ``_pool`` (the process pool),
``_aggregate`` (over the seeds), ``_tables`` (CSV and Markdown), ``_random_domain``
(:func:`random_domain`), ``_regimes`` (the per-seed draw, coverage and the report's groups),
``_stats`` (:func:`wilson_interval`); the figure is :func:`swarmtopo.plot.write_success_figure`.
"""

from ._aggregate import aggregate, shortest_durations
from ._model import RANDOM_DOMAIN, RUN_COLUMNS, TIMING_COLUMNS, Experiment, RunSpec
from ._pool import ExperimentResult, Progress, available_cores, run_experiment
from ._random_domain import OBSTACLE_KINDS, free_area, random_domain
from ._regimes import PAPER_LIKE_COVERAGE, PAPER_ROBOT_PATH_M, coverage, regime_groups
from ._schema import experiment_path, list_experiments, load_experiment, parse_experiment, parse_seeds
from ._stats import wilson_interval
from ._tables import markdown_table, regime_table, write_results
from ._worker import run_domain, run_one

__all__ = [
    "OBSTACLE_KINDS",
    "PAPER_LIKE_COVERAGE",
    "PAPER_ROBOT_PATH_M",
    "RANDOM_DOMAIN",
    "RUN_COLUMNS",
    "TIMING_COLUMNS",
    "Experiment",
    "ExperimentResult",
    "Progress",
    "RunSpec",
    "aggregate",
    "available_cores",
    "coverage",
    "experiment_path",
    "free_area",
    "list_experiments",
    "load_experiment",
    "markdown_table",
    "parse_experiment",
    "parse_seeds",
    "random_domain",
    "regime_groups",
    "regime_table",
    "run_domain",
    "run_experiment",
    "run_one",
    "shortest_durations",
    "wilson_interval",
    "write_results",
]
