"""Option groups that several subcommands share, and the progress bars shown on a terminal.

Choices and defaults come from the parameter classes of the library
(:class:`~swarmtopo.swarm.SimulationParams`, :class:`~swarmtopo.probability.ProbabilityParams`,
:class:`~swarmtopo.topology.TopologyParams`, :class:`~swarmtopo.gvd.GvdParams`,
:class:`~swarmtopo.confidence.ConfidenceParams`, :class:`~swarmtopo.pipeline.BuildParams`);
nothing here re-types them. Those classes live in the stages (numba, scipy), so the option groups
that read them are added late (:func:`defer`): ``swarmtopo --help`` builds none of them.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from .._gate import DEFAULT_MAX_CELLS
from ._talk import StageLines, logger

if TYPE_CHECKING:  # pragma: no cover
    from ..pipeline import BuildParams
    from ..pipeline._jit import JitClock
    from ..swarm import SimulationParams

__all__ = ["LOG_HELP", "add_build_options", "add_confidence_options", "add_sim_options", "add_topics_option", "build_params",
           "add_max_cells_option", "defer", "sim_params", "stage_progress", "step_progress"]

LOG_HELP = "robot log: .csv, .npz, ROS 1 .bag, or ROS 2 bag folder / .db3 / .mcap"

#: SimulationParams field -> (flag, type, metavar, help). Defaults are read from SimulationParams
#: (``{field}`` in a help is replaced by that field's default).
_SIM_FLAGS: dict[str, tuple[str, type, str, str]] = {
    "n_robots": ("--robots", int, "N", "number of robots"),
    "duration": ("--duration", float, "S", "exploration time T [s]"),
    "dt": ("--dt", float, "S", "integration step [s]"),
    "speed": ("--speed", float, "V", "robot speed v [m/s]"),
    "p_turn": ("--p-turn", float, "P",
               "probability p_th of a new random heading in each --turn-interval, {turn_interval:g} s unless given"),
    "turn_interval": ("--turn-interval", float, "S",
                      "time base of --p-turn [s]: turns are a Poisson process, p_th per S seconds whatever --dt"),
    "sensing_radius": ("--sensing-radius", float, "M", "collision-avoidance sensing radius [m]"),
    "record_interval": ("--record-interval", float, "S", "time between recorded estimates [s]"),
    "motion_noise": ("--motion-noise", float, "V", "time-driven variance rate of the motion noise W [m^2/s]"),
    "motion_noise_per_m": ("--motion-noise-per-m", float, "V",
                           "variance of the motion noise W per metre travelled (wheel slip) [m^2/m]"),
    "compass_noise": ("--compass-noise", float, "RAD", "compass standard deviation [rad]"),
    "compass_interval": ("--compass-interval", float, "S",
                         "time between compass readings [s]; shorter than --dt reads every step"),
    "heading_noise": ("--heading-noise", float, "V", "heading random-walk variance rate [rad^2/s]"),
    "encoder_noise": ("--encoder-noise", float, "V", "relative std of the wheel-encoder distance of one step"),
    "encoder_noise_per_m": ("--encoder-noise-per-m", float, "V",
                            "variance of the wheel-encoder distance per metre travelled [m^2/m]"),
    "start_band": ("--start-band", float, "M", "robots start within this distance of the boundary [m]"),
}


# --------------------------------------------------------------------------- simulation


def defer(p: argparse.ArgumentParser, add: Callable[[argparse.ArgumentParser], None]) -> None:
    """``add(p)`` when `p` is used (parsed, or its help shown), if `p` can wait (the CLI's parsers); else now."""
    later = getattr(p, "defer", None)
    if later is None:
        add(p)
    else:
        later(add)


def _legacy_help() -> str:
    """The help of ``--legacy-motion``: the values of LEGACY_SEMANTICS under their flags."""
    from ..swarm import LEGACY_SEMANTICS  # the stages load numba: only when this parser is used

    values = ", ".join(f"{_SIM_FLAGS[name][0]} {'per step' if value is None else value}"
                       for name, value in LEGACY_SEMANTICS.items())
    return (f"version 0.1's step-based motion and odometry: {values}; "
            "flags given explicitly apply on top")


def add_sim_options(p: argparse.ArgumentParser) -> None:
    """The simulation flags (paper Sec. III and V-A), ``--legacy-motion`` and ``--seed`` (added late, :func:`defer`)."""
    defer(p, _add_sim_options)


def _add_sim_options(p: argparse.ArgumentParser) -> None:
    from ..swarm import SimulationParams  # the stages load numba: only when this parser is used

    g = p.add_argument_group("simulation (paper Sec. III and V-A)")
    defaults = SimulationParams()
    for name, (flag, typ, metavar, text) in _SIM_FLAGS.items():
        g.add_argument(flag, dest=f"sim_{name}", type=typ, default=None, metavar=metavar,
                       help=f"{text.format(**defaults.to_dict())} (default {getattr(defaults, name)})")
    g.add_argument("--legacy-motion", dest="sim_legacy_motion", action="store_true", help=_legacy_help())
    g.add_argument("--seed", type=int, default=0, metavar="N", help="random seed (default 0)")


def sim_params(args: argparse.Namespace) -> SimulationParams:
    """The SimulationParams of the given flags (the others keep their defaults).

    With ``--legacy-motion`` the starting point is :data:`~swarmtopo.swarm.LEGACY_SEMANTICS`
    instead of the defaults; the flags given explicitly still override it.
    """
    from ..swarm import LEGACY_SEMANTICS, SimulationParams  # the stages load numba: only when a command runs

    base: dict[str, Any] = dict(LEGACY_SEMANTICS) if getattr(args, "sim_legacy_motion", False) else {}
    given = {name: getattr(args, f"sim_{name}") for name in _SIM_FLAGS
             if getattr(args, f"sim_{name}", None) is not None}
    return SimulationParams(**{**base, **given})


# --------------------------------------------------------------------------- map building


def add_build_options(p: argparse.ArgumentParser) -> None:
    """The map-building flags (paper Sec. IV), the score and its confidence, and ``--no-figures`` (late, :func:`defer`)."""
    defer(p, _add_build_options)


def _add_build_options(p: argparse.ArgumentParser) -> None:
    from ..gvd import GvdParams  # lazy (as every stage import here): the stages load numba and scipy
    from ..pipeline import BuildParams  # lazy
    from ..probability import ProbabilityParams  # lazy
    from ..topology import TopologyParams  # lazy

    prob, topo, gvd, build = ProbabilityParams(), TopologyParams(), GvdParams(), BuildParams()
    g = p.add_argument_group("map building (paper Sec. IV)")
    g.add_argument("--score", choices=BuildParams.SCORES, default=build.score,
                   help="evidence: significant features with a bootstrap confidence, coverage and unknown space; "
                        f"paper: the paper's pipeline exactly (default {build.score})")
    g.add_argument("--resolution", type=float, default=None,
                   help="cell side [m] (default: a few hundred cells along the longer side; a map's own pixels)")
    g.add_argument("--rescale", choices=ProbabilityParams.RESCALES, default=prob.rescale,
                   help=f"score rescaling: robust quantile or the paper's max (default {prob.rescale})")
    g.add_argument("--quantile", type=float, default=prob.quantile,
                   help=f"quantile for --rescale quantile (default {prob.quantile})")
    g.add_argument("--no-truncate", action="store_true",
                   help="use the paper's plain cell integrals instead of Gaussians conditioned on the domain")
    g.add_argument("--kernel", choices=ProbabilityParams.KERNELS, default=None,
                   help="what the score integrates: a Gaussian per record (point, Eq. 2) or per path segment "
                        "from a robot's previous record (segment); default segment for --score evidence, point "
                        "for --score paper (always Eq. 2)")
    g.add_argument("--segment-max-gap", type=float, default=prob.segment_max_gap_s, metavar="S",
                   help="--kernel segment joins records of a robot at most S seconds apart "
                        f"(default {prob.segment_max_gap_s:g})")
    g.add_argument("--gvd-method", choices=GvdParams.METHODS, default=gvd.method,
                   help="corrected wave propagation or the paper's Algorithm 1 taken literally")
    g.add_argument("--roadmap", choices=GvdParams.ROADMAPS, default=gvd.roadmap,
                   help="corridors: the GVD plus the medial axis of corridors and dead ends; gvd: the paper's pure "
                        f"GVD (default {gvd.roadmap}; --score paper always uses gvd)")
    g.add_argument("--robot-radius", type=float, default=gvd.robot_radius, metavar="R",
                   help="robot radius [m]: the roadmap keeps only edges with at least this clearance "
                        f"(default {gvd.robot_radius:g})")
    g.add_argument("--min-obstacle-area", type=float, default=gvd.min_obstacle_area, metavar="A",
                   help="--occupancy: remove occupied specks and free islands of at most A m^2 (default: 2x2 "
                        "cells, the noise of one range return; 0 keeps all)")
    g.add_argument("--ph-backend", choices=TopologyParams.BACKENDS, default=topo.backend, help="cubical-complex library")
    g.add_argument("--no-figures", action="store_true", help="skip OUT/figures/")
    g.add_argument("--clip-outside", action="store_true",
                   help="keep estimates more than 6 sigma outside the domain (with a warning and their count) "
                        "instead of refusing the log")
    add_max_cells_option(g)
    _add_confidence_options(p)


def _cell_count(text: str) -> int:
    """``--max-cells``: a positive whole number, also written as ``5e7``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive whole number of cells, got {text!r}") from None
    if not (value >= 1 and value.is_integer() and value < 2**63):
        raise argparse.ArgumentTypeError(f"expected a positive whole number of cells, got {text!r}")
    return int(value)


def add_max_cells_option(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--max-cells N``: the cell budget of every grid, image and array read or built (main applies it)."""
    p.add_argument("--max-cells", type=_cell_count, default=None, metavar="N",
                   help=f"most cells of any grid, image or map array (default {DEFAULT_MAX_CELLS:.0e}); "
                        "inputs over it are refused before anything is allocated")


def add_confidence_options(p: argparse.ArgumentParser) -> None:
    """``--confidence`` and ``--bootstrap`` (the verdict of ``--score evidence``; late, :func:`defer`)."""
    defer(p, _add_confidence_options)


def _add_confidence_options(p: argparse.ArgumentParser) -> None:
    from ..confidence import ConfidenceParams  # the stages load numba: only when this parser is used

    conf = ConfidenceParams()
    g = p.add_argument_group("confidence (--score evidence)")
    g.add_argument("--confidence", type=float, default=conf.confidence, metavar="P",
                   help="the verdict is 'confident' when the count's probability is at least P "
                        f"(default {conf.confidence})")
    g.add_argument("--bootstrap", type=int, default=conf.n_bootstrap, metavar="B",
                   help=f"bootstrap resamples of the robots (default {conf.n_bootstrap})")
    g.add_argument("--smallest-obstacle", type=float, default=conf.smallest_obstacle_m, metavar="M",
                   help="width of the smallest obstacle the verdict must see, metres; 'uncertain' when the "
                        "positional blur is wider, when one that small could be missed or when a counted one is "
                        f"smaller (default {conf.smallest_obstacle_m}, the paper's smallest)")
    g.add_argument("--roadmap-risk", type=float, default=None, metavar="Q",
                   help="the roadmap keeps out of every uncounted hole that is an obstacle with probability Q or "
                        "more, and of the free space where an uncounted obstacle of --smallest-obstacle cannot be "
                        "ruled out at risk Q (default 1 - the --confidence; 1 blocks none)")
    g.add_argument("--thinnest-obstacle", type=float, default=None, metavar="M",
                   help="thickness of the thinnest obstacle the map must resolve, metres: the verdict and "
                        "the hidden-obstacle scan also consider bars M thick and --smallest-obstacle long "
                        "(default: discs of --smallest-obstacle only)")


def build_params(args: argparse.Namespace) -> BuildParams:
    """The BuildParams of the map-building flags."""
    from ..confidence import ConfidenceParams  # lazy (as every stage import here): the stages load numba and scipy
    from ..gvd import GvdParams  # lazy
    from ..pipeline import BuildParams  # lazy
    from ..probability import ProbabilityParams  # lazy
    from ..topology import TopologyParams  # lazy

    return BuildParams(
        resolution=args.resolution,
        probability=ProbabilityParams(rescale=args.rescale, quantile=args.quantile, truncate=not args.no_truncate,
                                      kernel=args.kernel, segment_max_gap_s=args.segment_max_gap),
        topology=TopologyParams(backend=args.ph_backend),
        gvd=GvdParams(method=args.gvd_method, roadmap=args.roadmap, robot_radius=args.robot_radius,
                      min_obstacle_area=args.min_obstacle_area),
        score=args.score,
        confidence=ConfidenceParams(n_bootstrap=args.bootstrap, confidence=args.confidence,
                                    smallest_obstacle_m=args.smallest_obstacle, roadmap_risk=args.roadmap_risk,
                                    thinnest_obstacle_m=args.thinnest_obstacle),
    )


def add_topics_option(p: argparse.ArgumentParser) -> None:
    """``--topics``: the robot topics of a ROS bag."""
    p.add_argument("--topics", nargs="+", action="extend", metavar="TOPIC", default=None,
                   help="ROS bags only: read just these robot topics (default: every "
                        "PoseWithCovarianceStamped or Odometry topic); give LOG first")


# --------------------------------------------------------------------------- progress bars


def _bar_wanted() -> bool:
    """A tqdm bar: on a terminal, unless ``-q`` (the logger at warnings only)."""
    return sys.stderr.isatty() and logger.isEnabledFor(logging.INFO)


def step_progress(desc: str, unit: str = "step") -> tuple[Callable[[int, int], None] | None, Callable[[], None]]:
    """``(update(done, total), close())`` of a bar on a terminal (not with ``-q``); ``(None, no-op)`` otherwise."""
    if not _bar_wanted():
        return None, lambda: None
    state: dict[str, Any] = {"bar": None}

    def update(done: int, total: int) -> None:
        if state["bar"] is None:
            state["bar"] = tqdm(total=total, desc=desc, unit=unit, leave=False, dynamic_ncols=True)
        bar = state["bar"]
        bar.update(done - bar.n)

    def close() -> None:
        if state["bar"] is not None:
            state["bar"].close()

    return update, close


def stage_progress(clock: JitClock | None = None,
                   what: str = "build") -> tuple[Callable[[str, int, int], None] | None, Callable[[], None]]:
    """``(update(name, i, n), close())`` of the build's stages.

    On a terminal a tqdm bar; without one (or with ``-v``) one log line per finished stage with
    its time, numba's compiler (`clock`) left out (:class:`~._talk.StageLines`); with ``-q``
    ``(None, no-op)``.
    """
    if not logger.isEnabledFor(logging.INFO):
        return None, lambda: None
    if not sys.stderr.isatty() or logger.isEnabledFor(logging.DEBUG):
        lines = StageLines(what, clock)
        return lines, lines.close
    state: dict[str, Any] = {"bar": None}

    def update(name: str, i: int, n: int) -> None:
        if state["bar"] is None:
            state["bar"] = tqdm(total=n, desc="build", unit="stage", leave=False)
        state["bar"].set_postfix_str(name)
        state["bar"].update(i - state["bar"].n)

    def close() -> None:
        if state["bar"] is not None:
            state["bar"].update(state["bar"].total - state["bar"].n)
            state["bar"].close()

    return update, close
