"""Compiled kernels of the Eq. 2 score: support boxes, cell blocks and the banded accumulation.

Rectangle probabilities are four-corner differences of the bivariate normal CDF evaluated on the
``(nx+1) x (ny+1)`` corner lattice of each Gaussian's support box, so that every corner is
evaluated once per Gaussian. The product part ``Phi(u) Phi(v)`` of the CDF is always differenced
separably, which keeps the dominant part of each cell probability as accurate as a 1-D
difference; ``rho == 0`` exactly is that product alone. The correlated part
``G = F - Phi(u) Phi(v)`` is, for ``|rho| <`` :data:`SERIES_RHO`, the tetrachoric series

    G(u, v) = sum_{n >= 1} (rho^n / n) h_n(u) h_n(v),   h_n(z) = phi(z) He_{n-1}(z) / sqrt((n-1)!),

whose terms are separable, so a cell's difference of ``G`` costs one product per term from
1-D differences of ``h_n`` at the corners. Cramér's inequality bounds ``|h_n| <= k / sqrt(2 pi)``
(``k = 1.086435``), so a cell's term ``n`` is at most ``0.7515 |rho|^n / n`` and the series is
cut where the rest is at most 1e-17 (9 terms at ``|rho| = 0.02``, 31 at 0.32, 158 at 0.8, 453
just below 0.925). With the recurrence run over all corners at once, this is faster than Genz's
Gauss-Legendre rule (6-20 nodes, two exponentials each, per corner) at every ``|rho|`` up to
0.925, where Genz switches to his asymptotic form; from :data:`SERIES_RHO` up, ``G`` is that
``bvnu``. The rule itself remains the reference, and the whole kernel for ``series_rho = 0``
(the version 0.8 kernel). Series and rule agree with each other and with quadrature to about
1e-16 (tests). A zero variance along an axis
is a point mass on that axis: the standardised coordinate of an edge is ``+inf`` if the edge is
greater than the mean and ``-inf`` otherwise, which matches the half-open cell convention of
:class:`~swarmtopo.grid.Grid`.

The score is accumulated in parallel over bands of grid rows: every cell is written by exactly
one band and its terms are added in sample order, so the result is bitwise identical for the
same input whatever the number of threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._bvn import _GL_N, _GL_W, _GL_X, _SQRT2PI, _TWOPI, ASYMPTOTIC_RHO, _bvnu, _clampz, _gl_index, _phid

__all__ = ["MIN_MASS", "P_CAP", "SERIES_RHO"]

#: Cap applied to a cell probability before ``-log1p(-p)`` in Eq. 2 (so p = 1 gives ~27.63).
P_CAP: float = 1.0 - 1e-12

MIN_MASS = 1e-9
"""Truncated Gaussians with less mass than this inside the grid are skipped (no information)."""

BAND_ROWS = 16  # grid rows per parallel work unit

SERIES_RHO: float = 0.925
"""Correlations ``|rho|`` below this use the tetrachoric series, from it up Genz's asymptotic form.

The series needs more terms as ``|rho|`` grows (453 just below 0.925); it stays faster than the
Gauss-Legendre rule up to here (about 1.5x at 0.92 on 16 x 50 blocks, 8x at 0.3)."""

_SERIES_TOL = 1e-17  # bound on the series' dropped tail, per cell
_CRAMER = 0.7515  # (2 k / sqrt(2 pi))^2, k = 1.086435: bound on a term's cell difference before rho^n / n

Arr = np.ndarray


def _terms(ar: float) -> int:
    """Smallest ``N`` with ``0.7515 ar^(N+1) / ((N+1)(1 - ar)) <= 1e-17``; 0 for ``ar == 0``."""
    if ar == 0.0:
        return 0
    n = 1
    t = ar
    while _CRAMER * t * ar / ((n + 1) * (1.0 - ar)) > _SERIES_TOL:
        n += 1
        t *= ar
    return n


_series_terms = njit(cache=True)(_terms)
_NMAX = _terms(SERIES_RHO)  # rows of the Hermite scratch arrays
_SQRT_INT = np.sqrt(np.arange(_NMAX + 1, dtype=np.float64))
_INV_SQRT_INT = np.concatenate([[0.0], 1.0 / _SQRT_INT[1:]])


@njit(cache=True)
def _hermite_diffs(z: Arr, n: int, N: int, h: Arr) -> None:
    """``h[k, t] = h_{k+1}(z[t+1]) - h_{k+1}(z[t])`` for ``k < N``, ``t < n - 1`` (see the module).

    ``h_1 = phi``, ``h_2 = z phi`` and ``h_{k+1} = (z h_k - sqrt(k-1) h_{k-1}) / sqrt(k)``: the
    normalised Hermite functions, a stable forward recurrence, run over all corners at once.
    `z` is clamped to ``[-40, 40]`` in place first (``|z| > 40``, infinite included, then gives
    exact zeros: ``phi(40)`` underflows); the caller reads no `z` after it.
    """
    if N == 0:
        return
    for t in range(n):
        z[t] = min(40.0, max(-40.0, z[t]))
        h[0, t] = math.exp(-0.5 * z[t] * z[t]) / _SQRT2PI
    if N > 1:
        for t in range(n):
            h[1, t] = z[t] * h[0, t]
    for k in range(2, N):
        b = _INV_SQRT_INT[k]
        a = _SQRT_INT[k - 1] * b
        for t in range(n):
            h[k, t] = z[t] * b * h[k - 1, t] - a * h[k - 2, t]
    for k in range(N):
        for t in range(n - 1):
            h[k, t] = h[k, t + 1] - h[k, t]


@njit(cache=True)
def _axis_range(m: float, s: float, edges: np.ndarray, S: float) -> tuple[int, int]:
    """Inclusive cell range ``(lo, hi)`` of the support along one axis; ``lo > hi`` if empty.

    For ``s > 0`` a cell ``i`` is in the support iff ``(edges[i+1] - m)/s > -S`` and
    ``(edges[i] - m)/s < S`` (the same standardisation as the kernel). For ``s == 0`` the support
    is the single cell with ``edges[i] <= m < edges[i+1]``.
    """
    n = edges.shape[0] - 1
    if s == 0.0:
        if m < edges[0] or m >= edges[n]:
            return 1, 0
        lo = 0
        hi = n  # invariant: edges[lo] <= m < edges[hi]
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if edges[mid] <= m:
                lo = mid
            else:
                hi = mid
        return lo, lo
    # lo: smallest i in [0, n) with (edges[i+1] - m)/s > -S  (n if none)
    a = 0
    b = n
    while a < b:
        mid = (a + b) // 2
        if (edges[mid + 1] - m) / s > -S:
            b = mid
        else:
            a = mid + 1
    lo = a
    # hi: largest i in [0, n) with (edges[i] - m)/s < S  (-1 if none)
    a = 0
    b = n
    while a < b:
        mid = (a + b) // 2
        if (edges[mid] - m) / s < S:
            a = mid + 1
        else:
            b = mid
    hi = a - 1
    return lo, hi


@njit(cache=True)
def _support_boxes(mx: Arr, my: Arr, sx: Arr, sy: Arr, xe: Arr, ye: Arr, S: float, boxes: Arr) -> None:
    """Fill ``boxes[k] = (iy0, iy1, ix0, ix1)`` (inclusive); empty boxes get ``(1, 0, 1, 0)``."""
    for k in range(mx.shape[0]):
        ix0, ix1 = _axis_range(mx[k], sx[k], xe, S)
        iy0, iy1 = _axis_range(my[k], sy[k], ye, S)
        if ix0 > ix1 or iy0 > iy1:
            boxes[k, 0] = 1
            boxes[k, 1] = 0
            boxes[k, 2] = 1
            boxes[k, 3] = 0
        else:
            boxes[k, 0] = iy0
            boxes[k, 1] = iy1
            boxes[k, 2] = ix0
            boxes[k, 3] = ix1


@njit(cache=True)
def _standardise(edges: Arr, i0: int, n: int, m: float, s: float, z: Arr, pz: Arr, qz: Arr) -> None:
    """``z[t] = (edges[i0+t] - m)/s`` for ``t < n``, with ``pz = Phi(z)`` and ``qz = Phi(-z)``."""
    for t in range(n):
        e = edges[i0 + t]
        if s == 0.0:
            zz = np.inf if e > m else -np.inf
        else:
            zz = _clampz((e - m) / s)
        z[t] = zz
        pz[t] = _phid(zz)
        qz[t] = _phid(-zz)


@njit(cache=True)
def _diff1d(z: Arr, pz: Arr, qz: Arr, n: int, d: Arr) -> None:
    """``d[t] = Phi(z[t+1]) - Phi(z[t])`` for ``t < n``, differencing in the accurate tail."""
    for t in range(n):
        if z[t] >= 0.0:
            d[t] = qz[t] - qz[t + 1]
        else:
            d[t] = pz[t + 1] - pz[t]


@njit(cache=True)
def _gauss_block(
    mx: float, my: float, sx: float, sy: float, rho: float, xe: Arr, ye: Arr, ix0: int, ix1: int, iy0: int,
    iy1: int, u: Arr, pu: Arr, qu: Arr, v: Arr, pv: Arr, qv: Arr, dx: Arr, dy: Arr, g0: Arr, g1: Arr, sn: Arr,
    inv: Arr, cw: Arr, hu: Arr, hv: Arr, blk: Arr, series_rho: float,
) -> None:
    """Rectangle probabilities of one Gaussian over cells ``iy0..iy1 x ix0..ix1`` into ``blk``.

    ``blk[i, j]`` is the probability of cell ``(iy0 + i, ix0 + j)``; the other arguments are
    scratch arrays of at least the needed length (corners: ``nc + 1`` and ``nr + 1``), and
    `series_rho` (at most :data:`SERIES_RHO`) the ``|rho|`` below which the series is summed.
    """
    nc = ix1 - ix0 + 1
    nr = iy1 - iy0 + 1
    _standardise(xe, ix0, nc + 1, mx, sx, u, pu, qu)
    _standardise(ye, iy0, nr + 1, my, sy, v, pv, qv)
    _diff1d(u, pu, qu, nc, dx)
    _diff1d(v, pv, qv, nr, dy)
    if rho == 0.0:
        for i in range(nr):
            for j in range(nc):
                blk[i, j] = dx[j] * dy[i]
        return
    ar = abs(rho)
    if ar < series_rho:
        # G as the tetrachoric series: sum_n rho^n / n  dh_n(v_i) dh_n(u_j)
        N = _series_terms(ar)
        _hermite_diffs(u, nc + 1, N, hu)
        _hermite_diffs(v, nr + 1, N, hv)
        for i in range(nr):
            for j in range(nc):
                blk[i, j] = dx[j] * dy[i]
        c = 1.0
        for k in range(N):
            c *= rho
            ck = c / (k + 1.0)
            for i in range(nr):
                b = ck * hv[k, i]
                for j in range(nc):
                    blk[i, j] += b * hu[k, j]
        for i in range(nr):
            for j in range(nc):
                blk[i, j] = min(1.0, max(0.0, blk[i, j]))
    elif ar < ASYMPTOTIC_RHO:
        # F(u, v) = Phi(u) Phi(v) + G(u, v),  G = asr/(2 pi) sum_j w_j exp((sn_j u v - hs)/(1 - sn_j^2))
        g = _gl_index(ar)
        lg = _GL_N[g]
        asr = math.asin(rho) / 2.0
        nn = 0
        for i in range(lg):
            for sgn in (-1.0, 1.0):
                s_ = math.sin(asr * (1.0 + sgn * _GL_X[g, i]))
                sn[nn] = s_
                inv[nn] = 1.0 / (1.0 - s_ * s_)
                cw[nn] = _GL_W[g, i] * asr / _TWOPI
                nn += 1
        for t in range(nr + 1):
            gc = g0 if t % 2 == 0 else g1
            vv = v[t]
            vfin = math.isfinite(vv)
            for j in range(nc + 1):
                uu = u[j]
                if vfin and math.isfinite(uu):
                    hk = uu * vv
                    hs = 0.5 * (uu * uu + vv * vv)
                    acc = 0.0
                    for q in range(nn):
                        acc += cw[q] * math.exp((sn[q] * hk - hs) * inv[q])
                    gc[j] = acc
                else:
                    gc[j] = 0.0
            if t > 0:
                gp = g1 if t % 2 == 0 else g0
                dyi = dy[t - 1]
                for j in range(nc):
                    p = dx[j] * dyi + ((gc[j + 1] - gc[j]) - (gp[j + 1] - gp[j]))
                    blk[t - 1, j] = min(1.0, max(0.0, p))
    else:
        for t in range(nr + 1):
            gc = g0 if t % 2 == 0 else g1
            vv = v[t]
            for j in range(nc + 1):
                gc[j] = _bvnu(-u[j], -vv, rho)
            if t > 0:
                gp = g1 if t % 2 == 0 else g0
                for j in range(nc):
                    p = (gc[j + 1] - gc[j]) - (gp[j + 1] - gp[j])
                    blk[t - 1, j] = min(1.0, max(0.0, p))


@njit(cache=True)
def _scratch(nc: int, nr: int) -> tuple[Arr, ...]:
    """Scratch arrays of :func:`_gauss_block` for blocks of up to `nr` x `nc` cells.

    ``(u, pu, qu, v, pv, qv, dx, dy, g0, g1, sn, inv, cw, hu, hv)``: corner coordinates and their
    normal CDFs along x (``nc + 1``) and y (``nr + 1``), 1-D cell differences, two rows of the
    correlated part, the Gauss-Legendre terms (at most 20 nodes) and the series' Hermite
    differences (at most ``_NMAX`` terms).
    """
    return (np.empty(nc + 1), np.empty(nc + 1), np.empty(nc + 1), np.empty(nr + 1), np.empty(nr + 1),
            np.empty(nr + 1), np.empty(nc), np.empty(nr), np.empty(nc + 1), np.empty(nc + 1), np.empty(20),
            np.empty(20), np.empty(20), np.empty((_NMAX, nc + 1)), np.empty((_NMAX, nr + 1)))


@njit(cache=True)
def _single_block(mx: float, my: float, sx: float, sy: float, rho: float, xe: Arr, ye: Arr, ix0: int, ix1: int,
                  iy0: int, iy1: int, series_rho: float) -> Arr:
    nc = ix1 - ix0 + 1
    nr = iy1 - iy0 + 1
    blk = np.zeros((nr, nc))
    u, pu, qu, v, pv, qv, dx, dy, g0, g1, sn, inv, cw, hu, hv = _scratch(nc, nr)
    _gauss_block(mx, my, sx, sy, rho, xe, ye, ix0, ix1, iy0, iy1, u, pu, qu, v, pv, qv, dx, dy, g0, g1, sn, inv, cw,
                 hu, hv, blk, series_rho)
    return blk


@njit(cache=True)
def _grid_mass(mx: Arr, my: Arr, sx: Arr, sy: Arr, rho: Arr, xe: Arr, ye: Arr, out: Arr) -> None:
    """Mass of each Gaussian inside the whole grid rectangle (exact, like a cell)."""
    box_x = np.array([xe[0], xe[-1]])
    box_y = np.array([ye[0], ye[-1]])
    for k in range(mx.shape[0]):
        out[k] = _single_block(mx[k], my[k], sx[k], sy[k], rho[k], box_x, box_y, 0, 0, 0, 0, SERIES_RHO)[0, 0]


@njit(parallel=True, cache=True)
def _tile_kernel(mx: Arr, my: Arr, sx: Arr, sy: Arr, rho: Arr, weight: Arr, boxes: Arr, group: Arr, xe: Arr,
                 ye: Arr, tiles: Arr, band_rows: int, nslots: int, series_rho: float) -> None:
    """Add the Eq. 2 terms of every sample ``k`` to ``tiles[group[k]]`` (in place), in sample order.

    Each cell probability is multiplied by the sample's ``weight`` (1, or the inverse of its mass
    inside the grid for truncated Gaussians; 0 skips the sample). One pass over the samples for all
    tiles; each tile cell gets its group's terms in sample order, so every tile is bitwise the score
    of its group's samples alone (the whole score is the one-tile case).

    Work is split into bands of ``band_rows`` grid rows, dealt round-robin to ``nslots`` slots;
    a band owns its rows, so the result does not depend on the number of slots or threads.
    `series_rho` is :func:`_gauss_block`'s.
    """
    ny = tiles.shape[1]
    nx = tiles.shape[2]
    K = mx.shape[0]
    nb = (ny + band_rows - 1) // band_rows
    for slot in prange(nslots):
        u, pu, qu, v, pv, qv, dx, dy, g0, g1, sn, inv, cw, hu, hv = _scratch(nx, band_rows)
        blk = np.empty((band_rows, nx))
        for b in range(slot, nb, nslots):
            r0 = b * band_rows
            r1 = min(ny, r0 + band_rows) - 1
            for k in range(K):
                if weight[k] == 0.0:
                    continue
                iy0 = max(boxes[k, 0], r0)
                iy1 = min(boxes[k, 1], r1)
                if iy0 > iy1:
                    continue
                ix0 = boxes[k, 2]
                ix1 = boxes[k, 3]
                _gauss_block(
                    mx[k], my[k], sx[k], sy[k], rho[k], xe, ye, ix0, ix1, iy0, iy1,
                    u, pu, qu, v, pv, qv, dx, dy, g0, g1, sn, inv, cw, hu, hv, blk, series_rho,
                )
                g = group[k]
                for i in range(iy1 - iy0 + 1):
                    for j in range(ix1 - ix0 + 1):
                        p = blk[i, j] * weight[k]
                        if p > 0.0:
                            if p > P_CAP:
                                p = P_CAP
                            tiles[g, iy0 + i, ix0 + j] += -math.log1p(-p)
