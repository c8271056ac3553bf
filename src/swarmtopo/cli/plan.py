"""``swarmtopo plan``: paths on a built topological map.

    swarmtopo plan OUT --start X Y --goal X Y [--k K] [--clearance-weight W] [-o path.json] [--plot fig.png]

Writes ``{"paths": [{"polyline", "length", "min_clearance", "signature", "cost"}, ...], ...}``
(metres, cheapest first) to ``-o`` or to stdout; when fewer than K homotopy classes exist on the
roadmap the document says so (``"complete": false``, ``"message"``) and one line goes to stderr.
Bad requests (a point outside the map, inside an obstacle, non-finite, or a goal unreachable
from the start) raise :class:`~swarmtopo.errors.PlanningError`, which the CLI reports as one line
on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any, cast

from .._io import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

from ._options import add_max_cells_option

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo plan out/demo --start 0.2 0.2 --goal 1.3 1.9
  swarmtopo plan out/demo --start 0.2 0.2 --goal 1.3 1.9 --k 3 --clearance-weight 0.05 -o paths.json --plot paths.png"""


def register(subparsers: Any) -> None:
    """Add the ``plan`` subcommand to the ``swarmtopo`` parser."""
    p = subparsers.add_parser("plan", help="plan paths on a built topological map (roadmap)",
                              description="Shortest collision-free paths on the roadmap of a built map, "
                                          "optionally up to K of them in distinct homotopy classes.",
                              epilog=EPILOG)
    p.add_argument("out_dir", metavar="OUT", help="output folder of 'swarmtopo build' or 'swarmtopo run'")
    add_max_cells_option(p)
    p.add_argument("--start", nargs=2, type=float, metavar=("X", "Y"), required=True, help="start [m]")
    p.add_argument("--goal", nargs=2, type=float, metavar=("X", "Y"), required=True, help="goal [m]")
    p.add_argument("--k", type=int, default=1, metavar="K", help="number of paths in distinct homotopy classes (default 1)")
    p.add_argument("--clearance-weight", type=float, default=0.0, metavar="W",
                   help="favour clearance: edge cost = length + W * integral of ds/clearance, W in m (default 0)")
    p.add_argument("--connect", choices=("retract", "shortest"), default="retract",
                   help="join the roadmap by clearance ascent (default) or by the shortest grid path")
    p.add_argument("-o", "--output", metavar="path.json", help="write the paths here (default: stdout)")
    p.add_argument("--plot", metavar="fig.png", help="draw the map, the roadmap and the paths")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Plan on OUT's roadmap; write or print the paths; draw them when asked."""
    from ..plot import figure_format, plot_topomap, save_figure  # lazy (as every stage import here): numba, scipy
    from ..topomap import TopoMap  # lazy

    if args.plot:
        figure_format(args.plot)  # a bad suffix fails before anything is planned or written
    topo = TopoMap.load(args.out_dir)
    result = topo.plan(tuple(args.start), tuple(args.goal), k=args.k, clearance_weight=args.clearance_weight,
                       connect=args.connect)
    doc = result.to_dict()
    if args.output:
        atomic_write(args.output, lambda fh: json.dump(doc, fh, indent=1, allow_nan=False))
        best = result.paths[0]
        print(f"wrote {args.output}: {len(result.paths)} path(s), shortest {best.length:.3f} m, "
              f"min clearance {best.min_clearance:.3f} m")
    else:
        print(json.dumps(doc, allow_nan=False))
    if args.plot:
        ax = plot_topomap(topo, paths=result.paths)
        save_figure(cast("Figure", ax.figure), args.plot)
    if not result.complete:
        print(f"swarmtopo plan: {result.message}", file=sys.stderr)
    return 0
