"""Experiment files: finding, reading and checking them (the YAML schema of :mod:`swarmtopo.experiment`).

Every message names the file and the field: ``"exp.yaml: field 'robots[1]': expected an
integer >= 1, got 0"``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

from .._gate import MAX_COORDINATE, MAX_YAML_BYTES, exists, load_yaml, read_text
from .._validate import _short_repr, check_bool, check_choice, check_int, check_number
from ..domain import list_presets, load_domain
from ..errors import DomainError, ParameterError
from ..pipeline import BuildParams
from ..swarm import SimulationParams
from ._model import OUTPUT_DEFAULTS, RANDOM_DOMAIN, REGIMES, Experiment
from ._random_domain import random_domain

__all__ = ["build_params", "experiment_path", "list_experiments", "load_experiment", "parse_experiment",
           "parse_seeds", "sim_params"]

_TOP_KEYS = ("name", "description", "domains", "random_domains", "robots", "durations", "seeds", "speed",
             "regime", "max_robot_seconds", "simulation", "build", "evaluation", "success_threshold", "outputs")
#: The options of :func:`random_domain` a ``random_domains`` field may set.
_RANDOM_KEYS = ("width", "n_obstacles", "min_passage", "size", "attached", "kinds", "max_tries")
_REQUIRED = ("domains", "robots", "durations", "seeds")
#: SimulationParams fields an experiment sweeps at the top level (robots, durations, speed).
_SWEPT = ("n_robots", "duration", "speed")
_EVAL_KEYS = ("pairs", "seed")
#: Most seeds of an experiment, and most runs (every combination of domains, robots, durations,
#: speeds and seeds).
MAX_SEEDS = 100_000
MAX_RUNS = 100_000
#: Most placement attempts of a random domain.
_MAX_TRIES = 100_000


# --------------------------------------------------------------------------- finding and reading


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
    if exists(path):
        return path
    if not path.suffix and "/" not in text:
        entry = resources.files("swarmtopo").joinpath("experiments", f"{text}.yaml")
        if entry.is_file():
            return Path(str(entry))
        raise ParameterError(f"unknown experiment {_short_repr(text)}: expected a YAML file or one of "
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
    path = experiment_path(spec)
    text = read_text(path, limit=MAX_YAML_BYTES, what="experiment file")
    data = load_yaml(text, path=path)
    return parse_experiment(data, source=path)


# --------------------------------------------------------------------------- the schema


def parse_experiment(data: Any, *, source: str | Path = "<experiment>") -> Experiment:
    """Validate the parsed YAML of an experiment (see :mod:`swarmtopo.experiment` for the format).

    Relative domain paths are resolved against the folder of `source`.

    Examples
    --------
    >>> exp = parse_experiment({"domains": "square-1", "robots": [5, 10], "durations": 20, "seeds": 2})
    >>> exp.n_runs, [r.run for r in exp.runs()][:2]
    (4, ['square-1-r5-T20-s0', 'square-1-r5-T20-s1'])
    >>> exp = parse_experiment({"random_domains": {"n_obstacles": [1, 3]}, "robots": [5, 10],
    ...                         "durations": [20, 40], "seeds": "100:103", "regime": "per-seed"})
    >>> exp.n_runs, exp.domains, exp.seeds
    (3, ('random',), (100, 101, 102))
    """
    src = str(source)
    _check_top_level(data, src)
    name = _string(data.get("name", Path(src).stem), src, "name")
    description = _string(data.get("description", ""), src, "description")
    domains, robots, durations, seeds, speeds = _sweep(data, src)
    simulation = _mapping(data.get("simulation", {}), src, "simulation")
    build = _mapping(data.get("build", {}), src, "build")
    _check_simulation(simulation, src)
    _check_build(build, src)
    pairs, planning_seed = _evaluation(data, src)
    threshold = _positive(data.get("success_threshold", 1.0), src, "success_threshold")
    if threshold > 1:
        raise ParameterError(f"{src}: field 'success_threshold': expected a rate in (0, 1], got {threshold!r}")
    outputs = _outputs(data, src)
    random_domains = _random_domains(data, src)
    regime = check_choice(data.get("regime", "grid"), f"{src}: field 'regime'", REGIMES)
    cap = None if data.get("max_robot_seconds") is None else _positive(data["max_robot_seconds"], src,
                                                                          "max_robot_seconds")
    exp = Experiment(name, description, src, domains, robots, durations, speeds, seeds, simulation, build,
                     pairs, planning_seed, threshold, outputs, random_domains, regime, cap)
    if not exp.combinations:
        raise ParameterError(f"{src}: field 'max_robot_seconds': every combination of robots and durations has "
                             f"more than {cap:g} robot-seconds")
    if exp.n_runs > MAX_RUNS:
        raise ParameterError(f"{src}: fields 'domains', 'robots', 'durations', 'speed', 'seeds': expected at most "
                             f"{MAX_RUNS} runs, got {exp.n_runs}")
    _check_combinations(exp)
    counts = Counter(spec.run for spec in exp.runs())  # linear: one pass over the run names
    clash = sorted(n for n, c in counts.items() if c > 1)
    if clash:
        raise ParameterError(f"{src}: fields 'durations'/'speed': values too close to tell apart in the run names "
                             f"(runs/<run>/ would be overwritten): {', '.join(clash[:3])}")
    return exp


def _check_top_level(data: Any, src: str) -> None:
    if not isinstance(data, dict):
        raise ParameterError(f"{src}: expected a YAML mapping at the top level, got {type(data).__name__}")
    unknown = sorted(set(map(str, data)) - set(_TOP_KEYS))
    if unknown:
        raise ParameterError(f"{src}: unknown field(s) {', '.join(map(repr, unknown))}; "
                             f"allowed: {', '.join(_TOP_KEYS)}")
    if "domains" in data and "random_domains" in data:
        raise ParameterError(f"{src}: fields 'domains' and 'random_domains': expected one of them, got both")
    missing = [k for k in _REQUIRED if k not in data and not (k == "domains" and "random_domains" in data)]
    if missing:
        raise ParameterError(f"{src}: missing field(s) {', '.join(map(repr, missing))} "
                             f"(required: {', '.join(_REQUIRED)})")


def _sweep(data: Mapping[str, Any], src: str) -> tuple[tuple[str, ...], tuple[int, ...], tuple[float, ...],
                                                         tuple[int, ...], tuple[float | None, ...]]:
    """The swept fields: domains, robots, durations, seeds and speeds (``(None,)`` when not swept)."""
    base = Path(src).parent if exists(src) else Path.cwd()
    domains: tuple[str, ...] = (RANDOM_DOMAIN,)
    if "domains" in data:
        domains = tuple(_domain_spec(d, src, f"domains[{i}]", base)
                        for i, d in enumerate(_as_list(data["domains"], src, "domains")))
    robots = tuple(_int(v, src, _item("robots", data, i), minimum=1)
                   for i, v in enumerate(_as_list(data["robots"], src, "robots")))
    durations = tuple(_positive(v, src, _item("durations", data, i))
                      for i, v in enumerate(_as_list(data["durations"], src, "durations")))
    seeds = _seeds(data["seeds"], src)
    speeds: tuple[float | None, ...] = (None,)
    if "speed" in data:
        speeds = tuple(_positive(v, src, _item("speed", data, i)) for i, v in enumerate(_as_list(data["speed"], src, "speed")))
    for key, values in (("domains", domains), ("robots", robots), ("durations", durations), ("speed", speeds)):
        if len(set(values)) != len(values):
            raise ParameterError(f"{src}: field {key!r}: values repeat: {list(values)}")
    return domains, robots, durations, seeds, speeds


def parse_seeds(text: str, *, name: str = "seeds") -> tuple[int, ...]:
    """Seeds written as ``"A:B"`` (A, A+1, ..., B-1), ``"N"`` (0..N-1) or ``"a,b,c"``.

    Raises
    ------
    ParameterError
        Naming `name`, for anything else, an empty range or repeated seeds.

    Examples
    --------
    >>> parse_seeds("1000:1003"), parse_seeds("3"), parse_seeds("5,7")
    ((1000, 1001, 1002), (0, 1, 2), (5, 7))
    """
    raw = str(text).strip()
    if len(raw) > 100_000:
        raise ParameterError(f"{name}: expected at most {MAX_SEEDS} seeds, got a text of {len(raw)} characters")
    try:
        if ":" in raw:
            a, b = (int(x) for x in raw.split(":"))
            seeds = _bounded(range(a, b), name)
        elif "," in raw:
            seeds = tuple(int(x) for x in raw.split(","))
        else:
            seeds = _bounded(range(int(raw)), name)
    except ValueError:
        raise ParameterError(f"{name}: expected 'A:B' (seeds A to B-1), a count N or a list 'a,b,c', "
                             f"got {_short_repr(text)}") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ParameterError(f"{name}: expected distinct non-negative seeds (at least one), got {_short_repr(text)}")
    return _bounded(seeds, name)


def _bounded(seeds: range | tuple[int, ...], name: str) -> tuple[int, ...]:
    """`seeds` as a tuple when there are at most MAX_SEEDS of them (checked before the tuple is made)."""
    count = max(0, seeds.stop - seeds.start) if isinstance(seeds, range) else len(seeds)  # len() of range(10**30) fails
    if count > MAX_SEEDS:
        raise ParameterError(f"{name}: expected at most {MAX_SEEDS} seeds, got {count if count < 10**12 else 'more'}")
    return tuple(seeds)


def _seeds(raw: Any, src: str) -> tuple[int, ...]:
    """``seeds: N`` (seeds 0..N-1), ``seeds: "A:B"`` (A..B-1) or a list of distinct non-negative integers."""
    if isinstance(raw, str):
        return parse_seeds(raw, name=f"{src}: field 'seeds'")
    if not isinstance(raw, list):
        return _bounded(range(_int(raw, src, "seeds", minimum=1)), f"{src}: field 'seeds'")
    seeds = tuple(_int(v, src, f"seeds[{i}]", minimum=0) for i, v in enumerate(raw))
    if not seeds:
        raise ParameterError(f"{src}: field 'seeds': expected at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ParameterError(f"{src}: field 'seeds': seeds repeat: {_short_repr(list(seeds))}")
    return _bounded(seeds, f"{src}: field 'seeds'")


def _evaluation(data: Mapping[str, Any], src: str) -> tuple[int, int]:
    """``evaluation: {pairs, seed}``: the planning metric's start/goal pairs and their seed."""
    evaluation = _mapping(data.get("evaluation", {}), src, "evaluation")
    _known_keys(evaluation, _EVAL_KEYS, src, "evaluation")
    pairs = _int(evaluation.get("pairs", 100), src, "evaluation.pairs", minimum=0)
    planning_seed = _int(evaluation.get("seed", 0), src, "evaluation.seed", minimum=0)
    return pairs, planning_seed


def _random_domains(data: Mapping[str, Any], src: str) -> dict[str, Any] | None:
    """``random_domains: {width, n_obstacles, ...}``: options of :func:`random_domain`, checked."""
    if "random_domains" not in data:
        return None
    opts = _mapping(data["random_domains"], src, "random_domains")
    _known_keys(opts, _RANDOM_KEYS, src, "random_domains")
    out: dict[str, Any] = {}
    for k, v in opts.items():
        out[k] = tuple(v) if isinstance(v, list) else v
        most = _MAX_TRIES if k == "max_tries" else MAX_COORDINATE
        for x in (v if isinstance(v, list) else [v]):
            if isinstance(x, (int, float)) and not isinstance(x, bool) and abs(x) > most:
                raise ParameterError(f"{src}: field 'random_domains.{k}': expected values within {most:g}, got "
                                     f"{_short_repr(x)}")
    try:
        random_domain(0, **out)
    except ParameterError as err:
        raise ParameterError(f"{src}: field 'random_domains': {err}") from err
    except (TypeError, ValueError, OverflowError) as err:  # a value of a kind the generator cannot take
        raise ParameterError(f"{src}: field 'random_domains': {' '.join(str(err).split())[:200]}") from None
    return out


def _outputs(data: Mapping[str, Any], src: str) -> dict[str, bool]:
    """``outputs: {maps, logs, figures, report}``, over :data:`OUTPUT_DEFAULTS`."""
    outputs_raw = _mapping(data.get("outputs", {}), src, "outputs")
    _known_keys(outputs_raw, tuple(OUTPUT_DEFAULTS), src, "outputs")
    outputs = dict(OUTPUT_DEFAULTS)
    for k, v in outputs_raw.items():
        outputs[k] = check_bool(v, f"{src}: field 'outputs.{k}'")
    return outputs


# --------------------------------------------------------------------------- field checks


def _item(key: str, data: Mapping[str, Any], i: int) -> str:
    return f"{key}[{i}]" if isinstance(data[key], list) else key


def _string(v: Any, src: str, key: str) -> str:
    if not isinstance(v, str):
        raise ParameterError(f"{src}: field {key!r}: expected a string, got {_short_repr(v)}")
    return v


def _as_list(v: Any, src: str, key: str) -> list[Any]:
    out = v if isinstance(v, list) else [v]
    if not out:
        raise ParameterError(f"{src}: field {key!r}: expected at least one value, got an empty list")
    if any(isinstance(x, (list, dict)) for x in out):
        raise ParameterError(f"{src}: field {key!r}: expected a value or a list of values, got {_short_repr(v)}")
    return out


def _int(v: Any, src: str, key: str, *, minimum: int) -> int:
    return check_int(v, f"{src}: field {key!r}", low=minimum)


def _positive(v: Any, src: str, key: str) -> float:
    """A finite number (else "expected a finite number"), then a positive one."""
    check_number(v, f"{src}: field {key!r}")
    return check_number(v, f"{src}: field {key!r}", low=0.0, low_open=True)


def _known_keys(values: Mapping[str, Any], allowed: tuple[str, ...], src: str, key: str) -> None:
    bad = sorted(set(values) - set(allowed))
    if bad:
        raise ParameterError(f"{src}: field {key!r}: unknown key(s) {', '.join(map(repr, bad))}; "
                             f"allowed: {', '.join(allowed)}")


def _mapping(v: Any, src: str, key: str) -> dict[str, Any]:
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise ParameterError(f"{src}: field {key!r}: expected a mapping, got {_short_repr(v)}")
    return {str(k): x for k, x in v.items()}


def _domain_spec(v: Any, src: str, key: str, base: Path) -> str:
    """A preset name, or a domain file's absolute path (relative to `base`); loaded once to check it."""
    if not isinstance(v, str) or not v:
        raise ParameterError(f"{src}: field {key!r}: expected a preset name or a domain file, got {_short_repr(v)}")
    spec = v
    if v not in list_presets():
        p = Path(v)
        spec = str(p if p.is_absolute() else (base / p).resolve())
    try:
        load_domain(spec)
    except DomainError as err:
        raise DomainError(f"{src}: field {key!r}: {err}") from err
    return spec


def _is_numeric_string(v: Any) -> bool:
    if not isinstance(v, str):
        return False
    try:
        float(v)
    except ValueError:
        return False
    return True


def _check_values(src: str, key: str, values: Mapping[str, Any], allowed: Iterable[str]) -> None:
    """Known keys, single values, and no number written as text (YAML 1.1 reads 1e-5 as a string)."""
    _known_keys(values, tuple(allowed), src, key)
    for k, v in values.items():
        if _is_numeric_string(v):
            check_number(v, f"{src}: field '{key}.{k}'")  # raises, with the YAML hint
        if isinstance(v, (list, dict)):
            raise ParameterError(f"{src}: field '{key}.{k}': expected a single value, got {_short_repr(v)} "
                                 f"(only robots, durations, speed and seeds are swept)")


def _check_simulation(sim: Mapping[str, Any], src: str) -> None:
    swept = [k for k in sim if k in _SWEPT]
    if swept:
        raise ParameterError(f"{src}: field 'simulation': {', '.join(map(repr, swept))} must be given at the top "
                             f"level (robots, durations, speed)")
    _check_values(src, "simulation", sim, [f.name for f in fields(SimulationParams) if f.name not in _SWEPT])


def _check_build(build: Mapping[str, Any], src: str) -> None:
    _check_values(src, "build", build, BuildParams().flat())
    try:
        build_params(build)
    except ParameterError as err:
        raise ParameterError(f"{src}: field 'build': {err}") from err


def _check_combinations(exp: Experiment) -> None:
    for n in exp.robots:
        for t in exp.durations:
            for v in exp.speeds:
                try:
                    sim_params(n, t, v, exp.simulation)
                except ParameterError as err:
                    raise ParameterError(f"{exp.source}: simulation parameters (robots {n}, duration {t:g}"
                                         f"{'' if v is None else f', speed {v:g}'}): {err}") from err


# --------------------------------------------------------------------------- parameters of one run


def sim_params(n_robots: int, duration: float, speed: float | None, simulation: Mapping[str, Any]) -> SimulationParams:
    """The SimulationParams of one run: the fixed `simulation` fields with the swept values."""
    kw = dict(simulation)
    kw.update(n_robots=n_robots, duration=duration)
    if speed is not None:
        kw["speed"] = speed
    return SimulationParams.from_dict(kw)


def build_params(build: Mapping[str, Any]) -> BuildParams:
    """The BuildParams of an experiment's ``build`` field (flat keys, see ``BuildParams.flat``)."""
    return BuildParams.from_flat(build)
