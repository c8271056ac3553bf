"""The ``"euclidean"`` wave of the AGVD stage: the driver of the compiled vector propagation.

8-neighbour multi-source Dijkstra that propagates each cell's nearest source cell (vector
propagation) with the exact squared Euclidean distance between cell centres as the priority
(:func:`swarmtopo.gvd._kernels.wave_euclid_run`), run in chunks so that progress can be
reported. The plain-Python version of the same algorithm, the benchmark baseline, lives in
``tests/_reference/wave.py``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..errors import ParameterError
from . import _kernels as _k

__all__ = ["CHUNK", "heap_init", "run_chunks", "wave_euclid"]

#: Cells popped per kernel call between two progress reports.
CHUNK = 1 << 18


def heap_init(sources: np.ndarray, npix: int, max_key: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Heap array holding the sources (key 0), its size state and the packing shift."""
    shift = max(1, int(npix - 1).bit_length())
    if (int(max_key) << shift) >= (1 << 62):
        raise ParameterError(f"grid of {npix} cells is too large for the wave propagation")
    heap = np.empty(max(2 * sources.size, 1024), dtype=np.int64)  # grown between kernel runs
    heap[: sources.size] = sources  # key 0: sorted cell indices are already a heap
    return heap, np.array([sources.size], dtype=np.int64), shift


def run_chunks(step: Callable[[np.ndarray, int], tuple[int, np.ndarray]], heap: np.ndarray, state: np.ndarray,
               total: int, progress: Callable[[float], None] | None, scale: float) -> None:
    """Call ``step(heap, CHUNK)`` until the heap (size ``state[0]``) is empty, reporting
    ``scale * done / total``; a run that stopped because the heap was nearly full gets it doubled
    (outside the compiled loop) and goes on."""
    done = 0
    while True:
        popped, heap = step(heap, CHUNK)
        done += popped
        if progress is not None:
            progress(scale * min(1.0, done / max(total, 1)))
        n = int(state[0])
        if n == 0:
            return
        if n + 8 > heap.size:
            bigger = np.empty(2 * heap.size + 16, dtype=np.int64)
            bigger[:n] = heap[:n]
            heap = bigger


def wave_euclid(kind: np.ndarray, site: np.ndarray, progress: Callable[[float], None] | None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Labels (int32), squared distances (int32, cells^2) and source indices (int32), flat padded."""
    py, px = kind.shape
    npix = py * px
    if npix >= 2**31 or py * py + px * px >= 2**31:
        raise ParameterError(f"grid of shape {(py - 2, px - 2)} is too large for the wave propagation")
    kf = kind.ravel()
    label = site.ravel().copy()
    label[kf == _k.FREE] = -1
    dist2 = np.full(npix, _k.INF32, dtype=np.int32)
    src = np.full(npix, -1, dtype=np.int32)
    sources = np.flatnonzero(kf == _k.SOURCE).astype(np.int64)
    dist2[sources] = 0
    src[sources] = sources
    done = np.zeros(npix, dtype=np.uint8)
    heap, state, shift = heap_init(sources, npix, py * py + px * px)
    total = int(np.count_nonzero(kf != _k.BLOCKED))
    run_chunks(lambda hp, m: _k.wave_euclid_run(kf, label, dist2, src, done, hp, state, py, px, shift, m),
               heap, state, total, progress, 0.8)
    return label, dist2, src
