"""Resuming an experiment: every finished run's row is kept in ``OUT/runs.jsonl`` as it arrives.

One JSON line per finished run: ``{"spec": <the run's settings>, "row": <its results.csv row>}``.
:func:`finished_rows` reads them back and keeps the rows of the runs whose settings are exactly
those of a run still planned (the run name, domain, robots, duration, speed, seed, simulation
and build options, planning metric, outputs); a run that failed with an error, or whose
settings changed, runs again. A torn last line (an interrupted write) is ignored.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ._model import RunSpec

__all__ = ["ROWS_FILE", "finished_rows", "record_row", "spec_key"]

#: The file of finished rows inside an experiment's output folder.
ROWS_FILE = "runs.jsonl"


def spec_key(spec: RunSpec) -> str:
    """The settings of a run, as JSON (its position and folder left out)."""
    d = asdict(spec)
    d.pop("index")
    d.pop("run_dir")
    return json.dumps(d, sort_keys=True, default=str)


def _plain(value: Any) -> Any:
    """numpy scalars as Python numbers (json's fallback)."""
    item = getattr(value, "item", None)
    if callable(item):
        return item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def record_row(out_dir: str | Path, spec: RunSpec, row: Mapping[str, Any]) -> None:
    """Append the finished run's row to ``OUT/runs.jsonl`` (flushed at once)."""
    line = json.dumps({"spec": spec_key(spec), "row": dict(row)}, default=_plain)
    with open(Path(out_dir) / ROWS_FILE, "a", encoding="utf-8") as fh:
        fh.write(line + "\n")
        fh.flush()


def _lines(path: Path) -> Iterable[dict[str, Any]]:
    if not path.exists():
        return
    for text in path.read_text(encoding="utf-8").splitlines():
        try:
            entry = json.loads(text)
        except json.JSONDecodeError:  # a line torn by an interrupted run
            continue
        if isinstance(entry, dict) and isinstance(entry.get("row"), dict):
            yield entry


def finished_rows(out_dir: str | Path, specs: Sequence[RunSpec]) -> dict[int, dict[str, Any]]:
    """Run index -> the row already recorded for that run with the same settings and no error.

    Examples
    --------
    >>> import tempfile
    >>> spec = RunSpec(0, "square-1-r5-T20-s0", "square-1", "square-1", 5, 20.0, None, 0)
    >>> with tempfile.TemporaryDirectory() as out:
    ...     record_row(out, spec, {"run": spec.run, "error": "", "iou": 0.5})
    ...     done = finished_rows(out, [spec])
    ...     other = finished_rows(out, [RunSpec(0, spec.run, "square-1", "square-1", 5, 20.0, None, 1)])
    >>> done, other
    ({0: {'run': 'square-1-r5-T20-s0', 'error': '', 'iou': 0.5}}, {})
    """
    wanted = {spec_key(s): s.index for s in specs}
    done: dict[int, dict[str, Any]] = {}
    for entry in _lines(Path(out_dir) / ROWS_FILE):
        index = wanted.get(str(entry.get("spec")))
        row = entry["row"]
        if index is None or row.get("error"):
            continue
        done[index] = row
    return done
