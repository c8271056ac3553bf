"""The experiment and its runs: :class:`Experiment`, :class:`RunSpec` and the ``results.csv`` columns."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ._regimes import allowed_combinations, draw_regime

__all__ = ["OUTPUT_DEFAULTS", "RANDOM_DOMAIN", "REGIMES", "RUN_COLUMNS", "TIMING_COLUMNS", "Experiment", "RunSpec"]

#: Columns of ``results.csv``, in order.
RUN_COLUMNS: tuple[str, ...] = (
    "run", "domain", "robots", "duration_s", "speed_m_s", "seed",
    "true_obstacles", "n_obstacles", "count_correct", "map_correct", "mean_iou", "mean_keepout_iou",
    "agvd_error_mean_m", "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells", "agvd_cells_in_obstacles",
    "agvd_min_clearance_m", "agvd_b0", "agvd_b1", "agvd_topology_ok",
    "planning_success", "planning_safe", "planning_method", "nees",
    "free_as_obstacle_fraction", "obstacle_as_free_fraction", "narrowest_passage_m", "narrowest_passage_crossed",
    "planning_points_in_obstacles", "planner_cells_in_obstacles", "verdict", "n_obstacles_confidence", "free_area_m2", "robot_m_per_m2",
    "paper_like", "delta_opt", "records", "time_simulate_s", "time_build_s", "time_evaluate_s", "time_total_s", "error",
)
#: The columns that depend on the machine (wall-clock seconds), not on the seeds.
TIMING_COLUMNS: tuple[str, ...] = ("time_simulate_s", "time_build_s", "time_evaluate_s", "time_total_s")
#: The per-run outputs an experiment file may switch on or off, with their defaults.
OUTPUT_DEFAULTS: Mapping[str, bool] = {"maps": True, "logs": False, "figures": False, "report": False}
#: How the runs are formed: every combination of the lists for every seed, or one drawn per seed.
REGIMES: tuple[str, ...] = ("grid", "per-seed")
#: The domain name of the runs of an experiment with ``random_domains``.
RANDOM_DOMAIN = "random"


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
        Preset name or absolute path of the domain file; :data:`RANDOM_DOMAIN` when
        `random_domain` is set.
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
        Further SimulationParams fields / flat BuildParams keys (sorted by name).
    pairs, planning_seed : int
        The planning metric's start/goal pairs.
    run_dir : str or None
        Folder for the run's outputs; None: a temporary folder, removed afterwards.
    outputs : tuple of (str, bool)
        Which per-run outputs to keep besides maps (logs, figures, report).
    random_domain : tuple of (str, value) or None
        Options of :func:`~swarmtopo.experiment.random_domain` (sorted by name): the run's
        domain is the random domain of its seed. None: `domain` is the domain.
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
    random_domain: tuple[tuple[str, Any], ...] | None = None


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file.

    Attributes
    ----------
    name, description : str
    source : str
        The file it was read from.
    domains : tuple of str
        Preset names or absolute domain paths; ``(RANDOM_DOMAIN,)`` with `random_domains`.
    robots : tuple of int
    durations : tuple of float
        Seconds.
    speeds : tuple of float or None
        m/s; ``(None,)`` keeps the simulation default.
    seeds : tuple of int
    simulation, build : dict
        Fixed SimulationParams fields / flat BuildParams keys.
    pairs, planning_seed : int
    success_threshold : float
    outputs : dict of str to bool
    random_domains : dict or None
        Options of :func:`~swarmtopo.experiment.random_domain`; every seed gets its random
        domain. None: the `domains` are used.
    regime : str
        ``"grid"``: every combination of robots, durations and speeds for every seed;
        ``"per-seed"``: one combination per seed (and domain), drawn uniformly
        (:func:`~swarmtopo.experiment._regimes.draw_regime`).
    max_robot_seconds : float or None
        Combinations with ``robots * duration`` above it are left out (None: none is).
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
    outputs: Mapping[str, bool] = field(default_factory=lambda: dict(OUTPUT_DEFAULTS))
    random_domains: Mapping[str, Any] | None = None
    regime: str = "grid"
    max_robot_seconds: float | None = None

    @property
    def combinations(self) -> list[tuple[int, float, float | None]]:
        """The (robots, duration, speed) combinations the lists allow, in list order."""
        return allowed_combinations(self.robots, self.durations, self.speeds, self.max_robot_seconds)

    @property
    def n_runs(self) -> int:
        per_seed = 1 if self.regime == "per-seed" else len(self.combinations)
        return len(self.domains) * per_seed * len(self.seeds)

    def with_seeds(self, seeds: Iterable[int]) -> Experiment:
        """The same experiment over other seeds (e.g. the held-out seeds 1000-1199)."""
        return replace(self, seeds=tuple(int(s) for s in seeds))

    def with_domains(self, domains: Iterable[str]) -> Experiment:
        """The same experiment on other domains (preset names or absolute domain paths), not random ones."""
        return replace(self, domains=tuple(str(d) for d in domains), random_domains=None)

    def _cases(self) -> list[tuple[str, int, float, float | None, int]]:
        """(domain, robots, duration, speed, seed) of every run, in run order."""
        if self.regime == "per-seed":
            combos = self.combinations
            return [(dom, *draw_regime(s, combos), s) for dom in self.domains for s in self.seeds]
        return [(dom, n, t, v, s) for dom in self.domains for n, t, v in self.combinations for s in self.seeds]

    def runs(self, out_dir: str | Path | None = None) -> list[RunSpec]:
        """Every run, in the order domain, robots, duration, speed, seed (``per-seed``: domain, seed)."""
        specs: list[RunSpec] = []
        labels = _domain_labels(self.domains)
        sim = tuple(sorted(self.simulation.items()))
        build = tuple(sorted(self.build.items()))
        outputs = tuple(sorted(self.outputs.items()))
        rand = None if self.random_domains is None else tuple(sorted(self.random_domains.items()))
        keep = bool(self.outputs.get("maps", True)) or any(
            self.outputs.get(k, False) for k in ("logs", "figures", "report"))
        for dom, n, t, v, s in self._cases():
            vtag = "" if v is None else f"-v{v:g}"
            run = f"{labels[dom]}-r{n}-T{t:g}{vtag}-s{s}"
            run_dir = None if out_dir is None or not keep else str(Path(out_dir) / "runs" / run)
            specs.append(RunSpec(len(specs), run, dom, labels[dom], n, t, v, s, sim, build,
                                 self.pairs, self.planning_seed, run_dir, outputs, rand))
        return specs


def _domain_labels(domains: Sequence[str]) -> dict[str, str]:
    """Short, distinct table labels of the domains: a preset's name, a file's stem."""
    labels: dict[str, str] = {}
    for d in domains:
        base = Path(d).stem if ("/" in d or d.endswith((".yaml", ".yml"))) else d
        label, k = base, 2
        while label in labels.values():
            label, k = f"{base}-{k}", k + 1
        labels[d] = label
    return labels
