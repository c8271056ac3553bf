"""Incoming records for :class:`~swarmtopo.pipeline.IncrementalMap` and the server: any form in,
a checked :class:`~swarmtopo.logs.RobotLog` and its sequence numbers out, with the log reader's
messages."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import LogFormatError
from ..logs import REQUIRED_COLUMNS, RobotLog

__all__ = ["Records", "as_columns", "records_log"]

#: What :meth:`IncrementalMap.add` takes: a log, named columns, or a list of records.
Records = RobotLog | Mapping[str, Any] | Sequence[Mapping[str, Any]]


def as_columns(records: Records) -> dict[str, Any]:
    """Named columns (the log columns, optional ``seq``) of any accepted form of `records`."""
    if isinstance(records, RobotLog):
        return dict(records.columns())
    if isinstance(records, Mapping):
        return dict(records)
    if isinstance(records, Sequence) and not isinstance(records, (str, bytes)):
        if not records:
            return {}
        names = [c for c in (*REQUIRED_COLUMNS, "seq") if all(isinstance(r, Mapping) and c in r for r in records)]
        bad = next((i for i, r in enumerate(records) if not isinstance(r, Mapping)), None)
        if bad is not None:
            raise LogFormatError(f"records: record {bad}: expected an object with the log columns, "
                                 f"got {type(records[bad]).__name__}")
        return {c: [r[c] for r in records] for c in names} | {
            c: [r.get(c) for r in records] for c in REQUIRED_COLUMNS if c not in names}
    raise LogFormatError(f"records: expected a RobotLog, columns or a list of records, got {type(records).__name__}")


def _sequence(cols: Mapping[str, Any], k: int, source: str) -> np.ndarray | None:
    """The optional ``seq`` column as (k,) int64 (non-negative integers), else None."""
    if "seq" not in cols or cols["seq"] is None:
        return None
    try:
        s = np.asarray(cols["seq"], dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as err:
        raise LogFormatError(f"{source}: column seq: expected numbers: {err}") from err
    if s.shape[0] != k:
        raise LogFormatError(f"{source}: column seq has {s.shape[0]} values, expected {k}")
    bad = ~np.isfinite(s) | (s != np.round(s)) | (s < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise LogFormatError(f"{source}: record {i}: field seq: expected a non-negative integer, got {s[i]}")
    return s.astype(np.int64)


def _column(values: Any) -> np.ndarray:
    """A column as a flat float64 array, or as objects when it holds something else (the reader says what)."""
    try:
        return np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        return np.asarray(values, dtype=object).reshape(-1)


def records_log(records: Records, *, source: str = "records", locate: Any = None,
                seq_start: int = 0) -> tuple[RobotLog, np.ndarray]:
    """Validate a batch of records with the log reader's rules; returns the log and its sequence numbers.

    Parameters
    ----------
    records : RobotLog, mapping of columns, or sequence of mappings
        The log columns ``robot,t,x,y,var_x,cov_xy,var_y`` and an optional ``seq`` (a per-robot
        sequence number; default: `seq_start` plus the record's index), in any order.
    source, locate : keyword-only
        Named in messages (``locate(i)`` names record ``i`` of the batch, by default ``"record i"``).

    Returns
    -------
    log : RobotLog
        The batch sorted by robot, time and sequence number.
    seq : numpy.ndarray
        (K,) int64 sequence numbers in the log's order.

    Raises
    ------
    LogFormatError
        With the log reader's one-line message (:meth:`~swarmtopo.logs.RobotLog.from_columns`).
    """
    cols = as_columns(records)
    where = locate if locate is not None else (lambda i: f"record {i}")
    try:
        robot = np.asarray(cols.get("robot", []), dtype=np.float64).reshape(-1)
        t = np.asarray(cols.get("t", []), dtype=np.float64).reshape(-1)
        same = robot.shape == t.shape
    except (TypeError, ValueError):
        same = False
    if not same:  # the reader names what is wrong with the columns
        RobotLog.from_columns(cols, source=source, locate=where)
        raise LogFormatError(f"{source}: columns robot and t: expected one value per record")
    k = robot.shape[0]
    seq = _sequence(cols, k, source)
    seq = np.arange(seq_start, seq_start + k, dtype=np.int64) if seq is None else seq
    order = np.lexsort((seq, t, robot))
    picked = {c: (_column(v)[order] if np.size(v) == k else v) for c, v in cols.items() if c != "seq"}
    log = RobotLog.from_columns(picked, source=source, locate=lambda i: where(int(order[i])))
    return log, seq[order]
