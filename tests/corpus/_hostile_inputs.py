"""Hostile inputs made at test time (kept small on disk): files, folders and the CLI run in-process."""

from __future__ import annotations

import io
import json
import os
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from swarmtopo.cli import main
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.pipeline import BuildParams, build_from_occupancy, write_outputs

HEADER = "robot,t,x,y,var_x,cov_xy,var_y"


def run_cli(argv, capsys):
    """``swarmtopo ARGV`` in-process: (status, stdout, stderr)."""
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def assert_refused(argv, capsys, *fragments):
    """Exit status 2, one stderr line (no traceback) naming each fragment; returns the line."""
    status, _, err = run_cli(argv, capsys)
    lines = err.strip().splitlines()
    assert status == 2, (status, err[-2000:])
    assert len(lines) == 1 and "Traceback" not in err, err[-2000:]
    assert len(lines[0]) < 2000, lines[0][:300]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def good_log(path: Path, *, n: int = 30, offset: float = 0.0) -> Path:
    """A small valid CSV log inside a 2 m square (robots 0-2), shifted by `offset` metres."""
    rng = np.random.default_rng(1)
    rows = [HEADER]
    for r in range(3):
        for k in range(n):
            x, y = 0.2 + 1.6 * rng.random(2) + offset
            rows.append(f"{r},{k},{x:.6f},{y:.6f},0.0004,0,0.0004")
    path.write_text("\n".join(rows) + "\n")
    return path


def output_folder(path: Path) -> Path:
    """A small real output folder (square-1 from its exact occupancy grid, 0.1 m)."""
    domain = load_domain("square-1")
    result = build_from_occupancy(rasterize(domain, 0.1), BuildParams(resolution=0.1), domain=domain)
    return write_outputs(result, path, figures=False)


def edit_summary(folder: Path, change) -> Path:
    path = folder / "summary.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))
    return folder


def npy_bytes(header: dict, payload: bytes = b"") -> bytes:
    """An .npy file with this header dict (shape, descr, fortran_order) and payload."""
    text = repr(header).encode("latin1")
    pad = 64 - (10 + len(text) + 1) % 64
    text += b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text + payload


def npz_file(path: Path, members: list[tuple[str, bytes]]) -> Path:
    """A zip archive of these (name, bytes) members, duplicates allowed."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members:
            zf.writestr(name, data)
    path.write_bytes(buf.getvalue())
    return path


def log_npz(path: Path, **columns) -> Path:
    """An NPZ log with the required columns (overridden by `columns`)."""
    base = {"robot": np.zeros(3, np.int64), "t": np.arange(3.0), "x": np.full(3, 1.0), "y": np.full(3, 1.0),
            "var_x": np.full(3, 1e-4), "cov_xy": np.zeros(3), "var_y": np.full(3, 1e-4)}
    base.update(columns)
    np.savez(path, **base)
    return path


def png_header(path: Path, width: int, height: int) -> Path:
    """A PNG that declares `width` x `height` pixels (signature, IHDR, IEND; no pixel data)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
    return path


def map_yaml(folder: Path, image: str, **fields) -> Path:
    """A map_server YAML beside `image`."""
    data = {"image": image, "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    data.update(fields)
    path = folder / "map.yaml"
    path.write_text("\n".join(f"{k}: {json.dumps(v) if not isinstance(v, str) or k != 'image' else v}"
                              for k, v in data.items()) + "\n")
    return path


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path
