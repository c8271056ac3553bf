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
    build: {resolution: 0.02}        # optional, BuildParams fields (fixed)
    evaluation: {pairs: 100, seed: 0}  # optional, the planning metric
    success_threshold: 1.0           # optional, rate that counts as "gives the correct map"
    outputs: {maps: true, logs: false, figures: false, report: false}   # optional, per run

Unknown keys, missing fields and values of the wrong type raise
:class:`~swarmtopo.errors.ParameterError` naming the file and the field.
"""

from __future__ import annotations

import csv
import io
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from importlib import resources
from numbers import Integral, Real
from pathlib import Path
from typing import Any

from ._io import atomic_write
from .errors import DomainError, ParameterError, SwarmtopoError

__all__ = [
    "Experiment",
    "RunSpec",
    "ExperimentResult",
    "RUN_COLUMNS",
    "TIMING_COLUMNS",
    "list_experiments",
    "experiment_path",
    "load_experiment",
    "parse_experiment",
    "run_experiment",
    "run_one",
    "aggregate",
    "shortest_durations",
    "available_cores",
    "write_results",
    "markdown_table",
]

#: Columns of ``results.csv``, in order.
RUN_COLUMNS: tuple[str, ...] = (
    "run", "domain", "robots", "duration_s", "speed_m_s", "seed",
    "true_obstacles", "n_obstacles", "count_correct", "map_correct", "mean_iou",
    "agvd_error_mean_m", "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells", "agvd_cells_in_obstacles",
    "agvd_min_clearance_m", "agvd_b0", "agvd_b1", "agvd_topology_ok",
    "planning_success", "planning_safe", "planning_method", "nees",
    "free_as_obstacle_fraction", "obstacle_as_free_fraction", "narrowest_passage_m", "narrowest_passage_crossed",
    "delta_opt", "records", "time_simulate_s", "time_build_s", "time_evaluate_s", "time_total_s", "error",
)
#: The columns that depend on the machine (wall-clock seconds), not on the seeds.
TIMING_COLUMNS: tuple[str, ...] = ("time_simulate_s", "time_build_s", "time_evaluate_s", "time_total_s")

_TOP_KEYS = ("name", "description", "domains", "robots", "durations", "seeds", "speed", "simulation", "build",
             "evaluation", "success_threshold", "outputs")
_REQUIRED = ("domains", "robots", "durations", "seeds")
_SWEPT = ("n_robots", "duration", "speed")
_OUTPUT_KEYS = {"maps": True, "logs": False, "figures": False, "report": False}
_EVAL_KEYS = ("pairs", "seed")
_GROUP = ("domain", "robots", "duration_s", "speed_m_s")

Progress = Callable[[int, int], None]


# --------------------------------------------------------------------------- the experiment


@dataclass(frozen=True)
class RunSpec:
    """One run of an experiment: everything a worker process needs (picklable).

    Attributes
    ----------
    index : int
        Position in the experiment's run list (the row order of ``results.csv``).
    run : str
        Run name (folder under ``runs/``).
    domain : str
        Preset name or absolute path of the domain file.
    domain_label : str
        Short domain name for tables.
    n_robots : int
    duration : float
        Seconds.
    speed : float or None
        m/s; None keeps the simulation default.
    seed : int
        Seed of the simulation.
    simulation, build : tuple of (str, value)
        Further SimulationParams / BuildParams fields (sorted by name).
    pairs, planning_seed : int
        The planning metric's start/goal pairs.
    run_dir : str or None
        Folder for the run's outputs; None: a temporary folder, removed afterwards.
    outputs : tuple of (str, bool)
        Which per-run outputs to keep besides maps (logs, figures, report).
    """

    index: int
    run: str
    domain: str
    domain_label: str
    n_robots: int
    duration: float
    speed: float | None
    seed: int
    simulation: tuple[tuple[str, Any], ...] = ()
    build: tuple[tuple[str, Any], ...] = ()
    pairs: int = 100
    planning_seed: int = 0
    run_dir: str | None = None
    outputs: tuple[tuple[str, bool], ...] = ()


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file.

    Attributes
    ----------
    name, description : str
    source : str
        The file it was read from.
    domains : tuple of str
        Preset names or absolute domain paths.
    robots : tuple of int
    durations : tuple of float
        Seconds.
    speeds : tuple of float or None
        m/s; ``(None,)`` keeps the simulation default.
    seeds : tuple of int
    simulation, build : dict
        Fixed SimulationParams / BuildParams fields.
    pairs, planning_seed : int
    success_threshold : float
    outputs : dict of str to bool
    """

    name: str
    description: str
    source: str
    domains: tuple[str, ...]
    robots: tuple[int, ...]
    durations: tuple[float, ...]
    speeds: tuple[float | None, ...]
    seeds: tuple[int, ...]
    simulation: Mapping[str, Any] = field(default_factory=dict)
    build: Mapping[str, Any] = field(default_factory=dict)
    pairs: int = 100
    planning_seed: int = 0
    success_threshold: float = 1.0
    outputs: Mapping[str, bool] = field(default_factory=lambda: dict(_OUTPUT_KEYS))

    @property
    def n_runs(self) -> int:
        return len(self.domains) * len(self.robots) * len(self.durations) * len(self.speeds) * len(self.seeds)

    def runs(self, out_dir: str | Path | None = None) -> list[RunSpec]:
        """Every combination, in the order domain, robots, duration, speed, seed."""
        specs = []
        labels = _domain_labels(self.domains)
        sim = tuple(sorted(self.simulation.items()))
        build = tuple(sorted(self.build.items()))
        outputs = tuple(sorted(self.outputs.items()))
        keep = bool(self.outputs.get("maps", True)) or any(
            self.outputs.get(k, False) for k in ("logs", "figures", "report"))
        for dom in self.domains:
            for n in self.robots:
                for t in self.durations:
                    for v in self.speeds:
                        for s in self.seeds:
                            vtag = "" if v is None else f"-v{v:g}"
                            run = f"{labels[dom]}-r{n}-T{t:g}{vtag}-s{s}"
                            run_dir = None if out_dir is None or not keep else str(Path(out_dir) / "runs" / run)
                            specs.append(RunSpec(len(specs), run, dom, labels[dom], n, t, v, s, sim, build,
                                                 self.pairs, self.planning_seed, run_dir, outputs))
        return specs


def _domain_labels(domains: Sequence[str]) -> dict[str, str]:
    labels: dict[str, str] = {}
    for d in domains:
        base = Path(d).stem if ("/" in d or d.endswith((".yaml", ".yml"))) else d
        label, k = base, 2
        while label in labels.values():
            label, k = f"{base}-{k}", k + 1
        labels[d] = label
    return labels


# --------------------------------------------------------------------------- loading


def list_experiments() -> dict[str, str]:
    """Shipped experiments: ``{name: first comment line}``, sorted by name."""
    out = {}
    folder = resources.files("swarmtopo").joinpath("experiments")
    for entry in sorted(folder.iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".yaml"):
            first = entry.read_text(encoding="utf-8").splitlines()[:1]
            out[entry.name[:-5]] = first[0].lstrip("# ").strip() if first and first[0].startswith("#") else ""
    return out


def experiment_path(spec: str | Path) -> Path:
    """The file of an experiment: an existing path, or the name of a shipped experiment."""
    text = str(spec)
    path = Path(text)
    if path.exists():
        return path
    if not path.suffix and "/" not in text:
        entry = resources.files("swarmtopo").joinpath("experiments", f"{text}.yaml")
        if entry.is_file():
            return Path(str(entry))
        raise ParameterError(f"unknown experiment {text!r}: expected a YAML file or one of "
                             f"{', '.join(list_experiments())}")
    raise ParameterError(f"{path}: no such experiment file (shipped experiments: {', '.join(list_experiments())})")


def load_experiment(spec: str | Path) -> Experiment:
    """Read and validate an experiment file (a path or a shipped name such as ``"paper"``).

    Raises
    ------
    ParameterError
        For a missing file, malformed YAML, unknown keys, missing fields or bad values; the
        message names the file and the field.
    DomainError
        For a domain that cannot be loaded (the message names the file and the field too).
    """
    import yaml

    path = experiment_path(spec)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"{path}: cannot read experiment file: {err}") from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ParameterError(f"{path}:{where} malformed YAML: {getattr(err, 'problem', err)}") from err
    return parse_experiment(data, source=path)


def parse_experiment(data: Any, *, source: str | Path = "<experiment>") -> Experiment:
    """Validate the parsed YAML of an experiment (see the module docstring for the format).

    Relative domain paths are resolved against the folder of `source`.
    """
    src = str(source)
    if not isinstance(data, dict):
        raise ParameterError(f"{src}: expected a YAML mapping at the top level, got {type(data).__name__}")
    unknown = sorted(set(map(str, data)) - set(_TOP_KEYS))
    if unknown:
        raise ParameterError(f"{src}: unknown field(s) {', '.join(map(repr, unknown))}; "
                             f"allowed: {', '.join(_TOP_KEYS)}")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ParameterError(f"{src}: missing field(s) {', '.join(map(repr, missing))} "
                             f"(required: {', '.join(_REQUIRED)})")
    name = _string(data.get("name", Path(src).stem), src, "name")
    description = _string(data.get("description", ""), src, "description")
    base = Path(src).parent if Path(src).exists() else Path.cwd()
    domains = tuple(_domain_spec(d, src, f"domains[{i}]", base)
                    for i, d in enumerate(_as_list(data["domains"], src, "domains")))
    robots = tuple(_int(v, src, f"robots[{i}]" if isinstance(data["robots"], list) else "robots", minimum=1)
                   for i, v in enumerate(_as_list(data["robots"], src, "robots")))
    durations = tuple(_number(v, src, _item("durations", data, i), positive=True)
                      for i, v in enumerate(_as_list(data["durations"], src, "durations")))
    seeds_raw = data["seeds"]
    if isinstance(seeds_raw, list):
        seeds = tuple(_int(v, src, f"seeds[{i}]", minimum=0) for i, v in enumerate(seeds_raw))
        if not seeds:
            raise ParameterError(f"{src}: field 'seeds': expected at least one seed")
        if len(set(seeds)) != len(seeds):
            raise ParameterError(f"{src}: field 'seeds': seeds repeat: {list(seeds)}")
    else:
        seeds = tuple(range(_int(seeds_raw, src, "seeds", minimum=1)))
    if "speed" in data:
        speeds: tuple[float | None, ...] = tuple(
            _number(v, src, _item("speed", data, i), positive=True)
            for i, v in enumerate(_as_list(data["speed"], src, "speed")))
    else:
        speeds = (None,)
    for key, values in (("domains", domains), ("robots", robots), ("durations", durations), ("speed", speeds)):
        if len(set(values)) != len(values):
            raise ParameterError(f"{src}: field {key!r}: values repeat: {list(values)}")
    simulation = _mapping(data.get("simulation", {}), src, "simulation")
    build = _mapping(data.get("build", {}), src, "build")
    _check_simulation(simulation, src)
    _check_build(build, src)
    evaluation = _mapping(data.get("evaluation", {}), src, "evaluation")
    bad = sorted(set(evaluation) - set(_EVAL_KEYS))
    if bad:
        raise ParameterError(f"{src}: field 'evaluation': unknown key(s) {', '.join(map(repr, bad))}; "
                             f"allowed: {', '.join(_EVAL_KEYS)}")
    pairs = _int(evaluation.get("pairs", 100), src, "evaluation.pairs", minimum=0)
    planning_seed = _int(evaluation.get("seed", 0), src, "evaluation.seed", minimum=0)
    threshold = _number(data.get("success_threshold", 1.0), src, "success_threshold", positive=True)
    if threshold > 1:
        raise ParameterError(f"{src}: field 'success_threshold': expected a rate in (0, 1], got {threshold!r}")
    outputs_raw = _mapping(data.get("outputs", {}), src, "outputs")
    bad = sorted(set(outputs_raw) - set(_OUTPUT_KEYS))
    if bad:
        raise ParameterError(f"{src}: field 'outputs': unknown key(s) {', '.join(map(repr, bad))}; "
                             f"allowed: {', '.join(_OUTPUT_KEYS)}")
    outputs = dict(_OUTPUT_KEYS)
    for k, v in outputs_raw.items():
        if not isinstance(v, bool):
            raise ParameterError(f"{src}: field 'outputs.{k}': expected true or false, got {v!r}")
        outputs[k] = v
    exp = Experiment(name, description, src, domains, robots, durations, speeds, seeds, simulation, build,
                     pairs, planning_seed, threshold, outputs)
    _check_combinations(exp)
    names = [spec.run for spec in exp.runs()]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise ParameterError(f"{src}: fields 'durations'/'speed': values too close to tell apart in the run names "
                             f"(runs/<run>/ would be overwritten): {', '.join(clash[:3])}")
    return exp


def _item(key: str, data: Mapping[str, Any], i: int) -> str:
    return f"{key}[{i}]" if isinstance(data[key], list) else key


def _string(v: Any, src: str, key: str) -> str:
    if not isinstance(v, str):
        raise ParameterError(f"{src}: field {key!r}: expected a string, got {v!r}")
    return v


def _as_list(v: Any, src: str, key: str) -> list[Any]:
    out = v if isinstance(v, list) else [v]
    if not out:
        raise ParameterError(f"{src}: field {key!r}: expected at least one value, got an empty list")
    if any(isinstance(x, (list, dict)) for x in out):
        raise ParameterError(f"{src}: field {key!r}: expected a value or a list of values, got {v!r}")
    return out


def _int(v: Any, src: str, key: str, *, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, Integral) or int(v) < minimum:
        raise ParameterError(f"{src}: field {key!r}: expected an integer >= {minimum}, got {v!r}")
    return int(v)


def _number(v: Any, src: str, key: str, *, positive: bool = False) -> float:
    if isinstance(v, str):
        try:
            float(v)
        except ValueError:
            pass
        else:
            raise ParameterError(f"{src}: field {key!r}: expected a number, got the string {v!r} "
                                 f"(YAML reads 1e-5 as text: write 1.0e-5)")
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(float(v)):
        raise ParameterError(f"{src}: field {key!r}: expected a finite number, got {v!r}")
    if positive and float(v) <= 0:
        raise ParameterError(f"{src}: field {key!r}: expected a positive number, got {v!r}")
    return float(v)


def _mapping(v: Any, src: str, key: str) -> dict[str, Any]:
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise ParameterError(f"{src}: field {key!r}: expected a mapping, got {v!r}")
    return {str(k): x for k, x in v.items()}


def _domain_spec(v: Any, src: str, key: str, base: Path) -> str:
    from .domain import list_presets, load_domain

    if not isinstance(v, str) or not v:
        raise ParameterError(f"{src}: field {key!r}: expected a preset name or a domain file, got {v!r}")
    spec = v
    if v not in list_presets():
        p = Path(v)
        spec = str(p if p.is_absolute() else (base / p).resolve())
    try:
        load_domain(spec)
    except DomainError as err:
        raise DomainError(f"{src}: field {key!r}: {err}") from err
    return spec


def _dataclass_fields(cls: type) -> dict[str, Any]:
    return {f.name: f for f in fields(cls)}


def _check_values(src: str, key: str, values: Mapping[str, Any], allowed: Iterable[str]) -> None:
    allowed = tuple(allowed)
    bad = sorted(set(values) - set(allowed))
    if bad:
        raise ParameterError(f"{src}: field {key!r}: unknown key(s) {', '.join(map(repr, bad))}; "
                             f"allowed: {', '.join(allowed)}")
    for k, v in values.items():
        if isinstance(v, str):
            try:
                float(v)
            except ValueError:
                continue
            raise ParameterError(f"{src}: field '{key}.{k}': expected a number, got the string {v!r} "
                                 f"(YAML reads 1e-5 as text: write 1.0e-5)")
        if isinstance(v, (list, dict)):
            raise ParameterError(f"{src}: field '{key}.{k}': expected a single value, got {v!r} "
                                 f"(only robots, durations, speed and seeds are swept)")


def _check_simulation(sim: Mapping[str, Any], src: str) -> None:
    from .swarm import SimulationParams

    swept = [k for k in sim if k in _SWEPT]
    if swept:
        raise ParameterError(f"{src}: field 'simulation': {', '.join(map(repr, swept))} must be given at the top "
                             f"level (robots, durations, speed)")
    _check_values(src, "simulation", sim, [k for k in _dataclass_fields(SimulationParams) if k not in _SWEPT])


def _check_build(build: Mapping[str, Any], src: str) -> None:
    from .pipeline import BuildParams

    _check_values(src, "build", build, _dataclass_fields(BuildParams))
    try:
        BuildParams(**build).validate()
    except (ParameterError, TypeError) as err:
        raise ParameterError(f"{src}: field 'build': {err}") from err


def _check_combinations(exp: Experiment) -> None:
    for n in exp.robots:
        for t in exp.durations:
            for v in exp.speeds:
                try:
                    _sim_params(n, t, v, exp.simulation)
                except (ParameterError, TypeError) as err:
                    raise ParameterError(f"{exp.source}: simulation parameters (robots {n}, duration {t:g}"
                                         f"{'' if v is None else f', speed {v:g}'}): {err}") from err


def _sim_params(n: int, t: float, v: float | None, sim: Mapping[str, Any]) -> Any:
    from .swarm import SimulationParams

    kw = dict(sim)
    kw.update(n_robots=n, duration=t)
    if v is not None:
        kw["speed"] = v
    params = SimulationParams(**kw)
    params.validate()
    return params


# --------------------------------------------------------------------------- one run


def _nan_row(spec: RunSpec) -> dict[str, Any]:
    from .swarm import SimulationParams

    speed = SimulationParams().speed if spec.speed is None else spec.speed
    row: dict[str, Any] = {c: math.nan for c in RUN_COLUMNS}
    row.update(run=spec.run, domain=spec.domain_label, robots=spec.n_robots, duration_s=spec.duration,
               speed_m_s=float(speed), seed=spec.seed, count_correct=False, map_correct=False,
               agvd_topology_ok=False, narrowest_passage_crossed=None, planning_method="", error="")
    return row


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Simulate, build and evaluate one run; returns its ``results.csv`` row as a dict.

    A :class:`~swarmtopo.errors.SwarmtopoError` raised by a stage is recorded in the ``error``
    column (the run then counts as a failure); other exceptions propagate.
    """
    from .domain import load_domain
    from .evaluate import evaluate_output, write_evaluation
    from .logs import write_log
    from .pipeline import BuildParams, build_map, write_outputs
    from .swarm import simulate

    row = _nan_row(spec)
    outputs = dict(spec.outputs)
    t_start = time.perf_counter()
    tmp: str | None = None
    try:
        domain = load_domain(spec.domain)
        params = _sim_params(spec.n_robots, spec.duration, spec.speed, dict(spec.simulation))
        row["speed_m_s"] = float(params.speed)
        t0 = time.perf_counter()
        log = simulate(domain, params, rng=spec.seed)
        row["time_simulate_s"] = time.perf_counter() - t0
        row["records"] = len(log)
        t0 = time.perf_counter()
        result = build_map(log, domain, BuildParams(**dict(spec.build)))
        row["time_build_s"] = time.perf_counter() - t0
        row["delta_opt"] = None if result.barcode is None else float(result.barcode.delta_opt)
        if spec.run_dir is None:
            tmp = tempfile.mkdtemp(prefix="swarmtopo-run-")
        out = Path(spec.run_dir or tmp)  # type: ignore[arg-type]
        write_outputs(result, out, figures=bool(outputs.get("figures", False)))
        t0 = time.perf_counter()
        ev = evaluate_output(out, domain=domain, log=log, n_pairs=spec.pairs, seed=spec.planning_seed)
        row["time_evaluate_s"] = time.perf_counter() - t0
        write_evaluation(ev, out)
        if outputs.get("logs", False):
            write_log(log, out / "log.npz")
        if outputs.get("report", False):
            from .report import write_report

            write_report(out, domain=domain, log=log)
        if spec.run_dir is not None and not outputs.get("maps", True):
            (out / "maps.npz").unlink(missing_ok=True)
        d = ev.to_dict()
        for key in ("true_obstacles", "n_obstacles", "count_correct", "map_correct", "mean_iou",
                    "agvd_error_mean_m", "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells",
                    "agvd_cells_in_obstacles", "agvd_min_clearance_m", "agvd_topology_ok", "planning_success",
                    "planning_safe", "planning_method", "nees", "free_as_obstacle_fraction",
                    "obstacle_as_free_fraction", "narrowest_passage_m", "narrowest_passage_crossed"):
            row[key] = d[key]
        row["agvd_b0"], row["agvd_b1"] = d["agvd_betti"]
    except SwarmtopoError as err:
        row["error"] = f"{type(err).__name__}: {err}"
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    row["time_total_s"] = time.perf_counter() - t_start
    return {c: row.get(c) for c in RUN_COLUMNS}


def _init_worker(threads: int) -> None:
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except Exception:  # pragma: no cover - numba missing or refusing: keep its default
        pass


def available_cores() -> int:
    """CPU cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


# --------------------------------------------------------------------------- running


@dataclass(frozen=True)
class ExperimentResult:
    """The rows of an experiment and the files written.

    Attributes
    ----------
    experiment : Experiment
    rows : tuple of dict
        One per run, in run order (``results.csv``).
    groups : tuple of dict
        One per combination, aggregated over seeds (``summary.csv``).
    files : dict of str to Path
        ``csv``, ``summary``, ``markdown`` and, when drawn, ``figure``.
    """

    experiment: Experiment
    rows: tuple[dict[str, Any], ...]
    groups: tuple[dict[str, Any], ...]
    files: Mapping[str, Path]


def run_experiment(experiment: Experiment | str | Path, out_dir: str | Path, *, jobs: int | None = None,
                   progress: Progress | None = None,
                   runner: Callable[[RunSpec], dict[str, Any]] | None = None) -> ExperimentResult:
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

    Returns
    -------
    ExperimentResult
    """
    exp = experiment if isinstance(experiment, Experiment) else load_experiment(experiment)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = exp.runs(out)
    fn = runner or run_one
    cores = available_cores()
    if jobs is None:
        jobs = cores
    if isinstance(jobs, bool) or not isinstance(jobs, Integral) or jobs < 1:
        raise ParameterError(f"jobs: expected a positive integer, got {jobs!r}")
    jobs = min(int(jobs), max(1, len(specs)))
    rows: list[dict[str, Any] | None] = [None] * len(specs)
    if progress is not None:
        progress(0, len(specs))
    if jobs == 1:
        for i, spec in enumerate(specs):
            rows[i] = fn(spec)
            if progress is not None:
                progress(i + 1, len(specs))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        # spawn, not fork: the parent may hold numba/OpenMP threads, which fork does not copy safely
        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker,
                                   initargs=(max(1, cores // jobs),))
        try:
            futures = {pool.submit(fn, spec): spec.index for spec in specs}
            done = 0
            for fut in as_completed(futures):
                rows[futures[fut]] = fut.result()
                done += 1
                if progress is not None:
                    progress(done, len(specs))
        except BaseException:
            # an interrupt or a failed run: drop the queued runs instead of finishing them
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    final = tuple(r for r in rows if r is not None)
    groups = tuple(aggregate(final))
    files = write_results(exp, final, groups, out)
    return ExperimentResult(exp, final, groups, files)


# --------------------------------------------------------------------------- tables


def _rate(values: Sequence[Any]) -> float:
    return sum(1 for v in values if v is True or v == "true") / len(values) if values else math.nan


def _mean(values: Sequence[Any]) -> float:
    xs = [float(v) for v in values if v is not None and not isinstance(v, (bool, str)) and math.isfinite(float(v))]
    return sum(xs) / len(xs) if xs else math.nan


def aggregate(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One dict per combination (domain, robots, duration, speed), over its seeds, in run order.

    Keys: the group keys, ``runs``, ``errors``, the rates ``count_correct_rate``,
    ``map_correct_rate``, ``gap_crossed_rate``, and the means ``mean_iou``,
    ``agvd_error_mean_m``, ``agvd_error_max_m``, ``agvd_min_clearance_m``, ``planning_success``,
    ``planning_safe``, ``free_as_obstacle_fraction``, ``nees``, ``time_total_s``.
    """
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in _GROUP), []).append(r)
    out = []
    for key, rs in groups.items():
        g: dict[str, Any] = dict(zip(_GROUP, key))
        g["runs"] = len(rs)
        g["errors"] = sum(1 for r in rs if r.get("error"))
        g["count_correct_rate"] = _rate([r["count_correct"] for r in rs])
        g["map_correct_rate"] = _rate([r["map_correct"] for r in rs])
        g["gap_crossed_rate"] = _rate([r["narrowest_passage_crossed"] for r in rs])
        for k in ("mean_iou", "agvd_error_mean_m", "agvd_error_max_m", "agvd_min_clearance_m", "planning_success",
                  "planning_safe", "free_as_obstacle_fraction", "nees", "time_total_s"):
            g[k] = _mean([r[k] for r in rs])
        out.append(g)
    return out


def _cell(v: Any, spec: str = ".3f") -> str:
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
    return atomic_write(path, lambda fh: fh.write(text.encode("utf-8")), binary=True)


def _md(v: Any, spec: str = ".3f") -> str:
    s = _cell(v, spec)
    return s if s else "–"


def markdown_table(exp: Experiment, groups: Sequence[Mapping[str, Any]]) -> str:
    """The per-combination Markdown table of ``results.md``."""
    show_speed = len(exp.speeds) > 1 or exp.speeds != (None,)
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


def shortest_durations(exp: Experiment, groups: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (domain, robots, speed): the shortest tested duration from which on every longer tested
    duration too gives the correct map (``map_correct_rate >= success_threshold``); None if none."""
    by: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for g in groups:
        by.setdefault((g["domain"], g["robots"], g["speed_m_s"]), []).append(g)
    out = []
    for (dom, n, v), gs in by.items():
        gs = sorted(gs, key=lambda g: g["duration_s"])
        ok = [g["map_correct_rate"] >= exp.success_threshold - 1e-12 for g in gs]
        best = None
        for i in range(len(gs)):
            if all(ok[i:]):
                best = gs[i]["duration_s"]
                break
        rates = {g["duration_s"]: g["map_correct_rate"] for g in gs}
        out.append({"domain": dom, "robots": n, "speed_m_s": v, "shortest_duration_s": best, "rates": rates})
    return out


def _success_figure(exp: Experiment, groups: Sequence[Mapping[str, Any]], path: Path) -> Path:
    from . import plot

    plt = plot._plt()
    domains = list(dict.fromkeys(g["domain"] for g in groups))
    fig, axes = plt.subplots(1, len(domains), figsize=(5.2 * len(domains), 4), constrained_layout=True,
                             squeeze=False)
    for ax, dom in zip(axes[0], domains):
        series: dict[tuple[Any, Any], list[Mapping[str, Any]]] = {}
        for g in groups:
            if g["domain"] == dom:
                series.setdefault((g["duration_s"], g["speed_m_s"]), []).append(g)
        for (t, v), gs in sorted(series.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0)):
            gs = sorted(gs, key=lambda g: g["robots"])
            label = f"T = {t:g} s" + ("" if len(exp.speeds) == 1 else f", v = {v:g} m/s")
            ax.plot([g["robots"] for g in gs], [g["count_correct_rate"] for g in gs], "o-", label=label)
        counts = sorted({g["robots"] for g in groups if g["domain"] == dom})
        if counts[-1] >= 4 * counts[0]:
            ax.set_xscale("log")
        ax.set_xticks(counts, [str(c) for c in counts])
        ax.minorticks_off()
        ax.set_xlabel("number of robots N")
        ax.set_ylabel("success rate of $N_O$")
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(f"{dom}: correct number of obstacles ({len(exp.seeds)} seeds)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    plot.save_figure(fig, path)
    return path


def write_results(exp: Experiment, rows: Sequence[Mapping[str, Any]], groups: Sequence[Mapping[str, Any]],
                  out_dir: str | Path) -> dict[str, Path]:
    """Write ``results.csv``, ``summary.csv``, ``results.md`` (and the figure) into `out_dir`."""
    out = Path(out_dir)
    files: dict[str, Path] = {}
    files["csv"] = _write_text(out / "results.csv", _csv_text(RUN_COLUMNS, rows))
    gcols = list(groups[0].keys()) if groups else list(_GROUP)
    files["summary"] = _write_text(out / "summary.csv", _csv_text(gcols, groups))
    md = [f"# Experiment `{exp.name}`", ""]
    if exp.description:
        md += [exp.description.strip(), ""]
    n_err = sum(1 for r in rows if r.get("error"))
    counts = [f"{len(exp.domains)} domain(s)", f"{len(exp.robots)} robot count(s)",
              f"{len(exp.durations)} duration(s)"] + ([f"{len(exp.speeds)} speeds"] if len(exp.speeds) > 1 else []) \
        + [f"{len(exp.seeds)} seed(s)"]
    failed = f"; {n_err} failed with an error (see results.csv)" if n_err else ""
    md.append(f"{len(rows)} run{'' if len(rows) == 1 else 's'}: {' × '.join(counts)}{failed}.")
    md += ["", markdown_table(exp, groups), "",
           "Rates and means are over the seeds. *N_O correct*: the number of obstacles found equals the true "
           "number; *map correct*: also the AGVD's loops enclose the true obstacles one to one; *AGVD error*: "
           "mean distance from the AGVD cells to the true GVD; *planning*: fraction of random start/goal pairs "
           "planned on the roadmap; *safe paths*: fraction of those paths free of collisions with the true "
           "obstacles; *free → obstacle*: fraction of the true free area the map takes for obstacle; "
           "*gap crossed*: fraction of runs whose AGVD runs through the narrowest passage of the true map; "
           "*time*: wall-clock seconds per run (simulate, build, evaluate)."]
    if len(exp.robots) > 1 and groups:
        files["figure"] = _success_figure(exp, groups, out / "success_vs_robots.png")
        md += ["", "![success rate of N_O against the number of robots](success_vs_robots.png)"]
    if len(exp.durations) > 1 and groups:
        md += ["", "## Shortest duration giving the correct map", "",
               f"The shortest tested duration from which on the map is correct in at least "
               f"{exp.success_threshold:.0%} of the seeds (for it and every longer tested duration).", "",
               "| domain | robots | " + ("v [m/s] | " if exp.speeds != (None,) else "")
               + "shortest T [s] | map-correct rate per T |",
               "|---|---|" + ("---|" if exp.speeds != (None,) else "") + "---|---|"]
        for s in shortest_durations(exp, groups):
            rates = ", ".join(f"{t:g} s: {r:.2f}" for t, r in s["rates"].items())
            best = "not reached" if s["shortest_duration_s"] is None else f"{s['shortest_duration_s']:g}"
            md.append(f"| {s['domain']} | {s['robots']} | "
                      + (f"{_md(s['speed_m_s'], 'g')} | " if exp.speeds != (None,) else "")
                      + f"{best} | {rates} |")
    text = "\n".join(md) + "\n"
    files["markdown"] = _write_text(out / "results.md", text)
    return files
