"""Path-segment records: the evidence of the path between two records, not of the records alone.

Eq. 2 puts one Gaussian at each record. A robot logs its estimate at fixed intervals (1 s in the
simulator), so a well-localised robot at 0.2 m/s leaves kernels of 1-2 cm standard deviation
20 cm apart: the score is a mesh of beads, and the gaps between the beads of one path look like
space no robot visited although the robot drove through them. :func:`path_segments` gives each
record the segment of path that led to it: for record ``b`` whose predecessor ``a`` (the same
robot's previous record) is at most `max_gap_s` older, the robot's position at a time drawn
uniformly between the two, with the estimate moving linearly from ``N(mu_a, Sigma_a)`` to
``N(mu_b, Sigma_b)`` (constant velocity between records), is the mixture
``N(mu_a + u d, (1 - u) Sigma_a + u Sigma_b)``, ``u ~ U(0, 1)``, ``d = mu_b - mu_a``; its mean
and covariance are exactly

    mu = (mu_a + mu_b) / 2,        Sigma = (Sigma_a + Sigma_b) / 2 + d d^T / 12,

and the segment record is the Gaussian with those two moments (``d d^T / 12`` is the covariance
of a uniform position along ``d``). A record without such a predecessor (a robot's first, or the
first after a gap) stays a point record. So every record gives one kernel, and a record that
arrives after its robot's last changes nothing before it (the incremental map appends it).
Nothing is fitted: the segment is the record interval itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import check_array, check_number

__all__ = ["PathSegments", "path_segments"]


@dataclass(frozen=True)
class PathSegments:
    """One record per input record: the segment that led to it, or the record itself.

    Attributes
    ----------
    mean : (K, 2) ndarray of float64
        Segment midpoints (a point record's own mean), metres.
    cov : (K, 2, 2) ndarray of float64
        Their covariances, m^2.
    robot : (K,) ndarray of int64
        The input's.
    t : (K,) ndarray of float64
        Midpoint times (a point record's own), seconds.
    joined : int
        Number of segment records.
    alone : int
        Number of point records (no predecessor within the gap).
    """

    mean: np.ndarray
    cov: np.ndarray
    robot: np.ndarray
    t: np.ndarray
    joined: int
    alone: int


def path_segments(means: np.ndarray, covs: np.ndarray, robot: np.ndarray, t: np.ndarray, *,
                  max_gap_s: float) -> PathSegments:
    """The path-segment records of a log (see the module docstring).

    Parameters
    ----------
    means : (K, 2) array_like of float
        Record means, metres, sorted by robot then time (as a :class:`~swarmtopo.logs.RobotLog`).
    covs : (K, 2, 2) array_like of float
        Record covariances, m^2.
    robot : (K,) array_like of int
    t : (K,) array_like of float
        Record times, seconds.
    max_gap_s : float, keyword-only
        Consecutive records of one robot at most this far apart in time (``> 0``) are joined.

    Returns
    -------
    PathSegments
        Record ``i`` of the output belongs to record ``i`` of the input.

    Examples
    --------
    The second of two records 0.2 m apart becomes a record in the middle whose variance along
    the path is ``0.2^2 / 12`` plus the records' own; the first stays a point:

    >>> m = np.array([[0.0, 0.0], [0.2, 0.0]])
    >>> c = np.tile(np.eye(2) * 1e-4, (2, 1, 1))
    >>> s = path_segments(m, c, np.array([0, 0]), np.array([0.0, 1.0]), max_gap_s=2.0)
    >>> s.mean.tolist(), round(float(s.cov[1, 0, 0]), 6), s.joined, s.alone
    ([[0.0, 0.0], [0.1, 0.0]], 0.003433, 1, 1)
    """
    m = check_array(means, "means", ndim=2, dtype="float64")
    k = m.shape[0]
    c = check_array(covs, "covs", shape=(k, 2, 2), dtype="float64")
    r = check_array(robot, "robot", shape=(k,), dtype="int64")
    tt = check_array(t, "t", shape=(k,), dtype="float64")
    gap = check_number(max_gap_s, "max_gap_s", low=0.0, low_open=True)
    b = np.flatnonzero((r[1:] == r[:-1]) & (tt[1:] - tt[:-1] <= gap)) + 1 if k > 1 else np.zeros(0, dtype=np.int64)
    a = b - 1
    out_mean = m.copy()
    out_cov = c.copy()
    out_t = tt.copy()
    d = m[b] - m[a]
    out_mean[b] = 0.5 * (m[a] + m[b])
    out_cov[b] = 0.5 * (c[a] + c[b]) + d[:, :, None] * d[:, None, :] / 12.0
    out_t[b] = 0.5 * (tt[a] + tt[b])
    return PathSegments(out_mean, out_cov, r.copy(), out_t, int(b.size), int(k - b.size))
