"""Timing helpers of the benchmarks: the best of several calls, in wall time and process CPU time.

Imported by the scripts beside it (a script's own folder is on ``sys.path``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["best", "time_call", "time_call_cpu"]


def time_call_cpu(fn: Callable[[], Any], *, repeat: int = 1) -> tuple[float, float, Any]:
    """Best wall time and best process CPU time (s) over `repeat` calls of `fn`, and the last result.

    CPU time is less sensitive to other processes competing for the cores (single-threaded code).
    """
    best_wall = best_cpu = float("inf")
    out = None
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        out = fn()
        best_wall = min(best_wall, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best_wall, best_cpu, out


def time_call(fn: Callable[[], Any], *, repeat: int = 1) -> tuple[float, Any]:
    """Best wall time (s) over `repeat` calls of `fn` and the last result."""
    wall, _cpu, out = time_call_cpu(fn, repeat=repeat)
    return wall, out


def best(fn: Callable[[], Any], repeat: int = 3, *, warmup: bool = False) -> float:
    """Best wall time (s) of `repeat` calls of `fn`, after one untimed call when `warmup`."""
    if warmup:
        fn()
    return time_call(fn, repeat=repeat)[0]
