"""The CSV log reader of swarmtopo 0.2 (line by line, str.split and float()), kept as the baseline of
benchmarks/bench_csv.py and the reference of tests/logs/test_logs_csv_parser.py.

Header ``robot,t,x,y,var_x,cov_xy,var_y[,true_x,true_y]``, ``# swarmtopo {json}`` metadata.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from swarmtopo.errors import LogFormatError
from swarmtopo.logs._model import REQUIRED_COLUMNS, TRUE_COLUMNS, RobotLog, from_columns

__all__ = ["read_csv"]

_META_PREFIX = "swarmtopo "


@dataclass
class _Table:
    """The parsed lines of a CSV log: metadata comment, header, data rows and their line numbers."""

    metadata: dict[str, Any] = field(default_factory=dict)
    header: list[str] | None = None
    rows: list[list[str]] = field(default_factory=list)
    line_numbers: list[int] = field(default_factory=list)


def read_csv(path: Path) -> RobotLog:
    """Read and validate a CSV log (messages name the file and line)."""
    try:
        text = path.read_text(encoding="utf-8-sig")  # a leading BOM (Excel) is not part of the header
    except (OSError, UnicodeDecodeError) as err:
        raise LogFormatError(f"{path}: cannot read log: {err}") from err
    table = _parse(text, path)
    header = table.header
    if header is None:
        raise LogFormatError(f"{path}: empty log: expected a header line {','.join(REQUIRED_COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise LogFormatError(f"{path}: line {1 + _first_data_line(text)}: missing required column(s) {', '.join(missing)}; "
                             f"expected {','.join(REQUIRED_COLUMNS)}, got {','.join(header)}")
    cols = _columns(table, header, path)
    line_numbers = table.line_numbers

    def locate(i: int) -> str:
        return f"line {line_numbers[i]}"

    return from_columns(cols, table.metadata, str(path), locate)


def _parse(text: str, path: Path) -> _Table:
    table = _Table()
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped[1:].strip()
            if table.header is None and body.startswith(_META_PREFIX):
                table.metadata = _metadata(body[len(_META_PREFIX):], path, lineno)
            continue
        fields = [f.strip() for f in stripped.split(",")]
        if table.header is None:
            dup = sorted({f for f in fields if fields.count(f) > 1})
            if dup:
                raise LogFormatError(f"{path}: line {lineno}: duplicate column(s) {', '.join(dup)} in header")
            table.header = fields
            continue
        if len(fields) != len(table.header):
            raise LogFormatError(f"{path}: line {lineno}: expected {len(table.header)} fields as in the header, got {len(fields)}")
        table.rows.append(fields)
        table.line_numbers.append(lineno)
    return table


def _metadata(raw: str, path: Path, lineno: int) -> dict[str, Any]:
    try:
        metadata = json.loads(raw)
    except json.JSONDecodeError as err:
        raise LogFormatError(f"{path}: line {lineno}: metadata comment is not valid JSON: {err.msg}") from err
    if not isinstance(metadata, dict):
        raise LogFormatError(f"{path}: line {lineno}: metadata comment: expected a JSON object, "
                             f"got {type(metadata).__name__}")
    return metadata


def _columns(table: _Table, header: list[str], path: Path) -> dict[str, np.ndarray]:
    wanted = [c for c in (*REQUIRED_COLUMNS, *TRUE_COLUMNS) if c in header]
    cols: dict[str, np.ndarray] = {}
    for name in wanted:
        j = header.index(name)
        values = np.empty(len(table.rows))
        for r, fields in enumerate(table.rows):
            try:
                values[r] = float(fields[j])
            except ValueError:
                raise LogFormatError(f"{path}: line {table.line_numbers[r]}: field {name}: "
                                     f"expected a number, got {fields[j]!r}") from None
        cols[name] = values
    return cols


def _first_data_line(text: str) -> int:
    for i, line in enumerate(text.splitlines()):
        if line.strip() and not line.strip().startswith("#"):
            return i
    return 0
