"""The standard bivariate normal CDF (Genz's double-precision Drezner-Wesolowsky method, numba).

The CDF is Genz's ``bvnu``: Gauss-Legendre with 6/12/20 nodes for ``|rho|`` below
0.3/0.75/0.925 and the asymptotic expansion for ``|rho| >= 0.925``, accurate to about 1e-15
absolute. ``|rho| == 1`` (rank-1 covariance) is handled. Standardised coordinates beyond +-40
are treated as +-inf (``Phi(-40)`` underflows to zero). The compiled pieces (:func:`_phid`,
:func:`_bvnu`, the Gauss-Legendre tables) are shared with the cell kernels of
:mod:`swarmtopo.probability._kernels`.

Examples
--------
>>> float(bivariate_normal_cdf(0.0, 0.0, 0.0))
0.25
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import ParameterError

__all__ = ["bivariate_normal_cdf"]

_ZCLAMP = 40.0  # |standardised coordinate| beyond which it is treated as infinite
#: ``|rho|`` from which Genz's ``bvnu`` takes its asymptotic expansion instead of Gauss-Legendre.
ASYMPTOTIC_RHO = 0.925

# Gauss-Legendre half-nodes and weights on [-1, 1] (Genz's constants), for n = 6, 12, 20.
_GL_X = np.array(
    [
        [0.9324695142031522, 0.6612093864662647, 0.2386191860831970] + [0.0] * 7,
        [0.9815606342467191, 0.9041172563704750, 0.7699026741943050,
         0.5873179542866171, 0.3678314989981802, 0.1252334085114692] + [0.0] * 4,
        [0.9931285991850949, 0.9639719272779138, 0.9122344282513259,
         0.8391169718222188, 0.7463319064601508, 0.6360536807265150,
         0.5108670019508271, 0.3737060887154196, 0.2277858511416451,
         0.07652652113349733],
    ],
    dtype=np.float64,
)
_GL_W = np.array(
    [
        [0.1713244923791705, 0.3607615730481384, 0.4679139345726904] + [0.0] * 7,
        [0.04717533638651177, 0.1069393259953183, 0.1600783285433464,
         0.2031674267230659, 0.2334925365383547, 0.2491470458134029] + [0.0] * 4,
        [0.01761400713915212, 0.04060142980038694, 0.06267204833410906,
         0.08327674157670475, 0.1019301198172404, 0.1181945319615184,
         0.1316886384491766, 0.1420961093183821, 0.1491729864726037,
         0.1527533871307259],
    ],
    dtype=np.float64,
)
_GL_N = np.array([3, 6, 10], dtype=np.int64)

_TWOPI = 2.0 * math.pi
_SQRT2PI = math.sqrt(2.0 * math.pi)
_INV_SQRT2 = 1.0 / math.sqrt(2.0)



@njit(cache=True)
def _phid(z: float) -> float:
    """Standard normal CDF, accurate in both tails (relative in the lower one)."""
    return 0.5 * math.erfc(-z * _INV_SQRT2)


@njit(cache=True)
def _gl_index(ar: float) -> int:
    if ar < 0.3:
        return 0
    if ar < 0.75:
        return 1
    return 2


@njit(cache=True)
def _bvnu(dh: float, dk: float, r: float) -> float:
    """``P(X > dh, Y > dk)`` for a standard bivariate normal with correlation `r`.

    Port of Alan Genz's ``bvnu`` (Drezner & Wesolowsky 1989, with Genz's double-precision
    modifications for ``|r|`` close to 1), about 1e-15 absolute accuracy.
    """
    inf = np.inf
    if dh == inf or dk == inf:
        return 0.0
    if dh == -inf:
        if dk == -inf:
            return 1.0
        return _phid(-dk)
    if dk == -inf:
        return _phid(-dh)
    ar = abs(r)
    g = _gl_index(ar)
    lg = _GL_N[g]
    h = dh
    k = dk
    hk = h * k
    bvn = 0.0
    if ar < ASYMPTOTIC_RHO:
        hs = (h * h + k * k) / 2.0
        asr = math.asin(r) / 2.0
        for i in range(lg):
            xi = _GL_X[g, i]
            wi = _GL_W[g, i]
            sn = math.sin(asr * (1.0 - xi))
            bvn += wi * math.exp((sn * hk - hs) / (1.0 - sn * sn))
            sn = math.sin(asr * (1.0 + xi))
            bvn += wi * math.exp((sn * hk - hs) / (1.0 - sn * sn))
        bvn = bvn * asr / _TWOPI + _phid(-h) * _phid(-k)
    else:
        if r < 0.0:
            k = -k
            hk = -hk
        if ar < 1.0:
            as_ = (1.0 - ar) * (1.0 + ar)
            a = math.sqrt(as_)
            bs = (h - k) * (h - k)
            asr = -(bs / as_ + hk) / 2.0
            c = (4.0 - hk) / 8.0
            d = (12.0 - hk) / 80.0
            if asr > -100.0:
                bvn = a * math.exp(asr) * (1.0 - c * (bs - as_) * (1.0 - d * bs) / 3.0 + c * d * as_ * as_)
            if hk > -100.0:
                b = math.sqrt(bs)
                sp = _SQRT2PI * _phid(-b / a)
                bvn -= math.exp(-hk / 2.0) * sp * b * (1.0 - c * bs * (1.0 - d * bs) / 3.0)
            a = a / 2.0
            tot = 0.0
            for i in range(lg):
                wi = _GL_W[g, i]
                for sgn in (-1.0, 1.0):
                    xa = a * (1.0 + sgn * _GL_X[g, i])
                    xs = xa * xa
                    asr = -(bs / xs + hk) / 2.0
                    if asr > -100.0:
                        sp = 1.0 + c * xs * (1.0 + 5.0 * d * xs)
                        rs = math.sqrt(1.0 - xs)
                        ep = math.exp(-(hk / 2.0) * xs / ((1.0 + rs) * (1.0 + rs))) / rs
                        tot += wi * math.exp(asr) * (sp - ep)
            bvn = (a * tot - bvn) / _TWOPI
        if r > 0.0:
            bvn += _phid(-max(h, k))
        elif h >= k:
            bvn = -bvn
        else:
            if h < 0.0:
                L = _phid(k) - _phid(h)
            else:
                L = _phid(-h) - _phid(-k)
            bvn = L - bvn
    return max(0.0, min(1.0, bvn))


@njit(cache=True)
def _clampz(z: float) -> float:
    if z > _ZCLAMP:
        return np.inf
    if z < -_ZCLAMP:
        return -np.inf
    return z


@njit(cache=True)
def _bvn_lower(u: float, v: float, r: float) -> float:
    """``P(U < u, V < v)`` for a standard bivariate normal with correlation `r`."""
    return _bvnu(-_clampz(u), -_clampz(v), r)


@njit(cache=True)
def _bvn_lower_vec(u: np.ndarray, v: np.ndarray, r: np.ndarray, out: np.ndarray) -> None:
    for i in range(u.shape[0]):
        out[i] = _bvn_lower(u[i], v[i], r[i])


def bivariate_normal_cdf(u: np.ndarray | float, v: np.ndarray | float, rho: np.ndarray | float) -> np.ndarray:
    """Standard bivariate normal CDF ``P(U < u, V < v)`` with correlation `rho` (broadcast).

    Parameters
    ----------
    u, v : array_like of float
        Standardised upper limits (``+-inf`` allowed).
    rho : array_like of float
        Correlation coefficients in ``[-1, 1]``.

    Returns
    -------
    numpy.ndarray of float64
        The CDF values, with the broadcast shape of the inputs (about 1e-15 absolute accuracy).

    Raises
    ------
    ParameterError
        For NaN limits or a correlation outside ``[-1, 1]``.
    """
    uu, vv, rr = np.broadcast_arrays(
        np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64), np.asarray(rho, dtype=np.float64)
    )
    for name, a in (("u", uu), ("v", vv)):
        if np.isnan(a).any():
            raise ParameterError(f"{name}: expected numbers or +-inf, got {int(np.isnan(a).sum())} NaN")
    bad = ~(np.isfinite(rr) & (np.abs(rr) <= 1.0))
    if bad.any():
        raise ParameterError(f"rho: expected correlations in [-1, 1], got {rr[bad].ravel()[0]!r} "
                             f"({int(bad.sum())} of {rr.size} invalid)")
    shape = uu.shape
    out = np.empty(uu.size, dtype=np.float64)
    _bvn_lower_vec(
        np.ascontiguousarray(uu).ravel(), np.ascontiguousarray(vv).ravel(), np.ascontiguousarray(rr).ravel(), out
    )
    return out.reshape(shape)
