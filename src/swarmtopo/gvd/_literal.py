"""The ``"literal"`` wave: lines 17-34 of the paper's Algorithm 1 as printed (Sec. IV-A3).

4-neighbours and unit distances (so ``src`` is the 4-neighbour path length), marking the
neighbour ``q`` of line 24 (:func:`swarmtopo.gvd._kernels.wave_literal_run`). Kept for
comparison with the ``"euclidean"`` method.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import _kernels as _k
from ._wave import heap_init, run_chunks

__all__ = ["wave_literal"]


def wave_literal(kind: np.ndarray, site: np.ndarray, progress: Callable[[float], None] | None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1, lines 17-34: labels, 4-neighbour distances (cells) and gvd_nodes, flat padded."""
    py, px = kind.shape
    npix = py * px
    kf = kind.ravel()
    label = site.ravel().copy()
    label[kf == _k.FREE] = -1  # line 5 (sites get their label in lines 8-16)
    srcv = np.full(npix, _k.INF_KEY, dtype=np.int64)  # line 3
    sources = np.flatnonzero(kf == _k.SOURCE).astype(np.int64)
    srcv[sources] = 0  # line 12
    done = np.zeros(npix, dtype=np.uint8)
    heap, state, shift = heap_init(sources, npix, 2 * npix)
    gvd = np.zeros(npix, dtype=np.uint8)
    total = int(np.count_nonzero(kf != _k.BLOCKED))
    run_chunks(lambda hp, m: _k.wave_literal_run(kf, label, srcv, done, hp, state, gvd, py, px, shift, m),
               heap, state, total, progress, 0.9)
    return label, srcv, gvd
