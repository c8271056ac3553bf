"""NPZ robot logs: one array per column plus ``metadata``, a JSON string."""

from __future__ import annotations

from pathlib import Path
from typing import IO, Any

import numpy as np

from .._gate import MAX_LOG_BYTES, MAX_RECORDS, load_json
from .._gate import read_npz as gate_npz
from .._io import atomic_write
from ..errors import LogFormatError
from ._model import REQUIRED_COLUMNS, TRUE_COLUMNS, RobotLog, from_columns

__all__ = ["read_npz", "write_npz"]

#: Allowed dtype kinds of the members: real numbers or bools for the columns, a string for the metadata.
_KINDS = {"metadata": "U", "*": "fiub"}


def read_npz(path: Path) -> RobotLog:
    """Read and validate an NPZ log (messages name the file, robot and record).

    Every member is checked from its ``.npy`` header before it is read (see
    :func:`swarmtopo._gate.read_npz`): real numbers only, at most
    :data:`~swarmtopo._gate.MAX_RECORDS` values per column, no duplicate member.
    """
    members = gate_npz(path, what="log", kinds=_KINDS, max_elements=MAX_RECORDS, limit=MAX_LOG_BYTES,
                       error=LogFormatError)
    if not members:
        raise LogFormatError(f"{path}: not a readable NPZ log: expected an NPZ archive of columns, got no member")
    cols = {name: members[name] for name in (*REQUIRED_COLUMNS, *TRUE_COLUMNS) if name in members}
    meta = members.get("metadata")
    if meta is not None and meta.shape != ():
        raise LogFormatError(f"{path}: field metadata: expected a JSON string, got an array of shape {meta.shape}")
    meta_raw = "{}" if meta is None else str(meta)
    metadata = load_json(meta_raw, path=f"{path}: field metadata", error=LogFormatError)
    if not isinstance(metadata, dict):
        raise LogFormatError(f"{path}: field metadata: expected a JSON object, got {type(metadata).__name__}")
    return from_columns(cols, metadata, str(path), None)


def write_npz(log: RobotLog, path: Path, meta: str) -> Path:
    """Write `log` atomically as a compressed NPZ, with `meta` (a JSON string) as ``metadata``."""
    arrays: dict[str, Any] = {"metadata": np.array(meta), **log.columns()}

    def write(fh: IO[Any]) -> None:
        np.savez_compressed(fh, **arrays)

    return atomic_write(path, write, binary=True)
