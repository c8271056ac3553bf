"""``swarmtopo report OUT``: one self-contained HTML page of a build (OUT/report.html)."""

from __future__ import annotations

import argparse
from typing import Any

from ._options import add_max_cells_option

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo report out/demo                      # writes out/demo/report.html
  swarmtopo report out/lab --evaluate --domain lab.yaml --title "Lab, 12 May" -o lab.html"""


def register(subparsers: Any) -> None:
    """Add the ``report`` subcommand."""
    p = subparsers.add_parser(
        "report", help="write OUT/report.html: the stages, the evaluation and the parameters on one page",
        description="Write a self-contained HTML report (images embedded) of the build in OUT: every stage, "
                    "the roadmap graph, an example plan, the evaluation and the timings.", epilog=EPILOG)
    p.add_argument("output", metavar="OUT", help="output folder of 'swarmtopo build' or 'swarmtopo run'")
    add_max_cells_option(p)
    p.add_argument("--domain", metavar="DOMAIN|PRESET",
                   help="true domain (default: the one recorded in OUT/summary.json)")
    p.add_argument("--log", help="robot log for the trajectories (default OUT/log.npz when present)")
    p.add_argument("--evaluate", action="store_true",
                   help="run 'swarmtopo evaluate' first (writes OUT/evaluation.json)")
    p.add_argument("--title", help="page title")
    p.add_argument("-o", "--html", metavar="FILE", help="write the page here instead of OUT/report.html")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """(Evaluate and) write the HTML report."""
    from ..evaluate import evaluate_output, write_evaluation  # lazy (as every stage import here): numba, scipy
    from ..report import write_report  # lazy

    if args.evaluate:
        ev = evaluate_output(args.output, domain=args.domain, log=args.log)
        print(f"wrote {write_evaluation(ev, args.output)}")
    path = write_report(args.output, domain=args.domain, log=args.log, title=args.title, path=args.html)
    print(f"wrote {path}")
    return 0
