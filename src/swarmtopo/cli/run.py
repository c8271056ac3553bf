"""``swarmtopo run [DOMAIN] -o OUT``: the main job, simulate then build (and evaluate)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from ._options import add_build_options, add_sim_options, build_params, stage_progress
from ._talk import jit_notice, logger
from .build import check_warnings, report_build, write_build
from .simulate import simulate_swarm

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["DEFAULT_PRESET", "register", "run"]

DEFAULT_PRESET = "arena"

EPILOG = """examples:
  swarmtopo run -o out/demo                           # the paper's arena, 50 robots, 160 s
  swarmtopo run large --robots 300 --duration 200 -o out/large
  swarmtopo run square-3 --seed 4 --score paper --no-figures -o out/s3"""


def register(subparsers: Any) -> None:
    """Add the ``run`` subcommand."""
    p = subparsers.add_parser(
        "run", help="the main job: simulate, then build (default preset: arena)",
        description="Simulate a swarm exploring DOMAIN, write OUT/log.npz, build the map from the log "
                    "(as 'swarmtopo build'), then compare it with the true map (OUT/evaluation.json).",
        epilog=EPILOG)
    p.add_argument("domain", nargs="?", default=DEFAULT_PRESET, metavar="DOMAIN|PRESET",
                   help=f"domain YAML, map_server YAML or preset name (default {DEFAULT_PRESET})")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="output folder")
    add_sim_options(p)
    add_build_options(p)
    p.add_argument("--no-evaluate", action="store_true", help="skip OUT/evaluation.json (the comparison with the true map)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate, write OUT/log.npz, build, write the outputs and (unless told not to) evaluate."""
    from ..evaluate import evaluate_and_write, format_evaluation  # lazy (as every stage import here): numba, scipy
    from ..pipeline import build_map  # lazy
    from ..plot import plot_log, save_figure  # lazy

    params = build_params(args)
    logger.debug("build parameters: %s", params.flat())
    out = Path(args.output)
    with jit_notice() as clock:
        domain, log = simulate_swarm(args)
        update, close = stage_progress(clock)
        try:
            result = build_map(log, domain, params, progress=update, clip_outside=args.clip_outside)
        finally:
            close()
        check_warnings(result, strict=False)

        def trajectories(figures: Path) -> None:
            ax = plot_log(log, domain)
            save_figure(cast("Figure", ax.figure), figures / "trajectories.png")

        # log.npz, the map and every figure go into one folder swapped into place whole
        write_build(result, out, figures=not args.no_figures, log=log, more_figures=trajectories)
        report_build(result, out)
        if not args.no_evaluate:
            print(format_evaluation(evaluate_and_write(out, domain, log=log)))
    return 0
