"""Incremental map: the cost of adding 1 % more records against a full build's probability stage.

Not a test: it prints figures. One simulated log of ``square-3`` (``--robots`` robots for
``--duration`` s) over the 2 m domain at ``--resolution`` (default 0.01 m: 200 x 200 cells).
The first 99 % of the records (in time order, as a server receives them) go into an
:class:`~swarmtopo.pipeline.IncrementalMap`; then the last 1 % is added, timed, and compared
with the full build's probability stage (the score tiles of every record), timed in the same
process. The snapshot after the addition is timed too (persistent homology, bootstrap,
segmentation and AGVD rerun) and checked bitwise against the batch build.

Goal (issue 13): adding 1 % more records costs at most 5 % of a full build's probability stage.

    .venv/bin/python benchmarks/bench_incremental.py [--robots 50] [--duration 160] [--resolution 0.01]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmtopo.domain import domain_grid, load_domain
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, IncrementalMap, build_map
from swarmtopo.probability import robot_score_tiles
from swarmtopo.swarm import SimulationParams, simulate


def _part(log: RobotLog, idx: np.ndarray) -> dict[str, np.ndarray]:
    cols = {k: v for k, v in log.columns().items() if k not in ("true_x", "true_y")}
    seq = np.concatenate([np.arange(np.sum(log.robot == r)) for r in np.unique(log.robot)])
    return {**{k: v[idx] for k, v in cols.items()}, "seq": seq[idx]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--duration", type=float, default=160.0)
    ap.add_argument("--resolution", type=float, default=0.01)
    ap.add_argument("--fraction", type=float, default=0.01, help="share of records added (default 0.01)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    domain = load_domain("square-3")
    log = simulate(domain, SimulationParams(n_robots=args.robots, duration=args.duration), rng=0)
    params = BuildParams(resolution=args.resolution)
    grid = domain_grid(domain, args.resolution)
    robot_score_tiles(log.mean[:10], log.cov[:10], log.robot[:10], grid)  # warm-up (compiled kernels)
    full = min(_timed(lambda: robot_score_tiles(log.mean, log.cov, log.robot, grid)) for _ in range(args.repeat))
    order = np.lexsort((np.arange(len(log)), log.t))  # arrival order: time
    n_new = max(1, int(round(args.fraction * len(log))))
    old, new = order[:-n_new], order[-n_new:]
    adds, snaps = [], []
    for _ in range(args.repeat):
        inc = IncrementalMap(domain, params, metadata=log.metadata)
        inc.add(_part(log, old))
        inc.snapshot()
        batch = _part(log, new)
        adds.append(_timed(lambda: inc.add(batch)))  # noqa: B023  (timed at once)
        snaps.append(_timed(inc.snapshot))
    ref = build_map(log, domain, params)
    same = bool(np.array_equal(inc.snapshot().p_free, ref.p_free)
                and np.array_equal(inc.snapshot().agvd.mask, ref.agvd.mask))
    build = ref.timings
    print(f"log: {len(log)} records of {log.n_robots} robots; grid {grid.ny} x {grid.nx} cells")
    print(f"full build, probability stage (score tiles of all records): {full:.3f} s")
    print(f"adding {n_new} records ({100 * n_new / len(log):.1f} %): {min(adds) * 1e3:.1f} ms = "
          f"{100 * min(adds) / full:.2f} % of the full probability stage (goal: at most 5 %)")
    print(f"snapshot after the addition (coverage, PH, bootstrap, segmentation, AGVD): {min(snaps):.3f} s "
          f"(full build: {sum(build.values()):.3f} s)")
    print(f"snapshot equals the batch build bitwise: {same}")


def _timed(fn: object) -> float:
    t0 = time.perf_counter()
    fn()  # type: ignore[operator]
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
