"""``swarmtopo build LOG --domain D -o OUT`` (or ``--occupancy MAP.yaml``): build the topological map."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import SwarmtopoError
from ..outputs import FIGURES
from ._options import LOG_HELP, add_build_options, add_topics_option, build_params, stage_progress
from ._talk import jit_notice, log_timings, logger

if TYPE_CHECKING:  # pragma: no cover
    from ..logs import RobotLog
    from ..pipeline import MapResult

__all__ = ["add_frame_options", "check_warnings", "register", "report_build", "run", "write_build"]

EPILOG = """examples:
  swarmtopo build log.npz --domain arena -o out/arena
  swarmtopo build run.bag --topics /robot0/pose /robot1/pose --domain lab.yaml -o out/lab
  swarmtopo build --occupancy ../maps/depot.yaml -o out/depot --no-figures"""


def register(subparsers: Any) -> None:
    """Add the ``build`` subcommand."""
    p = subparsers.add_parser(
        "build", help="build the topological map from a log (or from an occupancy grid)",
        description="Build the topological map (obstacles, AGVD roadmap, verdict) of a known domain from a robot "
                    "log, or the AGVD straight from an occupancy grid, and write OUT/summary.json, maps.npz, "
                    "topomap.* and figures/.", epilog=EPILOG)
    p.add_argument("log", nargs="?", metavar="LOG", help=LOG_HELP)
    add_topics_option(p)
    p.add_argument("--domain", metavar="DOMAIN|PRESET", help="domain YAML, map_server YAML or preset name (with LOG)")
    p.add_argument("--occupancy", metavar="MAP.yaml", help="build the AGVD straight from this occupancy grid")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="output folder")
    add_frame_options(p)
    p.add_argument("--dask", metavar="SCHEDULER|auto",
                   help="compute the probability map on Dask (extra 'dask'): a scheduler address such as "
                        "tcp://host:8786, or auto for a local cluster of 2 workers; the other stages stay local")
    add_build_options(p)
    p.set_defaults(func=run)


def add_frame_options(p: argparse.ArgumentParser) -> None:
    """``--initial-poses FILE`` and ``--strict``."""
    p.add_argument("--initial-poses", metavar="FILE",
                   help="CSV robot,x,y,theta: the pose in the map frame [m, m, rad] of each robot's own odometry "
                        "frame (robot: id, topic, namespace or frame id); wins over the bag's /tf_static")
    p.add_argument("--strict", action="store_true",
                   help="treat warnings (another domain in the log's metadata, estimates outside the domain, "
                        "thin coverage, skipped bag topics) as errors: exit status 2, nothing written")


def check_warnings(result: MapResult, *, strict: bool) -> None:
    """Each warning of `result` on stderr; with `strict`, an error (exit status 2) if there is any."""
    for line in result.warnings:
        logger.warning("warning: %s", line)
    if strict and result.warnings:
        raise SwarmtopoError(f"--strict: {len(result.warnings)} warning(s): " + " | ".join(result.warnings))


def report_build(result: MapResult, out: Path) -> None:
    """Two lines on stdout: the folder, the number of obstacles, delta_opt and the AGVD size; the verdict."""
    s = result.summary()
    delta = "" if s["delta_opt"] is None else f", delta_opt = {s['delta_opt']:.3f}"
    print(f"wrote {out}: {s['n_obstacles']} obstacle(s){delta}, AGVD {s['agvd']['cells']} cells")
    if result.assessment is not None:
        print(result.assessment.line())


def write_build(result: MapResult, out: Path, *, figures: bool, log: RobotLog | None = None,
                more_figures: Callable[[Path], None] | None = None) -> None:
    """Write the map first (maps, roadmap, summary, `log` as ``log.npz``), then the figures.

    The map goes in whole (:func:`~swarmtopo.pipeline.write_outputs` swaps its folder into place),
    so a failed or interrupted figure never costs it and never leaves an earlier build's files.
    `more_figures(figures_dir)` draws the command's own figures (``run``'s trajectories). One log
    line each with its time.
    """
    from ..pipeline import write_outputs  # lazy (as every stage import here): the stages load numba and scipy
    from ..plot import write_build_figures  # lazy

    t0 = time.perf_counter()
    write_outputs(result, out, figures=False, log=log)
    logger.info("wrote the map (maps.npz, topomap.*, summary.json) in %.2f s", time.perf_counter() - t0)
    if figures:
        t0 = time.perf_counter()
        write_build_figures(result, out / FIGURES)
        if more_figures is not None:
            more_figures(out / FIGURES)
        logger.info("wrote the figures in %.2f s", time.perf_counter() - t0)


def run(args: argparse.Namespace) -> int:
    """Build from the log (or the occupancy grid) and write the output folder."""
    from ..domain import load_domain  # lazy (as every stage import here): the stages load numba and scipy
    from ..logs import read_initial_poses, read_log  # lazy
    from ..pipeline import build_from_occupancy, build_map, dask_build_map, occupancy_for  # lazy

    params = build_params(args)
    with jit_notice() as clock:
        if args.occupancy:
            if args.log or args.topics:
                raise SwarmtopoError("build: give either LOG [--topics T ...] or --occupancy MAP.yaml, not both")
            domain = load_domain(args.occupancy)
            result = build_from_occupancy(occupancy_for(domain, args.resolution), params, domain=domain)
            log_timings(result.timings)
        else:
            if not args.log or not args.domain:
                raise SwarmtopoError("build: expected LOG --domain D (or --occupancy MAP.yaml)")
            poses = read_initial_poses(args.initial_poses) if args.initial_poses else None
            log = read_log(args.log, topics=args.topics, initial_poses=poses)
            domain = load_domain(args.domain)
            update, close = stage_progress(clock)
            try:
                result = (dask_build_map(log, domain, params, scheduler=args.dask, clip_outside=args.clip_outside)
                          if args.dask else build_map(log, domain, params, progress=update,
                                                      clip_outside=args.clip_outside))
            finally:
                close()
        check_warnings(result, strict=args.strict)
        write_build(result, Path(args.output), figures=not args.no_figures)
    report_build(result, Path(args.output))
    return 0
