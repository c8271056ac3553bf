"""``swarmtopo experiment FILE.yaml -o DIR``: rerun a study over domains, robots, durations and seeds."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ._options import defer, step_progress
from ._talk import logger

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo experiment --list
  swarmtopo experiment paper -o out/paper --seeds 1000:1025 -j 2
  swarmtopo experiment paper -o out/paper --domains arena square-3 --resume   # after an interruption
  swarmtopo experiment my-study.yaml --dry-run"""


def register(subparsers: Any) -> None:
    """Add the ``experiment`` subcommand."""
    p = subparsers.add_parser(
        "experiment", help="run an experiment file or a shipped one (see --list)",
        description="Run every combination of an experiment in parallel and write results.csv (one row per "
                    "run), summary.csv and results.md (aggregated over the seeds). Finished runs are kept "
                    "in OUT/runs.jsonl as they arrive, so --resume skips them after an interruption.",
        epilog=EPILOG)
    defer(p, _name_shipped)
    p.add_argument("experiment", metavar="FILE.yaml|NAME", nargs="?",
                   help="experiment file or the name of a shipped experiment")
    p.add_argument("-o", "--output", metavar="OUT", help="output folder")
    p.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                   help="worker processes (default: the available cores)")
    p.add_argument("--seeds", metavar="A:B", default=None,
                   help="run seeds A to B-1 instead of the file's (also N for 0..N-1, or a list a,b,c), "
                        "e.g. held-out seeds")
    p.add_argument("--domains", nargs="+", metavar="DOMAIN", default=None,
                   help="run on these domains (preset names or domain files) instead of the file's")
    p.add_argument("--resume", action="store_true",
                   help="skip the runs already finished in OUT with the same settings (OUT/runs.jsonl)")
    p.add_argument("--list", action="store_true", help="list the shipped experiments and exit")
    p.add_argument("--dry-run", action="store_true", help="validate the file and list the runs without running")
    p.set_defaults(func=run)


def _name_shipped(p: argparse.ArgumentParser) -> None:
    """The description names the shipped experiments (read from the package: only when shown)."""
    from ..experiment import list_experiments  # lazy: the stages load numba and scipy

    p.description = f"{p.description} Shipped experiments: {', '.join(list_experiments())} (see --list)."


def _domains(names: list[str]) -> list[str]:
    """Preset names as given, domain files as absolute paths; each one loaded once (a bad one fails here)."""
    from ..domain import list_presets, load_domain  # lazy (as every stage import here): numba, scipy

    out = []
    for i, name in enumerate(names):
        spec = name if name in list_presets() else str(Path(name).resolve())
        try:
            load_domain(spec)
        except ParameterError:
            raise
        except Exception as err:
            raise ParameterError(f"--domains[{i}]: expected a preset name or a domain file, got {name!r}: {err}") from err
        out.append(spec)
    return out


def run(args: argparse.Namespace) -> int:
    """List, dry-run or run an experiment and print its table."""
    from ..experiment import list_experiments, load_experiment, markdown_table, parse_seeds, run_experiment  # lazy

    if args.list:
        for name, text in list_experiments().items():
            print(f"{name:10s} {text}")
        return 0
    if not args.experiment:
        raise ParameterError("expected an experiment file or name (see --list)")
    exp = load_experiment(args.experiment)
    if args.seeds is not None:
        exp = exp.with_seeds(parse_seeds(args.seeds, name="--seeds"))
    if args.domains:
        exp = exp.with_domains(_domains(args.domains))
    if args.dry_run:
        print(f"{exp.source}: {exp.n_runs} runs")
        for spec in exp.runs():
            print(f"  {spec.run}")
        return 0
    if not args.output:
        raise ParameterError("-o/--output DIR is required")
    update, close = step_progress(f"experiment {exp.name}", unit="run")
    lines = update or (lambda done, total: logger.info("experiment %s: %d/%d runs", exp.name, done, total))
    try:
        res = run_experiment(exp, args.output, jobs=args.jobs, progress=lines, resume=args.resume)
    finally:
        close()
    errors = sum(1 for r in res.rows if r.get("error"))
    print(markdown_table(res.experiment, res.groups))
    for key in ("csv", "summary", "markdown", "figure"):
        if key in res.files:
            print(f"wrote {res.files[key]}")
    if errors:
        print(f"{errors} of {len(res.rows)} run(s) failed with an error; see the 'error' column of "
              f"{res.files['csv']}", file=sys.stderr)
    return 0
