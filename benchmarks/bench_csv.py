"""Benchmark of the CSV log reader: rows per second against swarmtopo 0.2's reader.

Run with ``PYTHONPATH=tests python benchmarks/bench_csv.py [--rows N] [--repeat R]``. Not a test.
The log is written by :func:`swarmtopo.logs.write_log` (``%.17g`` floats, with true
positions), the layout every simulated log has. The baseline is 0.2's line-by-line reader,
kept in ``tests/_reference/csv_reader.py``; both readers return the same log bit for bit
(checked here too). The first call of the new reader compiles its kernel (or loads it from
numba's cache); it is timed apart. The new reader parses the block in one chunk a numba thread
(``NUMBA_NUM_THREADS`` sets how many); the old one is single-threaded.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from _timing import best  # beside this script

from _reference.csv_reader import read_csv as baseline_read_csv
from swarmtopo.logs import RobotLog, read_log, write_log


def make_log(rows: int, seed: int = 0) -> RobotLog:
    rng = np.random.default_rng(seed)
    robots = 500
    per = rows // robots
    robot = np.repeat(np.arange(robots), per)
    t = np.tile(np.arange(per, dtype=float), robots)
    mean = rng.random((robot.size, 2)) * 2.0
    cov = np.zeros((robot.size, 2, 2))
    cov[:, 0, 0] = cov[:, 1, 1] = rng.random(robot.size) * 1e-3
    cov[:, 0, 1] = cov[:, 1, 0] = 0.1 * cov[:, 0, 0]
    return RobotLog(robot, t, mean, cov, mean + rng.normal(0, 0.01, mean.shape), {"seed": seed})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rows", type=int, default=500_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.csv"
        write_log(make_log(args.rows), path)
        t0 = time.perf_counter()
        new = read_log(path)
        first = time.perf_counter() - t0
        old = baseline_read_csv(path)
        same = all(np.array_equal(getattr(new, k).view(np.uint8), getattr(old, k).view(np.uint8))
                   for k in ("robot", "t", "mean", "cov", "true_pos"))
        t_new = best(lambda: read_log(path), args.repeat)
        t_old = best(lambda: baseline_read_csv(path), max(1, args.repeat - 1))
        size = path.stat().st_size / 1e6
    rows = len(new)
    print(f"CSV reader, {rows} rows ({size:.1f} MB), {platform.processor() or platform.machine()}, "
          f"best of {args.repeat}, {numba.get_num_threads()} numba threads")
    print(f"  swarmtopo 0.2 (line by line):   {t_old:7.3f} s  {rows / t_old:12,.0f} rows/s")
    print(f"  this version (compiled kernel): {t_new:7.3f} s  {rows / t_new:12,.0f} rows/s  "
          f"({t_old / t_new:.1f}x; first call {first:.2f} s with compiling or loading the kernel)")
    print(f"  same log bit for bit: {same}")


if __name__ == "__main__":
    main()
