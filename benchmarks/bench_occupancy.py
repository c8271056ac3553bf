"""Benchmark of ``swarmtopo build --occupancy`` on a large map, in process and as a whole process.

A map_server map (PGM + YAML) of ten rectangular obstacles, a wall-attached strip and a sprinkle
of one-pixel specks (``benchmarks/bench_gvd.py``'s ``peer_map``) is written to a temporary folder
at 2000^2 pixels (``--quick``: 1000^2; ``--size N``). Timed, best of three, in this process: the
baseline ``scipy.ndimage.distance_transform_edt(return_indices=True)`` on the map, and
:func:`swarmtopo.pipeline.build_from_occupancy` (cleaning, segmentation, corridors roadmap);
then the whole ``python -m swarmtopo build --occupancy MAP.yaml -o OUT --no-figures`` process
(warm numba cache: a first run fills it and is reported apart). Every figure is printed with its
ratio to the EDT baseline of the same run. Nothing is asserted.

Run ``PYTHONPATH=tests python benchmarks/bench_occupancy.py [--quick]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import best  # beside this script
from bench_gvd import peer_map  # the script's folder, benchmarks/, is on sys.path
from scipy import ndimage

from swarmtopo.domain import load_domain, rasterize
from swarmtopo.pipeline import build_from_occupancy


def write_map(folder: Path, n: int) -> Path:
    """Write the (n, n) benchmark map as ``bench.pgm`` + ``bench.yaml``; returns the YAML path."""
    occ = peer_map(n)
    rng = np.random.default_rng(1)
    occ.flat[rng.choice(occ.size, n // 2, replace=False)] = True  # specks
    pgm = np.where(occ, 0, 254).astype(np.uint8)[::-1]  # image row 0 is the top
    (folder / "bench.pgm").write_bytes(f"P5\n{n} {n}\n255\n".encode() + pgm.tobytes())
    yaml = folder / "bench.yaml"
    yaml.write_text("image: bench.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return yaml


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1000^2 instead of 2000^2")
    ap.add_argument("--size", type=int, default=None, help="map side in pixels")
    args = ap.parse_args(argv)
    n = args.size or (1000 if args.quick else 2000)
    with tempfile.TemporaryDirectory() as tmp:
        yaml = write_map(Path(tmp), n)
        occ = rasterize(load_domain(yaml))
        free = np.pad(~occ.occupied, 1)
        base = best(lambda: ndimage.distance_transform_edt(free, return_indices=True))
        build_from_occupancy(occ)  # compile / load the numba cache
        inproc = best(lambda: build_from_occupancy(occ))
        res = build_from_occupancy(occ)
        cmd = [sys.executable, "-m", "swarmtopo", "build", "--occupancy", str(yaml), "-o", str(Path(tmp) / "out"),
               "--no-figures"]
        first = best(lambda: subprocess.run(cmd, check=True, capture_output=True), repeat=1)
        whole = best(lambda: subprocess.run(cmd, check=True, capture_output=True))
    clean = res.extra["occupancy_cleaning"]
    print(f"map {n}^2 ({occ.occupied.size:.2e} cells): {res.segmentation.n_obstacles} obstacles, "
          f"{clean['specks_removed']} specks removed, roadmap {int(res.agvd.mask.sum())} cells")
    print(f"{'scipy EDT + indices (baseline)':>36} {base:7.3f} s   1.00x")
    for name, t in (("build_from_occupancy, in process", inproc), ("whole process, first run", first),
                    ("whole process, warm cache", whole)):
        print(f"{name:>36} {t:7.3f} s {t / base:6.2f}x")
    print("stages (s): " + ", ".join(f"{k} {v:.3f}" for k, v in res.timings.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
