"""swarmtopo: topological maps from the uncertain odometry logs of a stochastic robot swarm.

The front door: the main functions and classes, the errors, and every stage as an attribute
(``swarmtopo.swarm.simulate``, ``swarmtopo.probability.probability_map``, ...). The stages, in
pipeline order: :mod:`.domain`, :mod:`.logs`, :mod:`.swarm`, :mod:`.probability`,
:mod:`.topology`, :mod:`.segmentation`, :mod:`.confidence` (the bootstrap over robots, the
count's distribution and the verdict), :mod:`.gvd`, :mod:`.topomap`, then :mod:`.outputs` (the
output folder), :mod:`.plot`, :mod:`.pipeline` (the stages end to end), :mod:`.evaluate`,
:mod:`.export` (map_server maps, the Nav2 route graph and costmap), :mod:`.report` and
:mod:`.experiment`. No module of the package imports this one. The stages load
on first access (PEP 562 ``__getattr__``), so ``import swarmtopo`` alone loads no numba, scipy or
matplotlib.

Examples
--------
>>> import swarmtopo
>>> d = swarmtopo.load_domain("square-1")
>>> log = swarmtopo.simulate(d, swarmtopo.swarm.SimulationParams(n_robots=3, duration=2.0), rng=0)
>>> log.n_robots
3
"""

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__
from .errors import DomainError, LogFormatError, ParameterError, PlanningError, SwarmtopoError, TopologyError

if TYPE_CHECKING:  # the names below load on first use (__getattr__), so that `swarmtopo --help` stays light
    from . import (
        confidence,
        domain,
        evaluate,
        experiment,
        export,
        grid,
        gvd,
        logs,
        outputs,
        pipeline,
        plot,
        probability,
        report,
        segmentation,
        swarm,
        topology,
        topomap,
    )
    from .domain import load_domain
    from .logs import read_log
    from .pipeline import BuildParams, IncrementalMap, build_from_occupancy, build_map
    from .swarm import simulate
    from .topomap import TopoMap

#: The stages, loaded on first access (``swarmtopo.gvd``): importing swarmtopo loads no numba, scipy or matplotlib.
#: ``server`` (its extra) loads on access too but stays out of ``__all__``.
_STAGES = ("confidence", "domain", "evaluate", "experiment", "export", "grid", "gvd", "logs", "outputs", "pipeline",
           "plot", "probability", "report", "segmentation", "server", "swarm", "topology", "topomap")
#: Front-door name -> the stage that defines it.
_NAMES = {"load_domain": "domain", "read_log": "logs", "BuildParams": "pipeline", "build_from_occupancy": "pipeline",
          "build_map": "pipeline", "simulate": "swarm", "TopoMap": "topomap", "IncrementalMap": "pipeline"}

__all__ = [
    "BuildParams",
    "DomainError",
    "IncrementalMap",
    "LogFormatError",
    "ParameterError",
    "PlanningError",
    "SwarmtopoError",
    "TopoMap",
    "TopologyError",
    "__version__",
    "build_from_occupancy",
    "build_map",
    "confidence",
    "domain",
    "evaluate",
    "experiment",
    "export",
    "grid",
    "gvd",
    "load_domain",
    "logs",
    "outputs",
    "pipeline",
    "plot",
    "probability",
    "read_log",
    "report",
    "segmentation",
    "simulate",
    "swarm",
    "topology",
    "topomap",
]


def __getattr__(name: str) -> Any:
    """Load a stage (``swarmtopo.gvd``) or a front-door name (``swarmtopo.build_map``) on first use."""
    if name in _STAGES:
        return importlib.import_module(f".{name}", __name__)
    if name in _NAMES:
        return getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
