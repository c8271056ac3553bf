"""``swarmtopo export OUT --format F [-o DIR]``: ROS/Nav2 files of a build (map_server, route graph, costmap)."""

from __future__ import annotations

import argparse
from typing import Any

from ._options import defer

__all__ = ["register", "run"]

EPILOG = """examples:
  swarmtopo export out/demo --format map_server             # out/demo/export/map.yaml, p_free.yaml
  swarmtopo export out/demo --format nav2-route --segment-length 0.5 -o nav2/
  swarmtopo export out/demo --format costmap --robot-radius 0.1 --inflation-radius 0.3"""


def register(subparsers: Any) -> None:
    """Add the ``export`` subcommand."""
    p = subparsers.add_parser(
        "export", help="write ROS/Nav2 files of a build: map_server maps, the route graph, a costmap, GeoJSON",
        description="Write the map of the build in OUT in a format that ROS and Nav2 read: map_server "
                    "PGM+YAML maps (p_free in 'mode: scale', the obstacles in 'trinary' with the unknown "
                    "state), the roadmap as a nav2_route GeoJSON graph, a Nav2 costmap PGM, or GeoJSON "
                    "with the obstacles.", epilog=EPILOG)
    p.add_argument("output", metavar="OUT", help="output folder of 'swarmtopo build' or 'swarmtopo run'")
    defer(p, _add_format)
    p.add_argument("-o", "--dest", metavar="DIR", help="folder to write into (default OUT/export)")
    p.add_argument("--segment-length", type=float, metavar="M",
                   help="nav2-route: add intermediate nodes at most M metres apart along long edges")
    p.add_argument("--robot-radius", type=float, default=0.0, metavar="M",
                   help="costmap: the robot's inscribed radius [m] (default 0)")
    p.add_argument("--inflation-radius", type=float, default=0.55, metavar="M",
                   help="costmap: inflation radius [m] (default 0.55, Nav2's)")
    p.add_argument("--cost-scaling-factor", type=float, default=10.0, metavar="K",
                   help="costmap: exponential decay rate [1/m] (default 10, Nav2's)")
    p.set_defaults(func=run)


def _add_format(p: argparse.ArgumentParser) -> None:
    from ..export import FORMATS  # lazy (as every stage import here): the stages load numba and scipy

    p.add_argument("--format", required=True, choices=FORMATS, help="what to write")


def run(args: argparse.Namespace) -> int:
    """Write the export and name each file on stdout."""
    from ..export import export_folder  # lazy (as every stage import here): the stages load numba and scipy

    paths = export_folder(args.output, args.format, args.dest, segment_length=args.segment_length,
                          robot_radius=args.robot_radius, inflation_radius=args.inflation_radius,
                          cost_scaling_factor=args.cost_scaling_factor)
    for path in paths:
        print(f"wrote {path}")
    return 0
