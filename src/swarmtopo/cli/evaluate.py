"""``swarmtopo evaluate OUT --domain D``: compare a map with the ground truth of a known domain."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ._options import add_max_cells_option, defer

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo evaluate out/demo                    # the domain recorded in out/demo/summary.json
  swarmtopo evaluate out/lab --domain lab.yaml --no-log --pairs 500"""


def register(subparsers: Any) -> None:
    """Add the ``evaluate`` subcommand."""
    p = subparsers.add_parser(
        "evaluate", help="compare a map (OUT of build/run) with the ground truth; writes OUT/evaluation.json",
        description="Compare the map in OUT with the exact map of a known domain rasterised on the same grid: "
                    "obstacle count, segmentation IoU, AGVD error/clearance/topology, planning and NEES.",
        epilog=EPILOG)
    p.add_argument("output", metavar="OUT", help="output folder of 'swarmtopo build' or 'swarmtopo run'")
    add_max_cells_option(p)
    p.add_argument("--domain", metavar="DOMAIN|PRESET",
                   help="ground-truth domain (default: the one recorded in OUT/summary.json)")
    p.add_argument("--log", help="robot log for the NEES (default OUT/log.npz when present)")
    p.add_argument("--no-log", action="store_true", help="do not read a log (no NEES)")
    defer(p, _add_planning_options)
    p.set_defaults(func=run)


def _add_planning_options(p: argparse.ArgumentParser) -> None:
    from ..evaluate import DEFAULT_PAIRS, DEFAULT_PLANNING_SEED  # lazy: the stages load numba and scipy

    p.add_argument("--pairs", type=int, default=DEFAULT_PAIRS, metavar="N",
                   help=f"random start/goal pairs of the planning metric (default {DEFAULT_PAIRS})")
    p.add_argument("--seed", type=int, default=DEFAULT_PLANNING_SEED, metavar="N",
                   help=f"seed of the start/goal pairs (default {DEFAULT_PLANNING_SEED})")


def run(args: argparse.Namespace) -> int:
    """Evaluate OUT, write OUT/evaluation.json and print the table."""
    from ..evaluate import evaluate_output, format_evaluation, write_evaluation  # lazy: numba, scipy

    if args.pairs < 0:
        raise ParameterError(f"--pairs: expected a non-negative integer, got {args.pairs}")
    if args.no_log and args.log:
        raise ParameterError("give either --log LOG or --no-log, not both")
    log: Any = False if args.no_log else (args.log or None)
    ev = evaluate_output(args.output, domain=args.domain, log=log, n_pairs=args.pairs, seed=args.seed)
    path = write_evaluation(ev, args.output)
    print(format_evaluation(ev))
    print(f"wrote {Path(path)}")
    return 0
