"""``swarmtopo plot-log LOG -o fig.png``: trajectories and covariance ellipses of a log."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any, cast

from ._options import LOG_HELP, add_topics_option

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo plot-log out/demo/log.npz --domain arena -o trajectories.png
  swarmtopo plot-log run.bag --topics /robot0/odom /robot1/odom --robots 2 -o bag.pdf"""


def register(subparsers: Any) -> None:
    """Add the ``plot-log`` subcommand."""
    p = subparsers.add_parser(
        "plot-log", help="draw trajectories and covariance ellipses of a log",
        description="Draw the estimated trajectories of a sample of robots with their 2-sigma covariance "
                    "ellipses (and the true paths when the log has them), over the domain when given.",
        epilog=EPILOG)
    p.add_argument("log", metavar="LOG", help=LOG_HELP)
    add_topics_option(p)
    p.add_argument("--domain", metavar="DOMAIN|PRESET", help="domain YAML, map_server YAML or preset name")
    p.add_argument("--robots", type=int, default=4, metavar="N", help="number of robots drawn (default 4)")
    p.add_argument("-o", "--output", metavar="FIG", required=True, help="figure file (.png, .pdf, .svg)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Draw the log (over the domain, when given) and save the figure."""
    from ..domain import load_domain  # lazy (as every stage import here): the stages load numba and scipy
    from ..logs import read_log  # lazy
    from ..plot import plot_log, save_figure  # lazy

    log = read_log(args.log, topics=args.topics)
    domain = load_domain(args.domain) if args.domain else None
    ax = plot_log(log, domain, n_robots=args.robots)
    save_figure(cast("Figure", ax.figure), args.output)
    print(f"wrote {args.output}")
    return 0
