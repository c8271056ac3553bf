"""``swarmtopo simulate DOMAIN -o log.npz``: simulate a swarm and write its log."""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any

from ._options import add_sim_options, sim_params, step_progress
from ._talk import jit_notice, logger

if TYPE_CHECKING:  # pragma: no cover
    from ..domain import Domain
    from ..logs import RobotLog

__all__ = ["register", "run", "simulate_swarm"]

EPILOG = """examples:
  swarmtopo simulate arena -o log.npz                       # the paper's experiment: 50 robots, 160 s
  swarmtopo simulate square-3 --robots 100 --duration 80 --seed 2 -o log.csv
  swarmtopo simulate my-domain.yaml --legacy-motion -o log.npz"""


def register(subparsers: Any) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser(
        "simulate", help="simulate a swarm and write its log (CSV or NPZ)",
        description="Simulate robots on correlated random walks with odometry fused by an EKF (no position fixes) "
                    "and write their position estimates (mean, 2x2 covariance) and true positions.",
        epilog=EPILOG)
    p.add_argument("domain", metavar="DOMAIN|PRESET", help="domain YAML, map_server YAML or preset name")
    p.add_argument("-o", "--output", metavar="LOG", required=True, help="log file (.csv or .npz)")
    add_sim_options(p)
    p.set_defaults(func=run)


def simulate_swarm(args: argparse.Namespace) -> tuple[Domain, RobotLog]:
    """The domain of ``args.domain`` and the log simulated with the simulation flags."""
    from ..domain import load_domain  # lazy (as every stage import here): the stages load numba and scipy
    from ..swarm import simulate  # lazy

    domain = load_domain(args.domain)
    params = sim_params(args)
    logger.debug("simulating %s (seed %d) with %s", domain.name, args.seed, params.to_dict())
    update, close = step_progress("simulate")
    t0 = time.perf_counter()
    try:
        log = simulate(domain, params, rng=args.seed, progress=update)
    finally:
        close()
    logger.info("simulated %d robots for %g s: %d records in %.2f s", log.n_robots, params.duration, len(log),
                time.perf_counter() - t0)
    return domain, log


def run(args: argparse.Namespace) -> int:
    """Simulate and write the log."""
    from ..logs import write_log  # lazy: the stages load numba and scipy

    with jit_notice():
        _, log = simulate_swarm(args)
    write_log(log, args.output)
    print(f"wrote {args.output}: {len(log)} records from {log.n_robots} robots")
    return 0
