"""CSV robot logs: header ``robot,t,x,y,var_x,cov_xy,var_y[,true_x,true_y]``, ``# swarmtopo {json}`` metadata.

The reader takes the file through the input gate (a regular file of at most
:data:`~swarmtopo._gate.MAX_LOG_BYTES`), finds the metadata comment and the header (quoted
column names allowed), then parses the data block in one of two ways:

- the **fast path** (plain ASCII, one record per line, no quotes or comments after the header:
  what :func:`write_csv` writes): a compiled tokenizer checks every line's field count and
  parses the wanted columns with a correctly rounded decimal parser
  (:func:`~swarmtopo.logs._csvfast.parse_block`: the values ``float()`` gives);
- the **exact path** for anything else (quoted fields, comment or blank lines between records,
  other line breaks) and for every error: the lines one by one through the :mod:`csv` module,
  so that messages name the line.

Both give the same values bit for bit.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._gate import MAX_LOG_BYTES, MAX_RECORDS, load_json, read_bytes
from .._io import atomic_write
from ..errors import LogFormatError
from ._csvfast import parse_block
from ._model import REQUIRED_COLUMNS, TRUE_COLUMNS, RobotLog, from_columns

__all__ = ["parse_csv", "read_csv", "write_csv"]

_META_PREFIX = "swarmtopo "
_INTEGER = re.compile(r"[+-]?[0-9]+")


@dataclass
class _Table:
    """The parsed lines of a CSV log: metadata comment, header, data rows and their line numbers."""

    metadata: dict[str, Any] = field(default_factory=dict)
    header: list[str] | None = None
    header_line: int = 0
    rows: list[list[str]] = field(default_factory=list)
    line_numbers: list[int] = field(default_factory=list)


def read_csv(path: Path) -> RobotLog:
    """Read and validate a CSV log (messages name the file and line)."""
    return parse_csv(read_bytes(path, limit=MAX_LOG_BYTES, what="robot log", error=LogFormatError), path)


def parse_csv(data: bytes, path: str | Path) -> RobotLog:
    """Parse and validate the bytes of a CSV log; `path` names their source in messages (a file,
    or ``POST /v1/records`` for an upload) and becomes the log's ``source``."""
    if data.startswith(b"\xef\xbb\xbf"):  # a leading BOM (Excel) is not part of the header
        data = data[3:]
    head = _head(data, path)
    if head is None:  # a carriage return before the data: universal newlines for the whole file
        data = _newlines(data)
        head = _head(data, path)
        assert head is not None
    table, pos = head
    header = table.header
    if header is None:
        raise LogFormatError(f"{path}: empty log: expected a header line {','.join(REQUIRED_COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise LogFormatError(f"{path}: line {table.header_line}: missing required column(s) {', '.join(missing)}; "
                             f"expected {','.join(REQUIRED_COLUMNS)}, got {_shorten(','.join(header))}")
    wanted = [c for c in (*REQUIRED_COLUMNS, *TRUE_COLUMNS) if c in header]
    parsed = parse_block(data, len(header), [header.index(c) for c in wanted], offset=pos, max_rows=MAX_RECORDS)
    if parsed is None and b"\r" in data:  # the fast path takes no carriage return; the head has none
        data = _newlines(data)
    body = _Body(data, pos)
    if parsed is not None and len(parsed[1]):
        cols = {c: parsed[0][j] for j, c in enumerate(wanted)}
        lines = table.header_line + 1 + parsed[1]
    else:
        _rows(body, table, path)
        cols, lines = _columns(table, header, wanted, path), np.asarray(table.line_numbers)

    robot = cols["robot"]
    if (np.isfinite(robot) & (np.abs(robot) >= 2.0**53)).any():  # beyond 2**53 a float is not the id written
        cols["robot"] = _exact_ids(body, table, path)
        lines = np.asarray(table.line_numbers)

    def locate(i: int) -> str:
        return f"line {lines[i]}"

    return from_columns(cols, table.metadata, str(path), locate)


def _newlines(data: bytes) -> bytes:
    """Universal newlines, as text mode reads them: ``\\r\\n`` and ``\\r`` become ``\\n``."""
    return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")


def _shorten(text: str, limit: int = 200) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _decode(raw: bytes, path: str | Path, lineno: int) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise LogFormatError(f"{path}: line {lineno}: expected UTF-8 text") from None


def _split(line: str) -> list[str]:
    """The fields of one line (the csv module: quoted fields allowed), each stripped."""
    return [f.strip() for f in next(csv.reader([line], skipinitialspace=True))]


def _head(data: bytes, path: str | Path) -> tuple[_Table, int] | None:
    """The metadata comment and the header; where the line after the header starts.

    None when a line up to the header holds a carriage return (read it again with universal
    newlines: the file is not scanned for one before, the fast path refuses one after).
    """
    table = _Table()
    pos, lineno = 0, 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        if data.find(b"\r", pos, end) >= 0:
            return None
        lineno += 1
        stripped = _decode(data[pos:end], path, lineno).strip()
        pos = end + 1
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped[1:].strip()
            if body.startswith(_META_PREFIX):
                table.metadata = _metadata(body[len(_META_PREFIX):], path, lineno)
            continue
        try:
            fields = _split(stripped)
        except csv.Error as err:
            raise LogFormatError(f"{path}: line {lineno}: malformed CSV header: {err}") from None
        seen: set[str] = set()
        dup = sorted({f for f in fields if f in seen or seen.add(f)})  # type: ignore[func-returns-value]
        if dup:
            raise LogFormatError(f"{path}: line {lineno}: duplicate column(s) {_shorten(', '.join(dup))} in header")
        table.header, table.header_line = fields, lineno
        break
    return table, min(pos, len(data))


def _metadata(raw: str, path: str | Path, lineno: int) -> dict[str, Any]:
    metadata = load_json(raw, path=f"{path}: line {lineno}: metadata comment", error=LogFormatError)
    if not isinstance(metadata, dict):
        raise LogFormatError(f"{path}: line {lineno}: metadata comment: expected a JSON object, "
                             f"got {type(metadata).__name__}")
    return metadata


class _Body:
    """The data block after the header, copied out of the file's bytes only when the exact path needs it."""

    def __init__(self, data: bytes, pos: int) -> None:
        self.data, self.pos = data, pos

    def bytes(self) -> bytes:
        return self.data[self.pos:]


def _rows(body: _Body, table: _Table, path: str | Path) -> None:
    """The data rows of the exact path (comment and blank lines skipped; every line's field count checked)."""
    assert table.header is not None
    n = len(table.header)
    text = _decode(body.bytes(), path, table.header_line + 1)
    for lineno, line in enumerate(text.splitlines(), start=table.header_line + 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        try:
            fields = _split(stripped)
        except csv.Error as err:
            raise LogFormatError(f"{path}: line {lineno}: malformed CSV: {err}") from None
        if len(fields) != n:
            raise LogFormatError(f"{path}: line {lineno}: expected {n} fields as in the header, got {len(fields)}")
        table.rows.append(fields)
        table.line_numbers.append(lineno)
        if len(table.rows) > MAX_RECORDS:
            raise LogFormatError(f"{path}: line {lineno}: expected at most {MAX_RECORDS} records, got more")


def _columns(table: _Table, header: list[str], wanted: list[str], path: str | Path) -> dict[str, np.ndarray]:
    cols: dict[str, np.ndarray] = {}
    for name in wanted:
        j = header.index(name)
        values = np.empty(len(table.rows))
        for r, fields in enumerate(table.rows):
            try:
                values[r] = float(fields[j])
            except ValueError:
                raise LogFormatError(f"{path}: line {table.line_numbers[r]}: field {name}: "
                                     f"expected a number, got {_shorten(repr(fields[j]), 60)}") from None
        cols[name] = values
    return cols


def _exact_ids(body: _Body, table: _Table, path: str | Path) -> np.ndarray:
    """The robot column read exactly from the text (for ids at or beyond 2**53, which a float cannot hold)."""
    assert table.header is not None
    if not table.rows:
        _rows(body, table, path)
    j = table.header.index("robot")
    ids = np.empty(len(table.rows), dtype=np.int64)
    for r, fields in enumerate(table.rows):
        text = fields[j]
        where = f"{path}: line {table.line_numbers[r]}: field robot"
        if _INTEGER.fullmatch(text) is None:
            raise LogFormatError(f"{where}: expected an integer id written in digits (ids from 2**53 on are not "
                                 f"exact as floats), got {_shorten(repr(text), 60)}")
        value = int(text)
        if not -(2**63) <= value < 2**63:
            raise LogFormatError(f"{where}: expected an integer id that fits in 64 bits, got {_shorten(text, 60)}")
        ids[r] = value
    return ids


def write_csv(log: RobotLog, path: Path, meta: str) -> Path:
    """Write `log` atomically as CSV, with `meta` (a JSON string) in the first comment line."""
    cols = log.columns()

    def write(fh: IO[Any]) -> None:
        fh.write(f"# {_META_PREFIX}{meta}\n")
        fh.write(",".join(cols) + "\n")
        buf = io.StringIO()
        table = np.column_stack([c.astype(np.float64) for c in cols.values()])
        fmt = ["%d"] + ["%.17g"] * (table.shape[1] - 1)
        np.savetxt(buf, table, fmt=fmt, delimiter=",")
        fh.write(buf.getvalue())

    return atomic_write(path, write)
