"""The outside-domain gate of a build: estimates far outside the known domain are refused.

An estimate whose mean lies outside the domain's box by more than :data:`OUTSIDE_SIGMAS`
standard deviations (of its own covariance, per axis) plus a rounding margin cannot come from a
robot inside the domain: the log belongs to another domain, another frame or another unit. Such
records put no mass on the map either (the probability map integrates each Gaussian over at most
6 standard deviations), so a build that kept them would be built from nonsense without a word.
:func:`check_outside` refuses them by default; ``clip_outside=True`` (``--clip-outside``)
keeps them, as earlier versions did, and returns a warning line with their count.
"""

from __future__ import annotations

import numpy as np

from ..domain import Domain
from ..errors import LogFormatError
from ..logs import RobotLog

__all__ = ["OUTSIDE_SIGMAS", "check_outside", "far_outside"]

#: Estimates farther than this many standard deviations outside the domain's box are refused.
OUTSIDE_SIGMAS = 6.0


def far_outside(log: RobotLog, domain: Domain, *, n_sigma: float = OUTSIDE_SIGMAS) -> np.ndarray:
    """(K,) bool: the records whose mean is more than `n_sigma` sigma outside the domain's box.

    Per axis, the distance of the mean from the box ``[x0, x0 + width] x [y0, y0 + height]``
    is compared with ``n_sigma * sqrt(var) + margin``, the margin being 1e-6 of the domain's
    size (rounding of coordinates written in decimal).

    Examples
    --------
    >>> log = RobotLog(np.zeros(2, int), np.array([0.0, 1.0]), np.array([[0.5, 0.5], [2.5, 0.5]]),
    ...                np.tile(np.eye(2) * 0.01, (2, 1, 1)))
    >>> far_outside(log, Domain("d", 2.0, 2.0)).tolist()  # 0.5 m outside with sigma 0.1 m
    [False, False]
    >>> far_outside(log, Domain("d", 1.0, 1.0)).tolist()  # 1.5 m outside
    [False, True]
    """
    x0, y0 = domain.origin
    margin = 1e-6 * max(1.0, domain.width, domain.height)
    out = np.zeros(len(log), dtype=bool)
    for axis, lo, hi in ((0, x0, x0 + domain.width), (1, y0, y0 + domain.height)):
        m = log.mean[:, axis]
        gap = np.maximum(lo - m, m - hi)
        out |= gap > n_sigma * np.sqrt(np.maximum(log.cov[:, axis, axis], 0.0)) + margin
    return out


def check_outside(log: RobotLog, domain: Domain, *, clip_outside: bool = False) -> tuple[str, ...]:
    """Refuse estimates far outside the domain, or (``clip_outside``) keep them with a warning.

    Returns
    -------
    tuple of str
        Empty when every estimate is within the tolerance; with ``clip_outside`` and some
        beyond it, one warning line with their count.

    Raises
    ------
    LogFormatError
        When some estimates are beyond the tolerance and ``clip_outside`` is False; the message
        gives their count, the first of them and how to build anyway.
    """
    bad = far_outside(log, domain)
    n = int(bad.sum())
    if n == 0:
        return ()
    x0, y0 = domain.origin
    box = f"[{x0:g}, {x0 + domain.width:g}] x [{y0:g}, {y0 + domain.height:g}] m"
    what = (f"{n} of {len(log)} position estimates lie more than {OUTSIDE_SIGMAS:g} sigma outside the domain "
            f"{domain.name!r} ({box})")
    if clip_outside:
        return (f"{what}; kept as given (--clip-outside)",)
    i = int(np.argmax(bad))
    raise LogFormatError(f"log: {what}, the first robot {int(log.robot[i])} at t = {log.t[i]:g} s at "
                         f"({log.mean[i, 0]:g}, {log.mean[i, 1]:g}) m; expected estimates inside the domain: check "
                         f"--domain and the log's frame, or pass --clip-outside (clip_outside=True) to build anyway")
