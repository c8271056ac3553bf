"""Benchmark of the AGVD stage (wave propagation, paper Sec. IV-A3 and IV-B4).

Times the compiled (numba) vector-propagation wave of :func:`swarmtopo.gvd.wave_propagation`
against ``python_wave`` of ``tests/_reference/wave.py``, the same algorithm in plain Python with
``heapq``, on the ``large`` preset (20 m x 20 m, seven obstacles) rasterised to 200^2, 1000^2 and
2000^2 cells. Both waves return identical labels and distances (checked). Also reported: the whole
stage (wave, marking, hole filling, thinning, connection and checks) for both methods.

Run ``PYTHONPATH=tests python benchmarks/bench_gvd.py`` (``--quick`` for 200^2 only,
``--no-python`` to skip the baseline). The functions are reusable from ``benchmarks/bench_pipeline.py``.

``--peers`` (issue 10's targets) times the whole stage, both roadmaps, against peers timed in the
same run on maps of ten rectangular obstacles and a wall-attached strip, 1000^2 and 2000^2 cells
(``--large`` adds 4000^2, ``--quick`` gives 500^2 and 1000^2): scipy's
``distance_transform_edt(return_indices=True)`` (the baseline of every ratio), and skimage's
``medial_axis`` and ``skeletonize`` and the ``edt`` package when they are installed (they are not
dependencies of swarmtopo). Best of three runs each.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from _timing import time_call_cpu  # beside this script

from _reference.wave import python_wave  # tests/_reference: run with PYTHONPATH=tests
from swarmtopo import gvd
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.grid import Grid
from swarmtopo.gvd import _sites, _wave
from swarmtopo.segmentation import segment_occupancy


def _segment(occupied: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Obstacle labels and boundaries of an exact occupancy grid (stage 2 on p_free in {0, 1})."""
    seg = segment_occupancy(occupied)
    return seg.labels, seg.boundary


def prepare(n: int, domain: str = "large") -> tuple[np.ndarray, np.ndarray, Grid]:
    """Segmented exact occupancy of preset `domain` on an (about) n x n grid."""
    dom = load_domain(domain)
    raster = rasterize(dom, max(dom.width, dom.height) / n)
    labels, boundary = _segment(raster.occupied)
    return labels, boundary, raster.grid


def bench_size(n: int, *, python: bool = True, repeat: int = 1, domain: str = "large") -> dict[str, Any]:
    """Time the waves and the whole stage on one map; returns a dict of seconds and checks.

    ``ratio`` is the plain-Python wave wall time over the numba wave wall time (measured in the
    same run), ``ratio_cpu`` the same with process CPU times.
    """
    labels, boundary, grid = prepare(n, domain)
    n_o = int(labels.max(initial=0))
    site = _sites.site_labels(labels, n_o)
    kind = _sites.node_kinds(labels, boundary)
    _wave.wave_euclid(kind, site, None)  # compile / load the cache outside the timing
    wave_propagation = gvd.wave_propagation
    row: dict[str, Any] = {"n": n, "cells": int(labels.size), "n_obstacles": n_o}
    t, c, (lab, d2, _) = time_call_cpu(lambda: _wave.wave_euclid(kind, site, None), repeat=repeat)
    row.update(wave_numba_s=t, wave_numba_cpu_s=c, ns_per_cell=1e9 * t / labels.size)
    t, c, agvd = time_call_cpu(lambda: wave_propagation(labels, boundary, grid), repeat=repeat)
    row.update(stage_s=t, stage_cpu_s=c, agvd_cells=int(agvd.mask.sum()), betti=gvd.betti_numbers(agvd.mask))
    t, c, _lit = time_call_cpu(lambda: wave_propagation(labels, boundary, grid, method="literal"), repeat=repeat)
    row.update(literal_s=t)
    if python:
        t, c, (lab_py, d2_py) = time_call_cpu(lambda: python_wave(kind, site), repeat=1)
        row.update(wave_python_s=t, wave_python_cpu_s=c, ratio=t / row["wave_numba_s"],
                   ratio_cpu=c / row["wave_numba_cpu_s"],
                   same=bool(np.array_equal(lab, lab_py) and np.array_equal(d2, d2_py)))
    return row


HEADER = (f"{'cells':>10} {'numba wave s':>12} {'ns/cell':>8} {'python s':>9} {'ratio':>6} {'cpu ratio':>9} "
          f"{'stage s':>8} {'literal s':>9} {'AGVD cells':>10} {'(b0, b1)':>9} same")


def format_row(row: dict[str, Any]) -> str:
    """One table line for a :func:`bench_size` result ('-' where the baseline was skipped)."""

    def col(key: str, width: int, fmt: str) -> str:
        return f"{row[key]:{width}{fmt}}" if key in row else f"{'-':>{width}}"

    return " ".join([
        f"{str(row['n']) + '^2':>10}",
        col("wave_numba_s", 12, ".3f"),
        col("ns_per_cell", 8, ".0f"),
        col("wave_python_s", 9, ".2f"),
        col("ratio", 6, ".1f"),
        col("ratio_cpu", 9, ".1f"),
        col("stage_s", 8, ".3f"),
        col("literal_s", 9, ".3f"),
        col("agvd_cells", 10, "d"),
        f"{str(row['betti']):>9}",
        str(row.get("same", "-")),
    ])


def peer_map(n: int, seed: int = 0) -> np.ndarray:
    """(n, n) bool occupancy: ten random rectangles and a strip along the west wall."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), dtype=bool)
    for _ in range(10):
        cy, cx = rng.integers(n // 10, n - n // 10, 2)
        r = int(rng.integers(n // 40, n // 15))
        occ[cy - r:cy + r, cx - r:cx + r // 2] = True
    occ[:, : max(1, n // 50)] = True
    return occ


def _peers(free: np.ndarray) -> dict[str, Callable[[], Any]]:
    """The peer calls that are installed, by name."""
    from scipy import ndimage

    out: dict[str, Callable[[], Any]] = {
        "scipy_edt_indices": lambda: ndimage.distance_transform_edt(free, return_indices=True)}
    try:
        from skimage.morphology import medial_axis, skeletonize  # optional peer, not a dependency
    except ImportError:
        pass
    else:
        out["skimage_medial_axis"] = lambda: medial_axis(free)
        out["skimage_skeletonize"] = lambda: skeletonize(free)
    try:
        import edt  # optional peer, not a dependency
    except ImportError:
        pass
    else:
        out["edt"] = lambda: edt.edt(free)
    return out


def bench_peers(n: int, *, repeat: int = 3) -> dict[str, Any]:
    """Seconds of both roadmaps' whole stage and of the installed peers on :func:`peer_map`."""
    occ = peer_map(n)
    labels, boundary = _segment(occ)
    grid = Grid(0.05, (0.0, 0.0), occ.shape)
    free = np.pad(~occ, 1, constant_values=False)
    small = _segment(peer_map(64))
    for roadmap in ("corridors", "gvd"):  # compile / load the caches outside the timing
        gvd.wave_propagation(*small, Grid(0.05, (0.0, 0.0), (64, 64)), roadmap=roadmap)
    row: dict[str, Any] = {"n": n}
    for name, fn in _peers(free).items():
        row[name] = time_call_cpu(fn, repeat=repeat)[0]
    for roadmap in ("corridors", "gvd"):
        t, _, agvd = time_call_cpu(lambda r=roadmap: gvd.wave_propagation(labels, boundary, grid, roadmap=r),
                                   repeat=repeat)
        row[roadmap] = t
        row[roadmap + "_betti"] = gvd.betti_numbers(agvd.mask)
    return row


def print_peers(sizes: list[int]) -> None:
    """The peer table: seconds and ratios to scipy's EDT with indices, measured in the same run."""
    print(f"{'cells':>10} {'EDT+idx s':>9} {'corridors s':>11} {'/EDT':>5} {'gvd s':>7} {'/EDT':>5}  others (s, /EDT)")
    for n in sizes:
        row = bench_peers(n)
        base = row["scipy_edt_indices"]
        others = [f"{k} {row[k]:.3f} ({row[k] / base:.2f}x)" for k in
                  ("skimage_medial_axis", "skimage_skeletonize", "edt") if k in row] or ["(skimage, edt not installed)"]
        print(f"{str(n) + '^2':>10} {base:9.3f} {row['corridors']:11.3f} {row['corridors'] / base:5.2f} "
              f"{row['gvd']:7.3f} {row['gvd'] / base:5.2f}  {'; '.join(others)}", flush=True)
    print("corridors = wave_propagation(roadmap='corridors'), gvd = the paper's GVD (roadmap='gvd'); "
          "EDT+idx = scipy distance_transform_edt(return_indices=True) on the same padded map; best of 3")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200^2 only (with --peers: 500^2 and 1000^2)")
    ap.add_argument("--no-python", action="store_true", help="skip the plain-Python baseline")
    ap.add_argument("--peers", action="store_true", help="the stage against scipy's EDT and other peers")
    ap.add_argument("--large", action="store_true", help="with --peers: add 4000^2")
    args = ap.parse_args(argv)
    if args.peers:
        print_peers([500, 1000] if args.quick else [1000, 2000] + ([4000] if args.large else []))
        return 0
    sizes = [(200, True), (1000, True), (2000, False)]  # (side, run the Python baseline)
    if args.quick:
        sizes = sizes[:1]
    print(HEADER, flush=True)
    for n, python in sizes:
        row = bench_size(n, python=python and not args.no_python, repeat=5 if n <= 200 else 3)
        print(format_row(row), flush=True)
    print("ratio = plain-Python heapq wave / numba wave (wall time, same run); cpu ratio uses process "
          "CPU time; stage = whole wave_propagation (euclidean); literal = method='literal'")
    return 0


if __name__ == "__main__":
    sys.exit(main())
