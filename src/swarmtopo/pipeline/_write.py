"""The output folder of a build: :func:`write_outputs`, written whole and swapped into place."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._gate import MAX_RECORDS, MAX_TEXT_BYTES, load_json, read_npz
from .._io import atomic_folder, json_default
from ..errors import SwarmtopoError
from ..logs import RobotLog, write_log
from ..outputs import FIGURES, FOLDER_ENTRIES, LOG, SUMMARY, write_maps, write_summary
from ..plot import write_build_figures
from ..topomap import write_topomap
from ._result import MapResult

__all__ = ["write_outputs"]


def write_outputs(result: MapResult, out_dir: str | Path, *, figures: bool = True, log: RobotLog | None = None,
                  extra: Callable[[Path], None] | None = None) -> Path:
    """Write the output folder of a build: ``maps.npz``, ``topomap.*``, ``figures/``, ``summary.json``.

    The whole folder is written into a hidden sibling and then swapped into place
    (:func:`swarmtopo._io.atomic_folder`), so a build killed at any moment leaves either the
    earlier folder, intact, or the new one, complete; never new maps beside an old summary. Nothing
    of an earlier build survives: no old figure (also with ``figures=False``), evaluation,
    report, export or log.

    Parameters
    ----------
    result : MapResult
    out_dir : str or Path
        The output folder; when it exists it must be an earlier output folder (or empty).
    figures : bool
        Write ``figures/``.
    log : RobotLog, optional
        Written as ``log.npz`` (``swarmtopo run``). When None, an existing ``OUT/log.npz`` is kept
        only if it is the log of `result` (same records, robots and metadata: ``run`` writes it
        before the build), and dropped otherwise.
    extra : callable, optional
        ``extra(folder)`` writes more files into the new folder before it is swapped in (for
        example the trajectories figure of ``run``).

    Raises
    ------
    ParameterError
        When `out_dir` is a file or a folder holding files that are not outputs.
    """
    out = Path(out_dir)
    with atomic_folder(out, allowed=FOLDER_ENTRIES, complete=SUMMARY) as staging:
        _write_maps(result, staging)
        # topomap.graphml, topomap.json, topomap.geojson; clearances lowered by sigma_eff (lower bounds)
        write_topomap(result, staging, clearance_margin_m=result.clearance_margin_m)
        if figures:
            write_build_figures(result, staging / FIGURES)
        if log is not None:
            write_log(log, staging / LOG)
        elif _same_log(out / LOG, result):
            _carry(out / LOG, staging / LOG)
        if extra is not None:
            extra(staging)
        write_summary(staging, result.summary())  # last: its presence marks the folder complete
    return out


def _write_maps(result: MapResult, folder: Path) -> None:
    seg = result.segmentation
    write_maps(folder, {
        "p_free": result.p_free.astype(np.float64),
        "obstacles": seg.labels.astype(np.int32),
        "agvd": result.agvd.mask.astype(bool),
        "boundary": seg.boundary.astype(np.int32),
        "distance": result.agvd.distance.astype(np.float64),
        "sites": result.agvd.labels.astype(np.int32),
        "coverage": (np.ones(result.p_free.shape) if result.coverage is None else result.coverage).astype(np.float64),
        "state": (seg.state if result.state is None else result.state).astype(np.int8),
        "estimate": seg.estimate.astype(np.int32),
    })


def _same_log(path: Path, result: MapResult) -> bool:
    """Whether ``path`` holds the log `result` was built from (its record and robot counts and metadata)."""
    info = result.extra.get("log")
    if not isinstance(info, dict) or not path.is_file():
        return False
    try:
        members = read_npz(path, what="robot log", kinds={"metadata": "U", "*": "fiub"}, max_elements=MAX_RECORDS)
        meta = load_json(str(members.get("metadata", "{}")), path=path)
    except SwarmtopoError:
        return False
    want = json.loads(json.dumps(info.get("metadata") or {}, sort_keys=True, default=json_default))
    robot = members.get("robot")
    return (robot is not None and robot.size == info.get("records") and meta == want
            and int(np.unique(robot).size) == info.get("robots") and len(json.dumps(meta)) <= MAX_TEXT_BYTES)


def _carry(source: Path, dest: Path) -> None:
    """Put `source` into the new folder: a hard link (instant), else a copy."""
    with contextlib.suppress(FileExistsError):
        try:
            os.link(source, dest)
        except OSError:
            shutil.copy2(source, dest)
