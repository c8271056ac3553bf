"""The mapping pipeline end to end (paper Sec. IV): log -> p_free -> barcode -> obstacles -> AGVD, with its trust.

:class:`BuildParams` gathers the parameter classes of the stages and the score:

- ``score="evidence"`` (default): per-robot-group score tiles, the coverage map, the barcode
  with the cells of its bars, a bootstrap over robot groups that gives every H1 feature a
  probability ``q`` of being a real obstacle, the significant features that explored free
  space encloses grown to their edges, the three-state map (free, obstacle, unknown), the
  count's distribution, confidence and verdict, and an AGVD that never enters unknown space
  (edge clearances lowered by the positional uncertainty ``sigma_eff``);
- ``score="paper"``: the paper's pipeline exactly (bit-identical maps); the coverage map is
  added and the verdict is ``"not assessed"``.

:func:`build_map` runs the stages on a robot log (the phases are in ``_evidence``);
:func:`build_from_occupancy` skips the probability map and persistent homology and builds the
AGVD straight from an exact occupancy grid. :func:`write_outputs` writes an output folder:
``summary.json`` and ``maps.npz`` (the contract of :mod:`swarmtopo.outputs`, read back with
:func:`load_summary` and :func:`load_maps`), the roadmap graph ``topomap.*`` and ``figures/``,
each file atomically.

Modules
-------
``_params`` (:class:`BuildParams` and its flat names), ``_result`` (:class:`MapResult`,
:class:`Assessment`, :class:`ObstacleReport`), ``_evidence`` (the phases of both scores) and
``_build`` (the builds) and ``_write`` (the output folder); ``_jit`` (numba's compile time, left
out of ``timings_s`` and reported as ``compile_s``).
"""

from ..outputs import MAP_ARRAYS, load_maps, load_summary
from ._build import Progress, build_from_occupancy, build_map, occupancy_for
from ._dask import dask_build_map
from ._evidence import NOT_ASSESSED
from ._incremental import IncrementalMap
from ._params import SCORES, BuildParams
from ._result import VERDICTS, Assessment, MapResult, ObstacleReport, obstacle_reports
from ._warnings import build_warnings, with_warnings
from ._write import write_outputs

__all__ = ["MAP_ARRAYS", "NOT_ASSESSED", "SCORES", "VERDICTS", "Assessment", "BuildParams", "IncrementalMap", "MapResult",
           "ObstacleReport", "Progress", "build_from_occupancy", "build_map", "dask_build_map", "load_maps", "load_summary",
           "obstacle_reports", "occupancy_for", "write_outputs",
           "build_warnings", "with_warnings"]
