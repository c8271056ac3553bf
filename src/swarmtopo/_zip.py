"""``.npz`` archives deflated on every core: :func:`write_npz`.

``numpy.savez_compressed`` (and :mod:`zipfile`) deflate one member after another on one core.
Here each member's bytes (its ``.npy`` header and data) are cut into pieces of :data:`PIECE`
bytes and every piece is deflated on its own, in a thread pool (zlib releases the GIL), as
``pigz`` does: each piece but the last ends with a sync flush (an empty stored block that ends
byte-aligned), so the pieces' raw deflate streams, concatenated, are one valid stream. The
archive is then written as a plain ZIP file (APPNOTE 6.3: local headers with the CRC-32 and
sizes, the central directory, the end record), which ``numpy.load`` and :mod:`zipfile` read.

The output is deterministic: the pieces do not depend on the number of threads, and every
member carries the same fixed date (1980-01-01 00:00, the earliest a ZIP date can hold), so the
same arrays give the same bytes. An archive that would need ZIP64 (a member or the archive of
4 GiB or more, or more than 65,535 members) is written by :mod:`zipfile` instead.
"""

from __future__ import annotations

import io
import os
import struct
import zipfile
import zlib
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import IO, Any

import numpy as np

__all__ = ["PIECE", "write_npz"]

#: Bytes of member data deflated as one piece.
PIECE = 1 << 22
#: Sizes and offsets at or above this need ZIP64 (the fallback to :mod:`zipfile`).
ZIP32_LIMIT = 0xFFFFFFFF
_MAX_MEMBERS = 0xFFFF
_DOS_DATE = (0 << 9) | (1 << 5) | 1  # 1980-01-01
_DOS_TIME = 0
_VERSION = 20  # 2.0: deflate
_MADE_BY = (3 << 8) | _VERSION  # Unix, so that the external attributes are permission bits


def _member_bytes(arr: np.ndarray) -> tuple[bytes, memoryview]:
    """The ``.npy`` header of `arr` (C order) and a byte view of its data."""
    a = np.asarray(arr, order="C")  # (ascontiguousarray would make a 0-d array 1-d)
    if a.dtype.hasobject:
        raise ValueError(f"write_npz: expected arrays of plain numbers, got dtype {a.dtype}")
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(head, np.lib.format.header_data_from_array_1_0(a))
    return head.getvalue(), a.reshape(-1).view(np.uint8).data


def _deflate(data: memoryview | bytes, level: int, last: bool) -> bytes:
    c = zlib.compressobj(level, zlib.DEFLATED, -15)
    return c.compress(data) + c.flush(zlib.Z_FINISH if last else zlib.Z_SYNC_FLUSH)


def _crc(head: bytes, data: memoryview) -> int:
    return zlib.crc32(data, zlib.crc32(head))


def _fallback(fh: IO[bytes], members: list[tuple[str, np.ndarray]], level: int) -> None:
    with zipfile.ZipFile(fh, mode="w", compression=zipfile.ZIP_DEFLATED, compresslevel=level) as zf:
        for name, arr in members:
            with zf.open(name, mode="w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asanyarray(arr), allow_pickle=False)


def write_npz(fh: IO[bytes], arrays: Mapping[str, Any], *, level: int, threads: int | None = None) -> None:
    """Write `arrays` into the binary file `fh` as an ``.npz`` archive deflated at zlib `level`.

    Parameters
    ----------
    fh : binary file
        Open for writing, positioned at 0.
    arrays : mapping of str to array_like
        Member ``NAME.npy`` for each ``NAME``; plain numeric or bool dtypes.
    level : int
        zlib level, 0-9.
    threads : int, optional
        Threads that deflate the pieces (default: the machine's cores). The bytes written do
        not depend on it.

    Raises
    ------
    ValueError
        For an array of an object dtype.
    """
    members = [(f"{name}.npy", np.asanyarray(a)) for name, a in arrays.items()]
    parts = [(name.encode("utf-8"), *_member_bytes(a)) for name, a in members]
    sizes = [len(head) + data.nbytes for _, head, data in parts]
    if len(parts) > _MAX_MEMBERS or sum(sizes) + 1024 * len(parts) >= ZIP32_LIMIT:
        _fallback(fh, members, level)
        return
    jobs: list[list[tuple[memoryview | bytes, bool]]] = []
    for _, head, data in parts:
        pieces: list[tuple[memoryview | bytes, bool]] = []
        first = min(PIECE, data.nbytes)
        pieces.append((head + data[:first].tobytes(), first == data.nbytes))
        for a in range(first, data.nbytes, PIECE):
            pieces.append((data[a:a + PIECE], a + PIECE >= data.nbytes))
        jobs.append(pieces)
    workers = max(1, min(threads or os.cpu_count() or 1, sum(len(j) for j in jobs)))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        crcs = [pool.submit(_crc, head, data) for _, head, data in parts]
        deflated = [[pool.submit(_deflate, piece, level, last) for piece, last in pieces] for pieces in jobs]
        central = []
        offset = 0
        for (name, _, _), size, crc, futures in zip(parts, sizes, crcs, deflated):
            body = [f.result() for f in futures]
            csize = sum(len(b) for b in body)
            if offset >= ZIP32_LIMIT or csize >= ZIP32_LIMIT:
                break
            fields = (_VERSION, 0, zipfile.ZIP_DEFLATED, _DOS_TIME, _DOS_DATE, crc.result(), csize, size)
            fh.write(struct.pack("<4s5HL2L2H", b"PK\x03\x04", *fields, len(name), 0) + name)
            for b in body:
                fh.write(b)
            central.append(struct.pack("<4s6HL2L5H2L", b"PK\x01\x02", _MADE_BY, *fields, len(name), 0, 0, 0, 0,
                                       0o600 << 16, offset) + name)
            offset += 30 + len(name) + csize
        else:
            directory = b"".join(central)
            if offset + len(directory) < ZIP32_LIMIT:
                fh.write(directory)
                fh.write(struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, len(central), len(central), len(directory),
                                     offset, 0))
                return
    fh.seek(0)
    fh.truncate()
    _fallback(fh, members, level)
