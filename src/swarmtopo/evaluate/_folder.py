"""Evaluation of an output folder of ``swarmtopo build`` or ``run``, and ``evaluation.json``."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

from .._gate import MAX_TEXT_BYTES, exists, load_json, read_text
from .._io import atomic_write, json_default
from ..domain import Domain, load_domain, parse_shapes, rasterize
from ..errors import DomainError
from ..grid import Grid
from ..logs import RobotLog, read_log
from ..outputs import EVALUATION, LOG, SUMMARY, check_evaluation, load_maps, load_summary
from ..topomap import TopoMap
from ._metrics import evaluate_map
from ._planning import DEFAULT_PAIRS, DEFAULT_PLANNING_SEED
from ._result import Evaluation
from ._truth import ground_truth

__all__ = ["domain_from_summary", "evaluate_and_write", "evaluate_output", "load_evaluation", "resolve_log",
           "write_evaluation"]


def _same_grid(a: Grid, b: Grid) -> bool:
    tol = 1e-9 * max(1.0, abs(a.resolution))
    return (a.shape == b.shape and abs(a.resolution - b.resolution) <= tol
            and all(abs(p - q) <= 1e-9 * max(1.0, abs(p)) for p, q in zip(a.origin, b.origin)))


def domain_from_summary(summary: Mapping[str, Any], *, where: str = SUMMARY) -> Domain:
    """The domain recorded in a ``summary.json`` (its preset, its file by ``domain_path`` or as given, else its shapes).

    Raises
    ------
    DomainError
        When the summary records no domain or it cannot be loaded.
    """
    d = summary.get("domain")
    if not isinstance(d, dict):
        raise DomainError(f"{where}: no domain recorded; pass the domain explicitly (--domain D)")
    source = str(d.get("source") or "")
    if source.startswith("preset:"):
        return load_domain(source[len("preset:"):])
    absolute = summary.get("domain_path")  # the file as an absolute path: the folder evaluates from anywhere
    if isinstance(absolute, str) and exists(absolute):
        return load_domain(absolute)
    if source and exists(source):
        return load_domain(source)
    if "obstacles" in d:
        data = {k: d[k] for k in ("name", "width", "height", "obstacles") if k in d}
        return parse_shapes(data, Path(f"{where}:domain"))
    raise DomainError(f"{where}: domain source {source!r} cannot be found; pass the domain explicitly (--domain D)")


def resolve_log(out_dir: str | Path, log: RobotLog | str | Path | bool | None) -> RobotLog | None:
    """The robot log that goes with an output folder.

    Parameters
    ----------
    out_dir : str or Path
        The output folder.
    log : RobotLog, str, Path, bool or None
        None or True: ``OUT/log.npz`` when present (else None); False: None; a path: that log
        (read with :func:`swarmtopo.logs.read_log`); a RobotLog: itself.

    Returns
    -------
    RobotLog or None
    """
    if log is None or log is True:
        path = Path(out_dir) / LOG
        return read_log(path) if path.exists() else None
    if log is False:
        return None
    if isinstance(log, (str, Path)):
        return read_log(log)
    return log


def _true_domain(out: Path, summary: Mapping[str, Any], domain: Domain | str | Path | None) -> Domain:
    if domain is None:
        return domain_from_summary(summary, where=str(out / SUMMARY))
    if isinstance(domain, (str, Path)):
        return load_domain(domain)
    return domain


def evaluate_output(out_dir: str | Path, *, domain: Domain | str | Path | None = None,
                    log: RobotLog | str | Path | bool | None = None, planner: Any = "auto",
                    n_pairs: int = DEFAULT_PAIRS, seed: int = DEFAULT_PLANNING_SEED) -> Evaluation:
    """Evaluate the output folder of ``swarmtopo build`` or ``run`` against a known domain.

    Parameters
    ----------
    out_dir : str or Path
        Folder with ``summary.json`` and ``maps.npz``.
    domain : Domain, str or Path, optional
        The ground-truth domain (object, preset name or file). Default: the one recorded in
        ``summary.json``. It is rasterised at the summary's resolution and the grids must match.
    log : RobotLog, str, Path, bool or None, optional
        The log for the NEES; None or True reads ``OUT/log.npz`` when present, False skips it.
    planner : optional
        ``"auto"`` (default): ``TopoMap.load(OUT)`` from :mod:`swarmtopo.topomap` (its saved
        ``topomap.json`` when present, else rebuilt from the AGVD); or a planner object or None,
        as for :func:`evaluate_map`.
    n_pairs, seed : int, optional
        Start/goal pairs of the planning metric.

    Returns
    -------
    Evaluation

    Raises
    ------
    ParameterError
        For a missing or malformed ``summary.json``/``maps.npz`` (see
        :func:`swarmtopo.outputs.load_maps`).
    DomainError
        For an unknown domain or one whose grid differs from the map's.
    """
    out = Path(out_dir)
    summary = load_summary(out)
    grid = Grid.from_dict(summary["grid"])
    dom = _true_domain(out, summary, domain)
    occ = rasterize(dom, grid.resolution)
    if not _same_grid(occ.grid, grid):
        raise DomainError(f"{out / SUMMARY}: grid {grid.to_dict()} does not match domain "
                          f"{dom.name!r} rasterised at {grid.resolution} m: {occ.grid.to_dict()}")
    maps = load_maps(out, required=("obstacles", "agvd"), summary=summary)
    robot_log = resolve_log(out, log)
    truth = ground_truth(occ.occupied, grid, name=dom.name)
    n_obs = summary.get("n_obstacles")
    return evaluate_map(maps["obstacles"], maps["agvd"], truth,
                        n_obstacles=None if n_obs is None else int(n_obs),
                        planner=TopoMap.load(out) if planner == "auto" else planner, log=robot_log,
                        n_pairs=n_pairs, seed=seed, estimate=maps.get("estimate"))


def write_evaluation(evaluation: Evaluation, out_dir: str | Path) -> Path:
    """Write ``OUT/evaluation.json`` atomically and return its path."""
    path = Path(out_dir) / EVALUATION
    data = evaluation.to_dict()
    atomic_write(path, lambda fh: json.dump(data, fh, indent=2, default=json_default))
    return path


def load_evaluation(out_dir: str | Path) -> dict[str, Any] | None:
    """``OUT/evaluation.json`` as a dict, or None when there is none.

    Raises
    ------
    ParameterError
        Naming the file, when it cannot be read or is not a JSON object.
    """
    path = Path(out_dir) / EVALUATION
    if not path.exists():
        return None
    text = read_text(path, limit=MAX_TEXT_BYTES, what="evaluation")
    data = load_json(text, path=f"{path}: cannot read evaluation")
    check_evaluation(data, where=str(path))
    return cast("dict[str, Any]", data)


def evaluate_and_write(out_dir: str | Path, domain: Domain | str | Path | None = None, *,
                       log: RobotLog | str | Path | bool | None = None, planner: Any = "auto",
                       n_pairs: int = DEFAULT_PAIRS, seed: int = DEFAULT_PLANNING_SEED) -> Evaluation:
    """Evaluate an output folder and write its ``evaluation.json`` (for ``swarmtopo run``).

    Same as ``write_evaluation(evaluate_output(out_dir, domain=domain, ...), out_dir)``; the
    options are those of :func:`evaluate_output`.
    """
    ev = evaluate_output(out_dir, domain=domain, log=log, planner=planner, n_pairs=n_pairs, seed=seed)
    write_evaluation(ev, out_dir)
    return ev
