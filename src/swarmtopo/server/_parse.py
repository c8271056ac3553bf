"""Upload bodies (CSV or JSON, in the log columns with ``robot`` and ``seq``) -> checked columns.

CSV bodies are read by the log reader itself (:func:`~swarmtopo.logs.parse_csv` on the body's
bytes), so that a malformed line gets the reader's one-line message, naming the line, with the
source ``POST /v1/records`` in place of the file name; the ``seq`` column is read beside it.
JSON bodies are either a list of record objects,
``{"records": [...]}``, or named columns ``{"robot": [...], "t": [...], ...}``. Every message
starts with the source, ``POST /v1/records``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import LogFormatError
from ..logs import REQUIRED_COLUMNS, parse_csv

__all__ = ["SOURCE", "Upload", "parse_body"]

#: How messages name an upload.
SOURCE = "POST /v1/records"

#: ``(columns, locate)``: named columns including ``seq``, and ``locate(i)`` naming record ``i``.
Upload = tuple[dict[str, Any], Callable[[int], str]]


def parse_body(body: bytes, content_type: str) -> Upload:
    """Parse an upload body by its content type (``text/csv`` or ``application/json``).

    Raises
    ------
    LogFormatError
        A body that is not UTF-8, not CSV/JSON, or lacks a column (``seq`` included).
    """
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise LogFormatError(f"{SOURCE}: body: expected UTF-8 text, got undecodable bytes ({err.reason})") from err
    kind = content_type.split(";")[0].strip().lower()
    if kind in ("text/csv", "text/plain", "application/csv"):
        return _csv(text)
    if kind in ("application/json", ""):
        return _json(text)
    raise LogFormatError(f"{SOURCE}: content type: expected text/csv or application/json, got {kind}")


def _csv(text: str) -> Upload:
    """A CSV body through the log reader itself, plus its ``seq`` column."""
    rows = _data_rows(text)
    if rows is None or "seq" not in rows[0][1]:
        header = [] if rows is None else rows[0][1]
        raise LogFormatError(f"{SOURCE}: missing required column(s) seq; expected "
                             f"{','.join(REQUIRED_COLUMNS)},seq, got {','.join(header)}")
    (_, header), data = rows[0], rows[1:]
    log = parse_csv(text.encode("utf-8"), SOURCE)
    j, jr = header.index("seq"), header.index("robot")
    seq = np.empty(len(data))
    robot = np.empty(len(data))
    for r, (lineno, fields) in enumerate(data):
        try:
            seq[r] = float(fields[j])
        except ValueError:
            raise LogFormatError(f"{SOURCE}: line {lineno}: field seq: expected a number, got {fields[j]!r}") from None
        robot[r] = float(fields[jr])
    order = np.lexsort((np.arange(len(data)), robot))  # the reader's order: by robot, then file order
    lines = [data[i][0] for i in order]
    cols: dict[str, Any] = {**log.columns(), "seq": seq[order]}
    return cols, lambda i: f"line {lines[i]}"


def _data_rows(text: str) -> list[tuple[int, list[str]]] | None:
    """``(line number, fields)`` of the header and the data lines (comments and blank lines skipped)."""
    out = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            out.append((lineno, [f.strip() for f in next(csv.reader([stripped], skipinitialspace=True))]))
    return out or None


def _json(text: str) -> Upload:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise LogFormatError(f"{SOURCE}: body is not valid JSON: {err.msg} at line {err.lineno} "
                             f"column {err.colno}") from err
    if isinstance(doc, dict) and "records" in doc:
        doc = doc["records"]
    if isinstance(doc, list):
        bad = next((i for i, r in enumerate(doc) if not isinstance(r, dict)), None)
        if bad is not None:
            raise LogFormatError(f"{SOURCE}: record {bad}: expected an object with the log columns, "
                                 f"got {type(doc[bad]).__name__}")
        for c in (*REQUIRED_COLUMNS, "seq"):
            miss = next((i for i, r in enumerate(doc) if c not in r), None)
            if miss is not None:
                raise LogFormatError(f"{SOURCE}: record {miss}: missing required field {c}")
        cols: dict[str, Any] = {c: [r[c] for r in doc] for c in (*REQUIRED_COLUMNS, "seq")}
    elif isinstance(doc, dict):
        missing = [c for c in (*REQUIRED_COLUMNS, "seq") if c not in doc]
        if missing:
            raise LogFormatError(f"{SOURCE}: missing required column(s) {', '.join(missing)}; "
                                 f"expected {','.join(REQUIRED_COLUMNS)},seq, got {','.join(map(str, doc))}")
        cols = {c: doc[c] for c in (*REQUIRED_COLUMNS, "seq")}
        if any(not isinstance(v, list) for v in cols.values()):
            raise LogFormatError(f"{SOURCE}: columns: expected a list of values per column")
    else:
        raise LogFormatError(f"{SOURCE}: body: expected a list of records or an object of columns, "
                             f"got {type(doc).__name__}")
    for c, v in cols.items():  # JSON null, strings, booleans: the reader says "expected numbers"
        if any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v):
            i = next(i for i, x in enumerate(v) if isinstance(x, bool) or not isinstance(x, (int, float)))
            raise LogFormatError(f"{SOURCE}: record {i}: field {c}: expected a number, got {json.dumps(v[i])}")
    return cols, lambda i: f"record {i}"
