"""Compiled (numba) kernels of the AGVD stage (private; see :mod:`swarmtopo.gvd`).

Every kernel works on *flattened padded* arrays: the ``(ny, nx)`` grid surrounded by a one-cell
frame, shape ``(py, px) = (ny + 2, nx + 2)``, flat index ``p = y * px + x``. Cell kinds
(``kind``, uint8): ``FREE`` (0, a free cell the wave may enter), ``SOURCE`` (1, a site cell the
wave starts from: an obstacle boundary cell, a wall cell bordering free space or a frame cell)
and ``BLOCKED`` (2, any other occupied cell; not a vertex of the free-region graph).

The priority queue is a 4-ary min-heap of packed int64 entries ``(key << shift) | cell``
(so ties pop in cell order and the run is deterministic) with lazy deletion: a decrease of
priority pushes a new entry and stale entries are skipped when popped. Each cell is popped
once and pushed at most once per neighbour, so a run costs O(M log M). No kernel grows an array
inside its loop: the heap is enlarged between runs (:func:`swarmtopo.gvd._wave.run_chunks`) and
:func:`connect_components` counts its candidate links before it stores them. The simple-point table
that :func:`thin` reads is :func:`swarmtopo._digital.simple_point_lut`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._digital import RING

__all__ = [
    "FREE",
    "SOURCE",
    "BLOCKED",
    "INF_KEY",
    "INF32",
    "wave_euclid_run",
    "wave_literal_run",
    "mark_pairs",
    "thin",
    "connect_components",
]

FREE = 0
SOURCE = 1
BLOCKED = 2
INF_KEY = np.int64(1) << np.int64(62)
INF32 = np.int32(2**31 - 1)

# 8-neighbourhood, counter-clockwise from east (swarmtopo._digital.RING); y grows northwards (row index).
_DY8 = np.array([dy for dy, _ in RING], dtype=np.int64)
_DX8 = np.array([dx for _, dx in RING], dtype=np.int64)
# 4-neighbourhood in the order south, east, north, west.
_DY4 = np.array([-1, 0, 1, 0], dtype=np.int64)
_DX4 = np.array([0, 1, 0, -1], dtype=np.int64)


# --------------------------------------------------------------------------- 4-ary min-heap


@njit(cache=True, inline="always")
def _hpush(heap: np.ndarray, n: int, item: int) -> int:
    """Push int64 `item` on the 4-ary min-heap ``heap[:n]`` (``n < heap.size``); returns the new size."""
    i = n
    while i > 0:
        parent = (i - 1) >> 2
        p = heap[parent]
        if item < p:
            heap[i] = p
            i = parent
        else:
            break
    heap[i] = item
    return n + 1


@njit(cache=True, inline="always")
def _hpop(heap: np.ndarray, n: int) -> tuple[int, int]:
    """Pop the minimum of the non-empty 4-ary min-heap ``heap[:n]``; returns it and the new size."""
    top = heap[0]
    n -= 1
    if n > 0:
        item = heap[n]
        i = 0
        while True:
            c = 4 * i + 1
            if c >= n:
                break
            m = c
            mv = heap[c]
            e = min(c + 4, n)
            for j in range(c + 1, e):
                v = heap[j]
                if v < mv:
                    mv = v
                    m = j
            if mv < item:
                heap[i] = mv
                i = m
            else:
                break
        heap[i] = item
    return top, n


# --------------------------------------------------------------------------- wave propagation


@njit(cache=True)
def wave_euclid_run(kind: np.ndarray, label: np.ndarray, dist2: np.ndarray, src: np.ndarray, done: np.ndarray,
                    heap: np.ndarray, state: np.ndarray, py: int, px: int, shift: int, max_pops: int
                    ) -> tuple[int, np.ndarray]:
    """Run up to `max_pops` steps of the 8-neighbour vector-propagation Dijkstra.

    Each popped cell ``n`` offers its own nearest source cell ``src[n]`` to its free 8-neighbours
    ``u``; the priority of ``u`` is the squared Euclidean distance (in cells, exact integer)
    from ``u`` to that source. Heap entries are ``(d2 << shift) | cell`` (ties popped in cell
    order); an entry whose cell is done or whose key is stale is skipped (lazy deletion).
    ``state[0]`` is the heap size; the arrays are updated in place. The heap is never grown
    here: the run stops early when fewer than eight free slots are left, and the caller
    (:func:`swarmtopo.gvd._wave.run_chunks`) enlarges it and runs again. Returns the number of
    cells popped and the heap. (A separate read-only `kind` and a `done` flag array measured
    faster than one merged state array.)
    """
    n = state[0]
    pops = 0
    cmask = (np.int64(1) << shift) - 1
    while n > 0 and pops < max_pops and n + 8 <= heap.size:
        item, n = _hpop(heap, n)
        top = item & cmask
        if done[top] != 0 or (item >> shift) != dist2[top]:
            continue
        done[top] = 1
        pops += 1
        s = src[top]
        sy = s // px
        sx = s - sy * px
        ty = top // px
        tx = top - ty * px
        lab = label[top]
        edge = ty == 0 or tx == 0 or ty == py - 1 or tx == px - 1
        for k in range(8):
            uy = ty + _DY8[k]
            ux = tx + _DX8[k]
            if edge and (uy < 0 or uy >= py or ux < 0 or ux >= px):
                continue
            u = uy * px + ux
            if kind[u] != FREE or done[u] != 0:
                continue
            dy = uy - sy
            dx = ux - sx
            d2 = dy * dy + dx * dx
            if d2 < dist2[u]:
                dist2[u] = d2
                src[u] = s
                label[u] = lab
                n = _hpush(heap, n, (d2 << shift) | u)
    state[0] = n
    return pops, heap


@njit(cache=True)
def wave_literal_run(kind: np.ndarray, label: np.ndarray, srcv: np.ndarray, done: np.ndarray, heap: np.ndarray,
                     state: np.ndarray, gvd: np.ndarray, py: int, px: int, shift: int, max_pops: int
                     ) -> tuple[int, np.ndarray]:
    """Run up to `max_pops` iterations of lines 17-34 of the paper's Algorithm 1, literally.

    4-neighbours, ``dist(n, u) = 1``; line 24 picks the neighbour ``q`` (any vertex of the
    free-region graph, popped or not) of minimum ``src`` whose label is set and differs from
    ``label[n]`` (first in S, E, N, W order on ties) and lines 25-26 mark ``q`` in `gvd`. The
    heap is the lazy one of :func:`wave_euclid_run` (line 32's priority change is a push; the
    run stops early when fewer than four free slots are left).
    """
    n = state[0]
    pops = 0
    cmask = (np.int64(1) << shift) - 1
    while n > 0 and pops < max_pops and n + 4 <= heap.size:
        item, n = _hpop(heap, n)
        top = item & cmask
        st = srcv[top]
        if done[top] != 0 or (item >> shift) != st:
            continue
        done[top] = 1  # line 22
        pops += 1
        ty = top // px
        tx = top - ty * px
        lab = label[top]
        # lines 24-27
        best = -1
        bestv = INF_KEY
        for k in range(4):
            uy = ty + _DY4[k]
            ux = tx + _DX4[k]
            if uy < 0 or uy >= py or ux < 0 or ux >= px:
                continue
            u = uy * px + ux
            if kind[u] == BLOCKED:
                continue
            lu = label[u]
            if lu != -1 and lu != lab and srcv[u] < bestv:
                best = u
                bestv = srcv[u]
        if best >= 0 and (bestv + 1 == st or bestv == st):
            gvd[best] = 1
        # lines 28-33
        for k in range(4):
            uy = ty + _DY4[k]
            ux = tx + _DX4[k]
            if uy < 0 or uy >= py or ux < 0 or ux >= px:
                continue
            u = uy * px + ux
            if kind[u] == BLOCKED or done[u] != 0:
                continue
            if srcv[u] > st + 1:
                srcv[u] = st + 1
                label[u] = lab
                n = _hpush(heap, n, ((st + 1) << shift) | u)
    state[0] = n
    return pops, heap


# --------------------------------------------------------------------------- marking


@njit(cache=True)
def mark_pairs(kind: np.ndarray, label: np.ndarray, src: np.ndarray, py: int, px: int, mask: np.ndarray) -> None:
    """Mark one free cell of every 4-adjacent pair with different site labels.

    If only one cell of the pair is free, that one is marked. If both are free, the one closer
    to the bisector of the two nearest sources is marked: ``f(p) = |p - s_q| - |p - s_p|``
    (cells), the smaller ``f`` wins and ties (within 1e-9) go to the south/west cell. Pairs
    with an unlabelled cell (label < 0) or with no free cell are skipped. `mask` (uint8) is
    set in place; occupied cells are never marked.
    """
    for y in range(py):
        for x in range(px):
            p = y * px + x
            lp = label[p]
            if lp < 0:
                continue
            for k in range(2):
                if k == 0:
                    if x + 1 >= px:
                        continue
                    q = p + 1
                else:
                    if y + 1 >= py:
                        continue
                    q = p + px
                lq = label[q]
                if lq < 0 or lq == lp:
                    continue
                fp = kind[p] == FREE
                fq = kind[q] == FREE
                if not fp and not fq:
                    continue
                if not fp:
                    mask[q] = 1
                    continue
                if not fq:
                    mask[p] = 1
                    continue
                sp = src[p]
                sq = src[q]
                spy = sp // px
                spx = sp - spy * px
                sqy = sq // px
                sqx = sq - sqy * px
                qy = q // px
                qx = q - qy * px
                f_p = np.sqrt(float((y - sqy) ** 2 + (x - sqx) ** 2)) - np.sqrt(float((y - spy) ** 2 + (x - spx) ** 2))
                f_q = np.sqrt(float((qy - spy) ** 2 + (qx - spx) ** 2)) - np.sqrt(float((qy - sqy) ** 2 + (qx - sqx) ** 2))
                if f_p <= f_q + 1e-9:
                    mask[p] = 1
                else:
                    mask[q] = 1


# --------------------------------------------------------------------------- thinning


@njit(cache=True)
def _config(mask: np.ndarray, p: int, off8: np.ndarray) -> tuple[int, int]:
    cfg = 0
    cnt = 0
    for k in range(8):
        if mask[p + off8[k]] != 0:
            cfg |= 1 << k
            cnt += 1
    return cfg, cnt


@njit(cache=True)
def thin(mask: np.ndarray, cells: np.ndarray, off4: np.ndarray, off8: np.ndarray, lut: np.ndarray) -> int:
    """Topology-preserving directional thinning of `mask` (uint8, flat padded) in place.

    Repeats four directional sub-iterations (S, E, N, W) until nothing changes. In each, the
    candidates are the cells of `cells` (the flat indices that may be set) that are in the
    mask, have a background 4-neighbour in that direction, are simple (`lut`) and have at least
    two 8-neighbours; they are then deleted one by one, re-checking simplicity and the
    neighbour count against the current mask, so every deletion preserves the topology
    (8-connected foreground, 4-connected background) and end points are kept. The mask must be
    zero on the padded frame. Returns the number of deleted cells.
    """
    cand = np.empty(cells.size, dtype=np.int64)
    deleted = 0
    changed = True
    while changed:
        changed = False
        for d in range(4):
            nc = 0
            od = off4[d]
            for i in range(cells.size):
                p = cells[i]
                if mask[p] == 0 or mask[p + od] != 0:
                    continue
                cfg, cnt = _config(mask, p, off8)
                if cnt >= 2 and lut[cfg] != 0:
                    cand[nc] = p
                    nc += 1
            for i in range(nc):
                p = cand[i]
                cfg, cnt = _config(mask, p, off8)
                if cnt >= 2 and lut[cfg] != 0:
                    mask[p] = 0
                    deleted += 1
                    changed = True
    return deleted


# --------------------------------------------------------------------------- connection


@njit(cache=True)
def _find(parent: np.ndarray, a: int) -> int:
    r = a
    while parent[r] != r:
        r = parent[r]
    while parent[a] != r:
        nxt = parent[a]
        parent[a] = r
        a = nxt
    return r


@njit(cache=True)
def _grow_meetings(kind: np.ndarray, comp: np.ndarray, py: int, px: int, owner: np.ndarray, parent: np.ndarray,
                   dist: np.ndarray, e_cost: np.ndarray, e_a: np.ndarray, e_b: np.ndarray) -> int:
    """The multi-source BFS of :func:`connect_components`; returns the number of meetings.

    `owner`, `parent` and `dist` are (re)initialised here. Meetings are stored in `e_cost`,
    `e_a`, `e_b` while they fit (pass arrays of size 0 to count only), so two runs, the first
    to count and the second to store, give the same meetings in the same order.
    """
    npix = py * px
    owner[:] = comp
    parent[:] = -1
    dist[:] = 0
    queue = np.empty(npix, dtype=np.int64)
    head = 0
    tail = 0
    for p in range(npix):
        if comp[p] > 0:
            queue[tail] = p
            tail += 1
    ne = 0
    cap = e_cost.size
    while head < tail:
        n = queue[head]
        head += 1
        ny_ = n // px
        nx_ = n - ny_ * px
        for k in range(8):
            uy = ny_ + _DY8[k]
            ux = nx_ + _DX8[k]
            if uy < 0 or uy >= py or ux < 0 or ux >= px:
                continue
            u = uy * px + ux
            if kind[u] != FREE:
                continue
            if owner[u] == 0:
                owner[u] = owner[n]
                parent[u] = n
                dist[u] = dist[n] + 1
                queue[tail] = u
                tail += 1
            elif owner[u] != owner[n] and n < u:
                if ne < cap:
                    e_cost[ne] = dist[n] + dist[u] + 1
                    e_a[ne] = n
                    e_b[ne] = u
                ne += 1
    return ne


@njit(cache=True)
def connect_components(kind: np.ndarray, comp: np.ndarray, ncomp: int, py: int, px: int, mask: np.ndarray) -> int:
    """Join the 8-components of the mask that share a free 8-component by shortest free paths.

    `comp` (int32, flat padded) numbers the mask's 8-components ``1..ncomp`` (0 elsewhere). A
    multi-source breadth-first search over free cells (8-neighbours) grows every component;
    where two growths meet, the pair ``(a, b)`` of meeting cells is a candidate link of length
    ``dist[a] + dist[b] + 1``. Kruskal's algorithm keeps the shortest links of a spanning forest
    and their two back-traced half paths are added to `mask` (uint8) in place. The search runs
    twice, to count the candidates and then to store them in arrays allocated once. Returns the
    number of links added.
    """
    npix = py * px
    owner = np.empty(npix, dtype=np.int32)
    parent = np.empty(npix, dtype=np.int64)
    dist = np.empty(npix, dtype=np.int64)
    empty = np.empty(0, dtype=np.int64)
    ne = _grow_meetings(kind, comp, py, px, owner, parent, dist, empty, empty, empty)
    e_cost = np.empty(ne, dtype=np.int64)
    e_a = np.empty(ne, dtype=np.int64)
    e_b = np.empty(ne, dtype=np.int64)
    _grow_meetings(kind, comp, py, px, owner, parent, dist, e_cost, e_a, e_b)
    # the BFS may record a meeting before the far cell's final owner is known; owners are fixed
    # once set, so every recorded pair is valid.
    order = np.argsort(e_cost, kind="mergesort")
    uf = np.arange(ncomp + 1, dtype=np.int64)
    links = 0
    for i in range(ne):
        j = order[i]
        a = e_a[j]
        b = e_b[j]
        ra = _find(uf, owner[a])
        rb = _find(uf, owner[b])
        if ra == rb:
            continue
        uf[ra] = rb
        links += 1
        for start in (a, b):
            c = start
            while c >= 0 and comp[c] == 0:
                mask[c] = 1
                c = parent[c]
    return links
