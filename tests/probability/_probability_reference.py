"""Independent references for the probability tests: scipy quadrature and ndtr."""

from __future__ import annotations

import math
import warnings

from scipy.integrate import IntegrationWarning, quad
from scipy.special import ndtr


def dphi(lo: float, hi: float) -> float:
    """Phi(hi) - Phi(lo), differenced in the accurate tail."""
    if lo >= 0.0:
        return float(ndtr(-lo) - ndtr(-hi))
    return float(ndtr(hi) - ndtr(lo))


def ref_rect(mx, my, sx, sy, rho, x0, x1, y0, y1) -> float:
    """P(x0 <= X < x1, y0 <= Y < y1) by 1-D adaptive quadrature of the conditional form."""
    a0, a1 = (x0 - mx) / sx, (x1 - mx) / sx
    b0, b1 = (y0 - my) / sy, (y1 - my) / sy
    if rho == 0.0:
        return dphi(a0, a1) * dphi(b0, b1)
    s = math.sqrt((1.0 - rho) * (1.0 + rho))
    lo, hi = max(a0, -40.0), min(a1, 40.0)
    if lo >= hi:
        return 0.0

    def f(t: float) -> float:
        return math.exp(-0.5 * t * t) / math.sqrt(2.0 * math.pi) * dphi((b0 - rho * t) / s, (b1 - rho * t) / s)

    kinks = (b0 / rho, b1 / rho) if abs(rho) > 1e-12 else ()  # where the inner CDF difference bends
    pts = [p for p in (0.0, *kinks) if lo < p < hi]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return quad(f, lo, hi, epsabs=1e-15, epsrel=1e-13, limit=400, points=pts or None)[0]
