"""Benchmark of the parallel feature transform (:mod:`swarmtopo._edt`) against scipy's.

Times ``scipy.ndimage.distance_transform_edt(free, return_indices=True)`` (distances and
indices, the peer of issue 10) and ``return_distances=False`` (indices only, what the corridors
roadmap asks for) against :func:`swarmtopo._edt.distance_and_feature_transform` and
:func:`swarmtopo._edt.feature_transform` on the padded free mask of ``bench_gvd.peer_map(n)``,
1000^2 and 2000^2 cells: wall-clock seconds, best of five after a warm-up, with every numba
thread and with one. Both give identical arrays (checked). Prints figures only.

Run ``python benchmarks/bench_edt.py`` (``--quick``: 500^2 only).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numba
import numpy as np
from _timing import best  # beside this script
from scipy import ndimage

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "tests")]  # bench_gvd beside this file; it imports tests/_reference

from bench_gvd import peer_map  # noqa: E402

from swarmtopo._edt import distance_and_feature_transform, feature_transform  # noqa: E402


def bench(n: int) -> None:
    """Print the times and ratios at n^2 cells."""
    free = np.pad(~peer_map(n), 1, constant_values=False)
    ref_d, ref_i = ndimage.distance_transform_edt(free, return_indices=True)
    dist, ind = distance_and_feature_transform(free)
    assert np.array_equal(ind, ref_i) and np.array_equal(dist, ref_d)
    sp_both = best(lambda: ndimage.distance_transform_edt(free, return_indices=True), 5, warmup=True)
    sp_ind = best(lambda: ndimage.distance_transform_edt(free, return_distances=False, return_indices=True), 5, warmup=True)
    threads = numba.get_num_threads()
    for nt in sorted({1, threads}):
        numba.set_num_threads(nt)
        try:
            ours_both = best(lambda: distance_and_feature_transform(free), 5, warmup=True)
            ours_ind = best(lambda: feature_transform(free), 5, warmup=True)
        finally:
            numba.set_num_threads(threads)
        print(f"{n}^2 threads={nt}: indices only scipy {sp_ind:.3f} s, ours {ours_ind:.3f} s "
              f"(scipy/ours {sp_ind / ours_ind:.2f}x); distances+indices scipy {sp_both:.3f} s, "
              f"ours {ours_both:.3f} s ({sp_both / ours_both:.2f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="500^2 only")
    args = parser.parse_args()
    for n in [500] if args.quick else [1000, 2000]:
        bench(n)


if __name__ == "__main__":
    main()
