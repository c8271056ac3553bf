"""The probability map on Dask against the local build, and the memory of each worker.

Not a test: it prints figures. Synthetic records (uniform means, isotropic sigma of
``--sigma-cells`` cells, ``--robots`` robots) over an empty square of ``--cells`` x ``--cells``
cells. Timed in the same process after a warm-up (compiled kernels loaded in every worker):

- local: :func:`~swarmtopo.probability.robot_score_tiles` (numba, all cores);
- Dask: :func:`~swarmtopo.pipeline._dask.dask_score_tiles` on a ``LocalCluster`` of
  ``--workers`` single-threaded worker processes (``--scheduler tcp://...`` for a real cluster),
  partitions of ``--size`` records, each worker adding its partitions into its own running tile
  (:func:`~swarmtopo.pipeline._dask.chains`), the client adding the workers' tiles.

Printed: both times and their ratio, the largest difference of the tiles (relative), and each
worker's resident memory after the run next to the tile size. ``--score paper`` sums every
partition into one tile (what a cluster build of the paper's score gathers); the evidence score
gathers one tile per robot group.

Goal (issue 13): 1e7 records at 2000^2 cells, LocalCluster of 2 workers within 1.3x of the local
build, memory per worker bounded by the tile size:

    .venv/bin/python benchmarks/bench_dask.py --records 10000000 --cells 2000 --score paper

The default is a short run (2e5 records at 500^2 cells, partitions of 5e4 records).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmtopo.domain import Domain, domain_grid
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams
from swarmtopo.pipeline._dask import dask_score_tiles, open_client
from swarmtopo.probability import robot_score_tiles


def _rss() -> int:
    import psutil  # type: ignore[import-untyped]  # only in the workers, for their memory

    return int(psutil.Process().memory_info().rss)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=float, default=2e5)
    ap.add_argument("--cells", type=int, default=500)
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--sigma-cells", type=float, default=2.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--size", type=int, default=50_000, help="records per partition")
    ap.add_argument("--score", choices=("evidence", "paper"), default="paper")
    ap.add_argument("--scheduler", default="auto")
    args = ap.parse_args()
    K, n = int(args.records), args.cells
    domain = Domain("bench", 1.0, 1.0)
    h = 1.0 / n
    grid = domain_grid(domain, h)
    rng = np.random.default_rng(0)
    sig = args.sigma_cells * h
    mean = rng.uniform(0.0, 1.0, (K, 2))
    cov = np.tile(np.eye(2) * sig * sig, (K, 1, 1))
    robot = np.sort(rng.integers(0, args.robots, K))
    log = RobotLog(robot, np.arange(K, dtype=float), mean, cov)
    params = BuildParams(resolution=h, score=args.score)
    robot_score_tiles(mean[:10], cov[:10], robot[:10], grid)  # warm-up
    t0 = time.perf_counter()
    ref = robot_score_tiles(mean, cov, robot, grid)
    local = time.perf_counter() - t0
    ref_tiles = ref.tiles.sum(0, keepdims=True) if args.score == "paper" else ref.tiles
    client = open_client(args.scheduler, n_workers=args.workers)
    try:
        dask_score_tiles(RobotLog(robot[:20], np.arange(20.0), mean[:20], cov[:20]), grid, params, client)  # warm-up
        before = client.run(_rss)
        t0 = time.perf_counter()
        got = dask_score_tiles(log, grid, params, client, size=args.size)
        remote = time.perf_counter() - t0
        rss = client.run(_rss)
    finally:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()
    rel = float(np.max(np.abs(got.tiles - ref_tiles)) / max(float(np.max(np.abs(ref_tiles))), 1e-300))
    tile_mb = 8 * grid.ny * grid.nx / 1e6
    print(f"{K:.3g} records x {grid.ny}x{grid.nx} cells = {K * grid.ny * grid.nx:.3g} records x cells; "
          f"score {args.score}; partitions of <= {args.size} records")
    print(f"local (numba, all cores): {local:.2f} s; Dask ({args.workers} workers): {remote:.2f} s; "
          f"ratio {remote / local:.2f}x (goal: <= 1.3x on 2 workers)")
    print(f"largest tile difference: {rel:.2g} relative (goal: <= 1e-12)")
    print(f"tile: {tile_mb:.1f} MB; worker memory before -> after the run: "
          + ", ".join(f"{before[w] / 1e6:.0f} -> {v / 1e6:.0f} MB" for w, v in rss.items()))


if __name__ == "__main__":
    main()
