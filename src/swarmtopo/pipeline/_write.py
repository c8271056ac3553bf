"""The output folder of a build: :func:`write_outputs`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..outputs import FIGURES, STALE_OUTPUTS, write_maps, write_summary
from ..plot import write_build_figures
from ..topomap import write_topomap
from ._result import MapResult

__all__ = ["write_outputs"]


def write_outputs(result: MapResult, out_dir: str | Path, *, figures: bool = True) -> Path:
    """Write ``maps.npz``, ``topomap.*``, ``figures/`` and ``summary.json`` into `out_dir`.

    Each file is written atomically; ``evaluation.json`` and ``report.html`` of an earlier build
    (derived from its maps) are removed first.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for stale in STALE_OUTPUTS:  # derived from an earlier build's maps: no longer true
        (out / stale).unlink(missing_ok=True)
    seg = result.segmentation
    write_maps(out, {
        "p_free": result.p_free.astype(np.float64),
        "obstacles": seg.labels.astype(np.int32),
        "agvd": result.agvd.mask.astype(bool),
        "boundary": seg.boundary.astype(np.int32),
        "distance": result.agvd.distance.astype(np.float64),
        "sites": result.agvd.labels.astype(np.int32),
        "coverage": (np.ones(result.p_free.shape) if result.coverage is None else result.coverage).astype(np.float64),
        "state": (seg.state if result.state is None else result.state).astype(np.int8),
    })
    # topomap.graphml, topomap.json, topomap.geojson; clearances lowered by sigma_eff (lower bounds)
    write_topomap(result, out, clearance_margin_m=result.clearance_margin_m)
    if figures:
        write_build_figures(result, out / FIGURES)
    write_summary(out, result.summary())
    return out
