"""Benchmark of the persistent-homology stage.

Times :func:`swarmtopo.topology.persistent_homology` (cubical T-construction, cripser and gudhi
backends) against ``flag_complex_persistence`` of ``tests/_reference/flag_complex.py`` (explicit
flag complex in a ``gudhi.SimplexTree``) on realistic probability maps: a smooth free-space probability with a few
Gaussian obstacle "holes", low-probability walls along part of the border and small noise.

Run ``PYTHONPATH=tests python benchmarks/bench_topology.py`` (``--quick`` for 200^2 only, ``--no-flag`` to skip the
reference). The functions are reusable from ``benchmarks/bench_pipeline.py``.
"""

from __future__ import annotations

import argparse
import resource
import sys
from typing import Any

import numpy as np
from _timing import time_call, time_call_cpu  # beside this script

from _reference.flag_complex import flag_complex_persistence  # tests/_reference: run with PYTHONPATH=tests
from swarmtopo.segmentation import segment_obstacles
from swarmtopo.topology import persistent_homology


def synthetic_p_free(n: int, *, n_obstacles: int = 4, noise: float = 0.05, seed: int = 0) -> np.ndarray:
    """A realistic (n, n) float64 ``p_free`` map with `n_obstacles` well separated obstacle holes.

    Obstacles are saturated Gaussian dips of the free probability (radius about n/10), placed on a
    jittered lattice away from the border; the free space saturates near 0.97; the left wall strip
    is poorly explored (low probability, touching the boundary). Multiplicative noise of relative
    amplitude `noise` (white, plus a smooth component) mimics the sampling noise of the score, so
    the map is noisy where it is free and flat where nothing was visited. Clipped to [0, 1].
    """
    from scipy.ndimage import gaussian_filter

    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:n, 0:n] / n
    occ = np.zeros((n, n))
    k = int(np.ceil(np.sqrt(n_obstacles)))
    centres = [((i + 0.5) / k, (j + 0.5) / k) for i in range(k) for j in range(k)][:n_obstacles]
    for cy, cx in centres:
        cy += rng.uniform(-0.1, 0.1) / k
        cx += rng.uniform(-0.1, 0.1) / k
        r = rng.uniform(0.06, 0.1) / k
        occ += 2.0 * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * r**2))
    occ += 2.0 * np.exp(-x / 0.02)  # badly explored wall strip (touches the boundary)
    free = 0.97 * (1.0 - np.clip(occ, 0.0, 1.0))
    smooth = gaussian_filter(rng.standard_normal((n, n)), sigma=max(1.0, n / 100))
    smooth /= max(1e-12, float(smooth.std()))
    rel = noise * (0.5 * rng.standard_normal((n, n)) + 0.5 * smooth)
    return np.clip(free * (1.0 + rel), 0.0, 1.0)


def _peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0




def bench_size(n: int, *, flag: bool = True, gudhi_cubical: bool = True, repeat: int = 1) -> dict:
    """Time every method on one synthetic (n, n) map; returns a dict of seconds and checks.

    Cubical timings are the best of `repeat` calls; the flag complex is timed once (it is slow).
    ``ratio`` is flag wall time / cripser wall time (default single thread), ``ratio_cpu`` the
    same with process CPU times.
    """
    p = synthetic_p_free(n)
    row: dict[str, Any] = {"n": n, "cells": n * n}
    t, c, bc = time_call_cpu(lambda: persistent_homology(p), repeat=repeat)
    row.update(cripser_s=t, cripser_cpu_s=c, n_obstacles=bc.n_obstacles, n_components=bc.n_components,
               delta_opt=bc.delta_opt, n_bars=len(bc.bars))
    t, b2 = time_call(lambda: persistent_homology(p, n_threads=2), repeat=repeat)
    row.update(cripser2_s=t, cripser2_equal=(b2 == bc))
    t, seg = time_call(lambda: segment_obstacles(p, alpha=bc.alpha_opt, n_obstacles=bc.n_obstacles), repeat=repeat)
    row.update(segment_s=t)
    if gudhi_cubical:
        t, bg = time_call(lambda: persistent_homology(p, backend="gudhi"), repeat=repeat)
        row.update(gudhi_cubical_s=t, gudhi_cubical_equal=(bg == bc))
    if flag:
        rss0 = _peak_rss_mib()
        t, c, bf = time_call_cpu(lambda: flag_complex_persistence(p), repeat=1)
        row.update(flag_s=t, flag_cpu_s=c, flag_equal=(bf == bc), ratio=t / row["cripser_s"],
                   ratio_cpu=c / row["cripser_cpu_s"],
                   peak_rss_mib=_peak_rss_mib(), peak_rss_before_mib=rss0)
    return row


def format_row(row: dict) -> str:
    """One table line for a :func:`bench_size` result ('-' where a method was skipped)."""

    def col(key: str, width: int, fmt: str) -> str:
        return f"{row[key]:{width}{fmt}}" if key in row else f"{'-':>{width}}"

    eq = [k for k in ("cripser2_equal", "gudhi_cubical_equal", "flag_equal") if k in row]
    eqs = ",".join(f"{k.rsplit('_', 1)[0]}={row[k]}" for k in eq) or "-"
    return " ".join(
        [
            f"{str(row['n']) + '^2':>6}",
            col("cripser_s", 10, ".3f"),
            col("cripser2_s", 8, ".3f"),
            col("segment_s", 9, ".3f"),
            col("gudhi_cubical_s", 11, ".3f"),
            col("flag_s", 8, ".2f"),
            col("ratio", 7, ".1f"),
            col("ratio_cpu", 9, ".1f"),
            f"{row.get('peak_rss_mib', _peak_rss_mib()):8.0f}",
            f"{row['n_bars']:7d} {row['n_obstacles']:4d} {row['n_components']:4d} {row['delta_opt']:9.4f}",
            eqs,
        ]
    )


HEADER = (
    f"{'cells':>6} {'cripser s':>10} {'2 thr s':>8} {'segment s':>9} {'gudhi-cub s':>11} {'flag s':>8} "
    f"{'ratio':>7} {'cpu ratio':>9} {'RSS MiB':>8} {'bars':>7} {'N_O':>4} {'N_C':>4} {'delta_opt':>9} equal"
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200^2 only")
    ap.add_argument("--no-flag", action="store_true", help="skip the SimplexTree reference")
    args = ap.parse_args(argv)
    sizes = [(200, True), (1000, True), (2000, False)]  # (side, run the flag reference)
    if args.quick:
        sizes = sizes[:1]
    print(HEADER, flush=True)
    for n, flag in sizes:
        row = bench_size(n, flag=flag and not args.no_flag, gudhi_cubical=n <= 1000, repeat=5 if n <= 200 else 3)
        print(format_row(row), flush=True)
    print("ratio = flag-complex wall time / cubical (cripser, 1 thread) wall time; cpu ratio uses "
          "process CPU time; RSS = peak resident set of this process so far")
    return 0


if __name__ == "__main__":
    sys.exit(main())
