"""The output contract of ``swarmtopo build`` and ``run``: file names, and reading, checking
and writing ``summary.json`` and ``maps.npz``.

This module imports no later stage, so every stage that reads an output folder
(:mod:`swarmtopo.topomap`, :mod:`swarmtopo.evaluate`, :mod:`swarmtopo.report`) reads it here.
Every file is written atomically (a temporary name, then a rename).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from ._gate import MAX_TEXT_BYTES, load_json, read_npz, read_text
from ._io import atomic_write, json_default
from ._validate import _short_repr, check_int, check_number
from ._zip import write_npz
from .errors import ParameterError, SwarmtopoError
from .grid import Grid

__all__ = ["EVALUATION", "EVALUATION_FIELDS", "FIGURES", "FOLDER_ENTRIES", "FORMAT", "LOG", "MAPS", "MAP_ARRAYS",
           "OPTIONAL_MAP_ARRAYS", "REPORT", "STALE_OUTPUTS", "STATE_FREE", "STATE_OBSTACLE", "STATE_UNKNOWN", "SUMMARY",
           "SUMMARY_FIELDS", "TOPOMAP_JSON", "check_agreement", "check_evaluation", "check_summary", "load_maps",
           "load_summary", "savez", "state_map", "write_maps", "write_summary"]

#: ``summary.json``: counts, barcode, grid, parameters, timings, and the map's trust: the
#: distribution of the count, its confidence, the verdict with its reason and advice, each
#: obstacle's confidence and the unknown regions (see ``MapResult.summary``). Folders written
#: before the trust keys existed lack them; readers use ``summary.get``.
SUMMARY = "summary.json"
#: ``maps.npz``: the arrays of :data:`MAP_ARRAYS`, each of the grid's shape.
MAPS = "maps.npz"
#: ``figures/``: the paper's figures for one build.
FIGURES = "figures"
#: ``log.npz``: the simulated log of ``swarmtopo run``.
LOG = "log.npz"
#: ``evaluation.json``: the comparison with the true map.
EVALUATION = "evaluation.json"
#: ``report.html``: the self-contained report.
REPORT = "report.html"
#: The arrays of ``maps.npz``: ``p_free`` (float64), ``obstacles`` (int32 labels: the keep-out
#: shapes the roadmap is built on), ``agvd`` (bool), ``boundary``, ``distance``, ``sites``,
#: ``coverage`` (float64 in [0, 1]: how well the data constrains each cell), ``state`` (int8:
#: :data:`STATE_FREE`, :data:`STATE_OBSTACLE`, :data:`STATE_UNKNOWN`) and ``estimate`` (int32,
#: labelled as ``obstacles`` and within them: the best estimate of each obstacle's shape).
MAP_ARRAYS: tuple[str, ...] = ("p_free", "obstacles", "agvd", "boundary", "distance", "sites", "coverage", "state",
                               "estimate")
#: Arrays of :data:`MAP_ARRAYS` that folders written by earlier versions lack (see :func:`state_map`;
#: without ``estimate`` the best-estimate shapes are ``obstacles``).
OPTIONAL_MAP_ARRAYS: tuple[str, ...] = ("coverage", "state", "estimate")
#: Values of the ``state`` map: a free cell, an obstacle cell, a cell the data does not decide.
STATE_FREE, STATE_OBSTACLE, STATE_UNKNOWN = 0, 1, 2
#: ``topomap.json``: the roadmap graph (networkx node-link), checked against the summary's grid.
TOPOMAP_JSON = "topomap.json"
#: Every entry an output folder may hold (a rebuild replaces the folder whole and refuses one
#: holding anything else): the build's files, ``run``'s log, the evaluation, the report, the
#: roadmap graph in its three formats and ``export/``.
FOLDER_ENTRIES: tuple[str, ...] = (SUMMARY, MAPS, FIGURES, LOG, EVALUATION, REPORT, "topomap.graphml", TOPOMAP_JSON,
                                   "topomap.geojson", "export")
#: Files of an output folder derived from its maps, removed when new maps are written.
STALE_OUTPUTS: tuple[str, ...] = (EVALUATION, REPORT)


#: Version of the output-folder layout, written as ``summary.json`` ``format``. A folder without
#: it was written before the field existed (the same layout); a newer one is refused.
FORMAT = 1


def write_summary(out_dir: str | Path, summary: Mapping[str, Any]) -> Path:
    """Write `summary` as ``OUT/summary.json`` (atomically), with ``format`` (:data:`FORMAT`) first."""
    doc = {"format": FORMAT, **summary}
    return atomic_write(Path(out_dir) / SUMMARY, lambda fh: json.dump(doc, fh, indent=2, default=json_default))


#: zlib level of ``maps.npz``. On the 2000^2 map of ``benchmarks/bench_occupancy.py`` level 1 took
#: 0.54 s for 7.4 MB against 1.11 s for 6.1 MB at numpy's level (zlib's default, 6), on one core.
NPZ_LEVEL = 1


def savez(fh: Any, arrays: Mapping[str, np.ndarray], *, level: int = NPZ_LEVEL) -> None:
    """``numpy.savez_compressed`` of `arrays` into the binary file `fh` at zlib `level`, on every core.

    The same archive layout as numpy's (one deflated ``NAME.npy`` member per array), so
    ``numpy.load`` reads it; the members are deflated in pieces on a thread pool
    (:func:`swarmtopo._zip.write_npz`), and the same arrays give the same bytes.
    """
    write_npz(fh, arrays, level=level)


def write_maps(out_dir: str | Path, arrays: Mapping[str, np.ndarray]) -> Path:
    """Write `arrays` as ``OUT/maps.npz`` (compressed, atomically)."""
    named: dict[str, Any] = dict(arrays)
    return atomic_write(Path(out_dir) / MAPS, lambda fh: savez(fh, named), binary=True)


_NOT_AN_OUTPUT = "expected the output folder of 'swarmtopo build' or 'run'"
#: dtype kinds of the arrays of ``maps.npz`` (numpy kind letters); other arrays: real numbers or bools.
_MAP_KINDS = {"p_free": "f", "obstacles": "iu", "agvd": "b", "boundary": "iu", "distance": "f", "sites": "iu",
              "coverage": "f", "state": "iu", "estimate": "iu", "*": "fiub"}


def load_summary(out_dir: str | Path) -> dict[str, Any]:
    """Read ``OUT/summary.json`` and check it against its schema.

    Returns
    -------
    dict
        The summary (see :meth:`MapResult.summary`); ``Grid.from_dict(summary["grid"])`` works.

    Raises
    ------
    ParameterError
        Naming the file and the field, when it is missing, not a regular file, too big, not a
        JSON object, of a newer ``format``, or when a field breaks the schema (a string where a
        number belongs, a barcode bar without ``birth``, a grid over the cell budget, ...).
    """
    path = Path(out_dir) / SUMMARY
    if not path.exists():
        raise ParameterError(f"{path}: no such file ({_NOT_AN_OUTPUT})")
    summary = load_json(read_text(path, limit=MAX_TEXT_BYTES, what="summary"), path=f"{path}: cannot read summary")
    check_summary(summary, where=str(path))
    return cast("dict[str, Any]", summary)


def load_maps(out_dir: str | Path, *, required: Sequence[str] = ("p_free", "obstacles", "agvd"),
              summary: Mapping[str, Any] | None = None) -> dict[str, np.ndarray]:
    """Read ``OUT/maps.npz`` and check it, and ``OUT/topomap.json``, against ``OUT/summary.json``.

    Parameters
    ----------
    out_dir : str or Path
        The output folder of ``swarmtopo build`` or ``run``.
    required : sequence of str, optional
        Arrays that must be present (of :data:`MAP_ARRAYS`; default ``p_free``, ``obstacles``
        and ``agvd``).
    summary : mapping, optional
        The folder's summary when already read (:func:`load_summary`); default: read it.

    Returns
    -------
    dict of str to ndarray
        Every array of the file; each has the shape ``(ny, nx)`` of the summary's grid.

    Raises
    ------
    ParameterError
        Naming the file, when it is missing or unreadable, lacks a `required` array, holds an
        array of another shape than the grid's or of the wrong dtype (each member is checked
        from its header before it is read), labels more obstacles than the summary counts, or
        when ``topomap.json`` was built on another grid; and as :func:`load_summary`.
    """
    out = Path(out_dir)
    if summary is None:
        summary = load_summary(out)
    grid = Grid.from_dict(summary["grid"])
    shape = grid.shape
    path = out / MAPS
    if not path.exists():
        raise ParameterError(f"{path}: no such file ({_NOT_AN_OUTPUT})")
    maps = read_npz(path, what="maps", kinds=_MAP_KINDS, max_elements=grid.ny * grid.nx, shape=shape,
                    shape_note=" (the grid of summary.json)")
    missing = [k for k in required if k not in maps]
    if missing:
        raise ParameterError(f"{path}: missing array(s) {', '.join(map(repr, missing))}; expected "
                             f"{', '.join(required)} (of {', '.join(MAP_ARRAYS)})")
    for key, arr in maps.items():
        if arr.shape != shape:
            raise ParameterError(f"{path}: array {key!r} has shape {arr.shape}, expected {shape} "
                                 f"(the grid of summary.json)")
    check_agreement(out, summary, maps, grid)
    return maps


def state_map(maps: Mapping[str, np.ndarray]) -> np.ndarray:
    """The three-state map of :func:`load_maps`' arrays, also for folders written before it existed.

    Parameters
    ----------
    maps : mapping of str to ndarray
        Arrays of ``maps.npz`` (at least ``obstacles`` when ``state`` is absent).

    Returns
    -------
    (ny, nx) ndarray of int8
        The stored ``state``; for an older folder without it, :data:`STATE_OBSTACLE` on every
        cell with a non-zero obstacle label and :data:`STATE_FREE` elsewhere (no unknown cells).

    Raises
    ------
    ParameterError
        When ``state`` holds a value other than 0, 1 and 2, or neither ``state`` nor ``obstacles``
        is present.

    Examples
    --------
    >>> state_map({"obstacles": np.array([[0, -1], [2, 0]], dtype=np.int32)}).tolist()
    [[0, 1], [1, 0]]
    """
    if "state" in maps:
        state = np.asarray(maps["state"])
        bad = ~np.isin(state, (STATE_FREE, STATE_OBSTACLE, STATE_UNKNOWN))
        if bad.any():
            raise ParameterError(f"state: expected values 0 (free), 1 (obstacle) or 2 (unknown), got "
                                 f"{state[bad].flat[0]!r}")
        out: np.ndarray = state.astype(np.int8)
        return out
    if "obstacles" not in maps:
        raise ParameterError("maps: expected an array 'state' or 'obstacles', got neither")
    return np.where(np.asarray(maps["obstacles"]) != 0, STATE_OBSTACLE, STATE_FREE).astype(np.int8)


# --------------------------------------------------------------------------- the summary schema

_Check = Callable[[Any, str], None]


def _fail(where: str, expected: str, value: Any) -> ParameterError:
    return ParameterError(f"{where}: expected {expected}, got {_short_repr(value)}")


def _any(value: Any, where: str) -> None:
    """Anything JSON can hold (provenance such as the parameters or the log's metadata)."""


def _num(*, null: bool = False, low: float | None = None, high: float | None = None, inf: bool = False) -> _Check:
    def check(value: Any, where: str) -> None:
        if value is None and null:
            return
        if inf and isinstance(value, float) and value == float("inf"):
            return
        check_number(value, where, low=low, high=high)
    return check


def _int(*, null: bool = False, low: int | None = None) -> _Check:
    def check(value: Any, where: str) -> None:
        if not (value is None and null):
            check_int(value, where, low=low)
    return check


def _str(*, null: bool = False) -> _Check:
    def check(value: Any, where: str) -> None:
        if not (isinstance(value, str) or (value is None and null)):
            raise _fail(where, "a string" + (" or null" if null else ""), value)
    return check


def _list(item: _Check, *, null: bool = False, length: int | None = None) -> _Check:
    def check(value: Any, where: str) -> None:
        if value is None and null:
            return
        if not isinstance(value, list) or (length is not None and len(value) != length):
            raise _fail(where, "a list" if length is None else f"a list of {length} values", value)
        for i, v in enumerate(value):
            item(v, f"{where}[{i}]")
    return check


def _map(fields: Mapping[str, _Check], *, required: Sequence[str] = (), values: _Check = _any,
         null: bool = False) -> _Check:
    """A mapping with these `fields` (others: checked by `values`) and these `required` keys."""
    def check(value: Any, where: str) -> None:
        if value is None and null:
            return
        if not isinstance(value, dict):
            raise _fail(where, "a mapping", value)
        missing = [k for k in required if k not in value]
        if missing:
            raise ParameterError(f"{where}: expected the field(s) {', '.join(map(repr, missing))}, got "
                                 f"{_short_repr(sorted(map(str, value)))}")
        for k, v in value.items():
            fields.get(k, values)(v, f"{where}.{k}")
    return check


_POINT = _list(_num(), length=2)
_GRID = _map({"resolution": _num(low=0.0), "origin": _POINT, "shape": _list(_int(low=1), length=2)},
             required=("resolution", "origin", "shape"))
_BAR = _map({"dim": _int(low=0), "birth": _num(), "death": _num(null=True, inf=True)}, required=("dim", "birth", "death"))
_OBSTACLE = _map({"label": _int(), "centroid": _POINT, "area_m2": _num(low=0.0), "confidence": _num(null=True),
                  "estimate_area_m2": _num(low=0.0)},
                 required=("label", "centroid"))
_REGION = _map({"label": _int(), "bbox": _list(_num(), length=4), "area_m2": _num(low=0.0), "mean_coverage": _num(null=True)},
               required=("label", "bbox"))
_DOMAIN = _map({"name": _str(), "source": _str(null=True), "width": _num(low=0.0), "height": _num(low=0.0),
                "origin": _POINT, "obstacles": _list(_map({}), null=True)}, null=True)
#: The schema of ``summary.json``: every key written by ``MapResult.summary`` (and ``format``).
#: Keys it does not list (provenance added by later versions of the same format) are accepted.
SUMMARY_FIELDS: dict[str, _Check] = {
    "format": _int(low=0), "version": _str(), "source": _str(), "n_obstacles": _int(low=0),
    "n_obstacles_distribution": _map({}, values=_num(low=0.0, high=1.0), null=True),
    "n_obstacles_confidence": _num(null=True, low=0.0, high=1.0), "verdict": _str(null=True),
    "reason": _str(null=True), "advice": _str(null=True), "obstacles": _list(_OBSTACLE, null=True),
    "unknown_regions": _list(_REGION, null=True), "confidence_model": _map({}, values=_num(null=True), null=True),
    "delta_opt": _num(null=True), "alpha_opt": _num(null=True), "barcode": _list(_BAR, null=True),
    "grid": _GRID, "agvd": _map({"cells": _int(low=0), "method": _str()}, null=True),
    "parameters": _map({}, null=True), "timings_s": _map({}, values=_num(null=True), null=True),
    "domain": _DOMAIN, "warnings": _list(_str(), null=True), "domain_path": _str(null=True),
    "log": _map({"records": _int(low=0), "robots": _int(low=0), "metadata": _map({}, null=True)}, null=True),
}
_SUMMARY = _map(SUMMARY_FIELDS)


def _real(value: Any, where: str) -> None:
    """A JSON number of any value (NaN and infinities included: metrics that do not apply), or null."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise _fail(where, "a number or null", value)


def _flag(value: Any, where: str) -> None:
    if value is not None and not isinstance(value, bool):
        raise _fail(where, "true, false or null", value)


_PASSAGE = _map({"sites": _list(_str()), "site_ids": _list(_int()), "width_m": _real, "crossed": _flag})
#: The schema of ``evaluation.json`` (``Evaluation.to_dict``): flags, counts, lists and numbers.
EVALUATION_FIELDS: dict[str, _Check] = {
    **{k: _flag for k in ("count_correct", "agvd_topology_ok", "map_correct", "narrowest_passage_crossed")},
    **{k: _str(null=True) for k in ("domain", "agvd_reference", "planning_method")},
    **{k: _list(_real, null=True) for k in ("iou", "keepout_iou", "agvd_betti", "agvd_loops")},
    "passages": _list(_PASSAGE, null=True),
}
_EVALUATION = _map(EVALUATION_FIELDS, values=_real)


def check_evaluation(evaluation: Any, *, where: str = EVALUATION) -> None:
    """Check a parsed ``evaluation.json``: every field a number (or null) but the flags, names and lists.

    Raises
    ------
    ParameterError
        Naming `where` and the field.
    """
    if not isinstance(evaluation, dict):
        raise ParameterError(f"{where}: expected a JSON object (the output of 'swarmtopo evaluate'), "
                             f"got {type(evaluation).__name__}")
    try:
        _EVALUATION(evaluation, "evaluation")
    except SwarmtopoError as err:
        field, _, rest = str(err).partition(": ")
        raise ParameterError(f"{where}: field {field.removeprefix('evaluation.')!r}: {rest}") from None


def check_summary(summary: Any, *, where: str = SUMMARY) -> None:
    """Check a parsed ``summary.json`` against :data:`SUMMARY_FIELDS`, its ``format`` and its grid.

    Raises
    ------
    ParameterError
        Naming `where` and the field: ``"OUT/summary.json: field 'barcode[2]': expected the
        field(s) 'birth', got ['death', 'dim']"``.
    """
    if not isinstance(summary, dict) or "grid" not in summary:
        raise ParameterError(f"{where}: missing field 'grid' ({_NOT_AN_OUTPUT})")
    grid = summary["grid"]
    if not isinstance(grid, dict) or any(k not in grid for k in ("resolution", "origin", "shape")):
        raise ParameterError(f"{where}: field 'grid': expected {{resolution, origin, shape}}, got {_short_repr(grid)}")
    fmt = summary.get("format", 0)
    if isinstance(fmt, int) and not isinstance(fmt, bool) and fmt > FORMAT:
        raise ParameterError(f"{where}: field 'format': expected an output folder of format {FORMAT} or older, got "
                             f"format {fmt} (written by a newer swarmtopo: upgrade to read it)")
    try:
        Grid.from_dict(grid)
    except SwarmtopoError as err:
        raise ParameterError(f"{where}: field 'grid': {err}") from None
    if "n_obstacles" not in summary:
        raise ParameterError(f"{where}: missing field 'n_obstacles' ({_NOT_AN_OUTPUT})")
    try:
        _SUMMARY(summary, "summary")
    except SwarmtopoError as err:
        field, _, rest = str(err).partition(": ")
        raise ParameterError(f"{where}: field {field.removeprefix('summary.')!r}: {rest}") from None
    if (summary.get("delta_opt") is None) != (summary.get("alpha_opt") is None):
        raise ParameterError(f"{where}: fields 'delta_opt', 'alpha_opt': expected both or neither, got "
                             f"{_short_repr(summary.get('delta_opt'))} and {_short_repr(summary.get('alpha_opt'))}")


def check_agreement(out_dir: str | Path, summary: Mapping[str, Any], maps: Mapping[str, np.ndarray],
                    grid: Grid) -> None:
    """The files of one folder agree: obstacle labels within the summary's count, the roadmap's grid.

    Raises
    ------
    ParameterError
        When ``maps.npz`` labels more obstacles than ``summary.json`` counts, or ``topomap.json``
        was built on another grid or another obstacle count (a folder mixed from two builds).
    """
    out = Path(out_dir)
    n_obs = int(summary["n_obstacles"])
    for key in ("obstacles", "estimate"):
        labels = maps.get(key)
        if labels is not None and labels.size and int(labels.max()) > n_obs:
            raise ParameterError(f"{out / MAPS}: array {key!r} labels obstacle {int(labels.max())}, but "
                                 f"{SUMMARY} counts {n_obs} (files from different builds?)")
    path = out / TOPOMAP_JSON
    if not path.is_file():
        return
    doc = load_json(read_text(path, limit=MAX_TEXT_BYTES, what="roadmap graph"), path=path)
    graph = doc.get("graph") if isinstance(doc, dict) else None
    if not isinstance(graph, dict):
        raise ParameterError(f"{path}: field 'graph': expected a mapping (networkx node-link), got "
                             f"{_short_repr(graph)}")
    want = {"resolution": grid.resolution, "origin": list(grid.origin), "shape": list(grid.shape)}
    for key, value in want.items():
        if key in graph and graph[key] != value:
            raise ParameterError(f"{path}: field 'graph.{key}': expected {value!r} as in {SUMMARY}, got "
                                 f"{_short_repr(graph[key])} (files from different builds?)")
    if "n_obstacles" in graph and graph["n_obstacles"] != n_obs:
        raise ParameterError(f"{path}: field 'graph.n_obstacles': expected {n_obs} as in {SUMMARY}, got "
                             f"{_short_repr(graph['n_obstacles'])} (files from different builds?)")
