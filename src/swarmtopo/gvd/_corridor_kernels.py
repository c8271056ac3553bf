"""Compiled (numba) kernels of the ``"corridors"`` roadmap (private; see :mod:`swarmtopo.gvd._corridors`).

Like :mod:`swarmtopo.gvd._kernels`, every kernel works on *flattened padded* arrays of shape
``(py, px) = (ny + 2, nx + 2)``, flat index ``p = y * px + x``, the one-cell frame being blocked.
No kernel grows an array: every buffer is allocated once, before its loop, at its final size.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["axis_marks", "distance_order", "feature_dist2", "homotopic_thinning", "place_marks", "prune_bridges"]


@njit(cache=True, parallel=True)
def feature_dist2(free: np.ndarray, fy: np.ndarray, fx: np.ndarray, site: np.ndarray, py: int, px: int, h: float,
                  dist2: np.ndarray, dist: np.ndarray, label: np.ndarray) -> int:
    """Squared distance (cells^2, exact integers) from every free cell to its feature cell.

    `free` (uint8) flags the free cells; `fy`, `fx` (flat) are the row and column of each cell's
    nearest blocked cell (the Euclidean feature transform). `dist2` (int64), `dist` (float64,
    the distance times `h`) and `label` (int32, the `site` of the feature) are filled in place
    (0, 0 and the cell's own site on blocked cells). Returns the largest `dist2`. Rows run in
    parallel (each cell is written by its own row only).
    """
    row_top = np.zeros(py, dtype=np.int64)
    for y in prange(py):
        best = 0
        for x in range(px):
            p = y * px + x
            if free[p] == 0:
                dist2[p] = 0
                dist[p] = 0.0
                label[p] = site[p]
                continue
            fyp = int(fy[p])
            fxp = int(fx[p])
            label[p] = site[fyp * px + fxp]
            dy = y - fyp
            dx = x - fxp
            d = dy * dy + dx * dx
            dist2[p] = d
            dist[p] = np.sqrt(float(d)) * h
            if d > best:
                best = d
        row_top[y] = best
    return int(row_top.max()) if py > 0 else 0


@njit(cache=True, parallel=True)
def distance_order(free: np.ndarray, dist2: np.ndarray, top: int, chunks: int = 1) -> np.ndarray:
    """The free cells sorted by (squared clearance, flat index): a counting sort, O(M + top).

    The cells are cut into `chunks` equal chunks (clipped to 1-8; one per thread) that count and
    then place their cells in parallel: each chunk's cells of clearance ``d`` go after those of
    the earlier chunks, so the order is the serial sort's whatever the number of chunks.
    """
    m = free.size
    nch = max(1, min(chunks, 8))
    size = (m + nch - 1) // nch
    counts = np.zeros((nch, top + 1), dtype=np.int64)
    for c in prange(nch):
        for p in range(c * size, min(m, (c + 1) * size)):
            if free[p] != 0:
                counts[c, dist2[p]] += 1
    total = 0
    for d in range(top + 1):
        for c in range(nch):
            k = counts[c, d]
            counts[c, d] = total
            total += k
    order = np.empty(total, dtype=np.int64)
    for c in prange(nch):
        for p in range(c * size, min(m, (c + 1) * size)):
            if free[p] != 0:
                d = dist2[p]
                order[counts[c, d]] = p
                counts[c, d] += 1
    return order


@njit(cache=True)
def _mark_one(p: int, q: int, y: int, x: int, k: int, ay: int, ax: int, by: int, bx: int, anchor: np.ndarray,
              code: int) -> None:
    """Mark (with `code`, keeping a lower code already there) whichever of the free cells `p`
    (at ``(y, x)``) and `q` (its east neighbour when ``k == 0``, else its north one) lies closer
    to the bisector of their features ``(ay, ax)`` and ``(by, bx)``."""
    qy = y + k
    qx = x + 1 - k
    f_p = np.sqrt(float((y - by) ** 2 + (x - bx) ** 2)) - np.sqrt(float((y - ay) ** 2 + (x - ax) ** 2))
    f_q = np.sqrt(float((qy - ay) ** 2 + (qx - ax) ** 2)) - np.sqrt(float((qy - by) ** 2 + (qx - bx) ** 2))
    c = p if f_p <= f_q + 1e-9 else q
    if anchor[c] == 0 or anchor[c] > code:
        anchor[c] = code


@njit(cache=True, inline="always")
def _axis_row(y: int, free: np.ndarray, fy: np.ndarray, fx: np.ndarray, site: np.ndarray, dist2: np.ndarray,
              n_interior: int, px: int, cos_max: float, min_d2: int, anchor: np.ndarray) -> int:
    """:func:`axis_marks` on row `y`: it marks cells of rows `y` and ``y + 1`` only."""
    hits = 0
    for x in range(1, px - 1):
        p = y * px + x
        if free[p] == 0:
            continue
        ay = int(fy[p])
        ax = int(fx[p])
        a = site[ay * px + ax]
        for k in range(2):
            q = p + 1 if k == 0 else p + px
            if free[q] == 0:
                continue
            by = int(fy[q])
            bx = int(fx[q])
            if by == ay and bx == ax:
                continue
            b = site[by * px + bx]
            code = 1
            ok = a != b and (1 <= a <= n_interior or 1 <= b <= n_interior)
            if not ok:
                code = 2
                if dist2[p] < min_d2 or dist2[q] < min_d2:
                    continue
                my = y + 0.5 * k
                mx = x + 0.5 * (1 - k)
                uy = ay - my
                ux = ax - mx
                vy = by - my
                vx = bx - mx
                den = np.sqrt((uy * uy + ux * ux) * (vy * vy + vx * vx))
                ok = den > 0 and (uy * vy + ux * vx) <= cos_max * den
            if ok:
                hits += 1
                _mark_one(p, q, y, x, k, ay, ax, by, bx, anchor, code)
    return hits


@njit(cache=True, parallel=True)
def axis_marks(free: np.ndarray, fy: np.ndarray, fx: np.ndarray, site: np.ndarray, dist2: np.ndarray,
               n_interior: int, py: int, px: int, cos_max: float, min_d2: int, anchor: np.ndarray) -> int:
    """Mark the GVD and the corridor axes: one free cell of every qualifying 4-adjacent free pair.

    For free 4-neighbours ``p``, ``q`` with different feature cells ``fp``, ``fq`` (rows `fy`,
    columns `fx`) and sites ``a = site[fp]``, ``b = site[fq]``: the pair qualifies when
    ``a != b`` and one of them is an interior site (``1 <= site <= n_interior``), a GVD edge of an
    interior obstacle; or when the angle that ``fp`` and ``fq`` subtend at the pair's midpoint
    has a cosine at most `cos_max` and both cells have a squared clearance `dist2` of at least
    `min_d2` (a corridor lined on both sides, whatever its sites, and wider than a slot). The
    cell closer to the bisector of ``fp`` and ``fq`` is set in `anchor` (uint8, in place): 1 for
    a GVD edge, 2 for a corridor axis only. Returns the number of qualifying pairs.

    Row ``y`` marks cells of rows ``y`` and ``y + 1`` only, so the even rows run in parallel,
    then the odd ones; a mark keeps the lower code, so the result does not depend on the order.
    """
    hits = 0
    for parity in range(2):
        rows = (py - 2 - parity + 1) // 2
        for r in prange(rows):
            hits += _axis_row(1 + parity + 2 * r, free, fy, fx, site, dist2, n_interior, px, cos_max, min_d2, anchor)
    return hits


_PRESENT = 1  # cell bits of homotopic_thinning's state array
_ANCHOR = 2
_WAITING = 4
_STACKED = 8


@njit(cache=True, inline="always")
def _simple(state: np.ndarray, p: int, off8: np.ndarray, lut: np.ndarray) -> bool:
    cfg = 0
    for k in range(8):
        if state[p + off8[k]] & _PRESENT:
            cfg |= 1 << k
    return bool(lut[cfg] != 0)


@njit(cache=True, inline="always")
def _delete(state: np.ndarray, p: int, off8: np.ndarray, stack: np.ndarray, sp: int) -> int:
    """Delete `p` and push its waiting (visited, present, not stacked) neighbours; returns the stack size."""
    state[p] &= ~_PRESENT
    for k in range(8):
        n = p + off8[k]
        if state[n] & (_PRESENT | _WAITING | _STACKED) == (_PRESENT | _WAITING):
            state[n] |= _STACKED
            stack[sp] = n
            sp += 1
    return sp


@njit(cache=True)
def homotopic_thinning(mask: np.ndarray, anchor: np.ndarray, order: np.ndarray, off8: np.ndarray,
                       lut: np.ndarray) -> int:
    """Distance-ordered homotopic thinning of `mask` (uint8, flat padded) in place.

    The cells of `order` (lowest clearance first) are visited once each; a cell that is not an
    anchor and is simple (`lut`: 8-connected foreground, 4-connected background) is deleted. A
    visited cell that was not simple waits, and is checked again each time one of its
    8-neighbours is deleted (a stack of at most one entry per cell). Every deletion is of a
    simple point, so the result is a deformation retract of the input: the same components and
    holes. At the end no non-anchor cell is simple, so every end point is an anchor. The frame
    must be 0. The presence, anchor and waiting flags share one byte per cell (one memory access
    per neighbour). Returns the number of deleted cells.
    """
    state = np.empty(mask.size, dtype=np.uint8)
    for p in range(mask.size):
        state[p] = (_PRESENT if mask[p] != 0 else 0) | (_ANCHOR if anchor[p] != 0 else 0)
    stack = np.empty(order.size, dtype=np.int64)
    deleted = 0
    for i in range(order.size):
        c = order[i]
        if state[c] & (_ANCHOR | _PRESENT) != _PRESENT:
            continue
        state[c] |= _WAITING
        if not _simple(state, c, off8, lut):
            continue
        sp = _delete(state, c, off8, stack, 0)
        deleted += 1
        while sp > 0:
            sp -= 1
            n = stack[sp]
            state[n] &= ~_STACKED
            if state[n] & _PRESENT and _simple(state, n, off8, lut):
                sp = _delete(state, n, off8, stack, sp)
                deleted += 1
    for p in range(mask.size):
        mask[p] = state[p] & _PRESENT
    return deleted


@njit(cache=True)
def _neighbours(mask: np.ndarray, p: int, off8: np.ndarray, out: np.ndarray) -> int:
    n = 0
    for k in range(8):
        q = p + off8[k]
        if mask[q] != 0:
            out[n] = q
            n += 1
    return n


@njit(cache=True)
def prune_bridges(mask: np.ndarray, anchor: np.ndarray, off8: np.ndarray, slack: int) -> int:
    """Remove, in place, the dead-end branches of `mask` that are mostly unanchored bridges.

    From every end point (one 8-neighbour) of the thin set `mask` (uint8, flat padded) the branch
    is walked through cells of two 8-neighbours up to the first other cell (a junction). When
    the branch has more cells off the anchors than ``on + slack``, it is a bridge drawn across
    open space to a short axis and is removed (the junction stays); a place (anchor code 3,
    :func:`place_marks`) ends a walk like a junction and is never removed. Removing an arc that ends
    in an end point changes neither the components nor the holes. A branch that ends in another
    end point (a component that is a single arc) is kept. Returns the number of cells removed.
    """
    nb = np.empty(8, dtype=np.int64)
    path = np.empty(mask.size, dtype=np.int64)
    removed = 0
    for e in range(mask.size):
        if mask[e] == 0 or anchor[e] == 0 or anchor[e] == 3 or _neighbours(mask, e, off8, nb) != 1:
            continue
        n = 0
        prev = -1
        cur = e
        on = 0
        junction = False
        while True:
            path[n] = cur
            n += 1
            if anchor[cur] != 0:
                on += 1
            k = _neighbours(mask, cur, off8, nb)
            nxt = -1
            for i in range(k):
                if nb[i] != prev:
                    nxt = nb[i]
                    break
            if nxt < 0 or (cur != e and (k != 2 or anchor[cur] == 3)):
                junction = cur != e and (k >= 3 or anchor[cur] == 3)
                if junction:
                    n -= 1  # the junction cell stays
                    if anchor[cur] != 0:
                        on -= 1
                break
            prev = cur
            cur = nxt
            if cur == e:
                break
        if junction and n - on > on + slack:
            for i in range(n):
                mask[path[i]] = 0
            removed += n
    return removed


@njit(cache=True)
def place_marks(free: np.ndarray, dist2: np.ndarray, off8: np.ndarray, min_d2: int, anchor: np.ndarray) -> int:
    """Mark (code 3) every local maximum of the clearance with ``dist2 >= min_d2``.

    Cells are ordered by ``(dist2, flat index)``, so a plateau has one maximum: the free cell
    that no free 8-neighbour exceeds in that order. Returns the number of cells marked.
    """
    marked = 0
    for p in range(free.size):
        d = dist2[p]
        if free[p] == 0 or d < min_d2:
            continue
        top = True
        for k in range(8):
            q = p + off8[k]
            if free[q] != 0 and (dist2[q] > d or (dist2[q] == d and q > p)):
                top = False
                break
        if top:
            anchor[p] = 3
            marked += 1
    return marked
