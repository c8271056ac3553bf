"""Path-segment records: their moments, which records they join, and the beads they fill.

References: the moments of the uniform mixture by quadrature (``scipy.integrate.quad`` of the
interpolated means and covariances over the segment), and the Eq. 2 score of the same path
sampled densely (many point records along it) for the gaps between beads.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.pipeline import BuildParams
from swarmtopo.probability import ProbabilityParams, occupancy_score, path_segments


def _spd(rng):
    a = rng.normal(size=(2, 2)) * 0.05
    return a @ a.T + np.eye(2) * 1e-4


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_a_segment_has_the_moments_of_the_uniform_mixture(seed):
    rng = np.random.default_rng(seed)
    ma, mb = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
    ca, cb = _spd(rng), _spd(rng)
    s = path_segments(np.array([ma, mb]), np.array([ca, cb]), np.array([4, 4]), np.array([0.0, 1.0]), max_gap_s=1.5)
    mean = np.array([integrate.quad(lambda u, i=i: ma[i] + u * (mb[i] - ma[i]), 0, 1)[0] for i in range(2)])

    def second(u, i, j):
        mu = ma + u * (mb - ma)
        return ((1 - u) * ca + u * cb)[i, j] + (mu[i] - mean[i]) * (mu[j] - mean[j])

    cov = np.array([[integrate.quad(second, 0, 1, args=(i, j))[0] for j in range(2)] for i in range(2)])
    assert s.joined == 1 and s.alone == 1
    np.testing.assert_allclose(s.mean[1], mean, atol=1e-12)
    np.testing.assert_allclose(s.cov[1], cov, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(s.cov[1]) > 0)
    np.testing.assert_array_equal(s.cov[0], ca)


def test_a_record_takes_the_segment_from_its_predecessor_within_the_gap():
    m = np.arange(14, dtype=float).reshape(7, 2)
    c = np.tile(np.eye(2) * 1e-3, (7, 1, 1))
    robot = np.array([0, 0, 0, 1, 1, 2, 2])
    t = np.array([0.0, 1.0, 5.0, 0.0, 1.0, 0.0, 3.0])
    s = path_segments(m, c, robot, t, max_gap_s=2.0)
    # segments lead to records 1 (from 0) and 4 (from 3); 0, 3 and 5 are first, 2 and 6 follow a gap
    assert (s.joined, s.alone) == (2, 5)
    assert s.robot.tolist() == robot.tolist()
    np.testing.assert_allclose(s.mean, [m[0], (m[0] + m[1]) / 2, m[2], m[3], (m[3] + m[4]) / 2, m[5], m[6]])
    np.testing.assert_allclose(s.t, [0.0, 0.5, 5.0, 0.0, 0.5, 0.0, 3.0])
    np.testing.assert_array_equal(s.cov[[0, 2, 3, 5, 6]], c[[0, 2, 3, 5, 6]])
    with pytest.raises(ParameterError, match="max_gap_s"):
        path_segments(m, c, robot, t, max_gap_s=0.0)


def test_segments_fill_the_gaps_between_beads_as_a_dense_path_does():
    grid = Grid(0.01, (0.0, 0.0), (40, 200))
    x = np.arange(0.1, 1.95, 0.2)  # records 0.2 m apart along y = 0.2, 1 cm kernels
    m = np.column_stack([x, np.full(x.size, 0.2)])
    c = np.tile(np.eye(2) * 1e-4, (x.size, 1, 1))
    s = path_segments(m, c, np.zeros(x.size, dtype=np.int64), np.arange(x.size, dtype=float), max_gap_s=1.5)
    xs = np.linspace(x[0], x[-1], 2000)  # the path itself, sampled densely
    dense = np.column_stack([xs, np.full(xs.size, 0.2)])
    row = 20  # the path's row; columns from the second record (the first stays a point) to the last
    cols = slice(int(round(x[1] / 0.01)), int(round(x[-1] / 0.01)) - 1)

    def profile(means, covs):
        score = occupancy_score(means, covs, grid)[row, cols]
        return score / score.mean()

    beads = profile(m, c)
    seg = profile(s.mean, s.cov)
    path = profile(dense, np.tile(np.eye(2) * 1e-4, (xs.size, 1, 1)))
    assert beads.min() < 0.01  # points 0.2 m apart with 1 cm kernels leave gaps
    assert seg.min() > 0.4 and np.abs(seg - path).max() < 0.6  # the segments follow the path
    assert np.abs(seg - path).mean() < 0.5 * np.abs(beads - path).mean()


def test_the_kernel_is_checked_and_the_paper_score_keeps_its_points():
    assert ProbabilityParams().kernel is None
    assert BuildParams().kernel == "segment" and BuildParams(score="paper").kernel == "point"
    assert BuildParams(probability=ProbabilityParams(kernel="point")).kernel == "point"
    with pytest.raises(ParameterError, match="kernel"):
        ProbabilityParams(kernel="line")
    with pytest.raises(ParameterError, match="segment_max_gap_s"):
        ProbabilityParams(segment_max_gap_s=-1.0)
    with pytest.raises(ParameterError, match="kernel: the paper's score"):
        BuildParams(score="paper", probability=ProbabilityParams(kernel="segment"))
