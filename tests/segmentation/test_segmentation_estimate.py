"""The best-estimate shapes of segment_features (``Segmentation.estimate``) against the keep-out shapes.

The reference is the true disc a synthetic map is made from: ``p_free = 1 - G * disc`` with a
Gaussian ``G`` of a known blur. The keep-out fit is told a blur twice the true one (as the
evidence build's path segments tell it ``2 sigma^2 + d^2 / 12``); the estimate is told the true
blur (``shape_sigma_m``, the records' own). The estimate must then be the nearer shape, inside
the keep-out shape.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import ndimage

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.segmentation import Segmentation, segment_features, segment_obstacles

H = 0.01  # metres per cell
BLUR = 3.0  # cells: the true blur of the synthetic maps


def disc(shape, cy, cx, r):
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (y - cy) ** 2 + (x - cx) ** 2 <= r * r


def hole(cell):
    return SimpleNamespace(birth=0.1, death_clipped=0.9, persistence=0.8, death_cell=cell, significant=True)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def build(truth, cells, *, told, shape_sigma_m):
    p = np.clip(1.0 - ndimage.gaussian_filter(truth.astype(float), BLUR, mode="nearest"), 0.0, 1.0)
    return segment_features(p, [hole(c) for c in cells], score=p, coverage=np.ones(p.shape),
                            sigma_eff_m=told * H, grid=Grid(H, (0.0, 0.0), p.shape), shape_sigma_m=shape_sigma_m)


@pytest.mark.parametrize("radius", [6, 10, 16])
def test_estimate_is_nearer_the_true_disc_and_inside_the_keep_out_shape(radius):
    truth = disc((70, 70), 35, 35, radius)
    seg = build(truth, [(35, 35)], told=2 * BLUR, shape_sigma_m=BLUR * H)
    keep, est = seg.labels == 1, seg.estimate == 1
    assert seg.n_obstacles == 1
    assert not (est & ~keep).any()  # within the keep-out shape, with its label
    assert set(np.unique(seg.estimate).tolist()) <= {0, 1}
    assert (seg.core == 1)[~est].sum() == 0  # the core is in both
    assert iou(est, truth) > iou(keep, truth)
    assert iou(est, truth) >= 0.85
    # the keep-out shape keeps a margin: it holds at least as much of the disc
    assert (keep & truth).sum() >= (est & truth).sum()
    assert keep.sum() > truth.sum()
    assert not seg.estimate.flags.writeable


def test_two_discs_keep_their_labels_in_the_estimate():
    truth = disc((60, 100), 30, 25, 9) | disc((60, 100), 30, 72, 12)
    seg = build(truth, [(30, 25), (30, 72)], told=2 * BLUR, shape_sigma_m=BLUR * H)
    assert seg.n_obstacles == 2
    for k in (1, 2):
        assert not ((seg.estimate == k) & (seg.labels != k)).any()
        comp = ndimage.label(truth)[0] == np.bincount(ndimage.label(truth)[0][seg.labels == k]).argmax()
        assert iou(seg.estimate == k, comp) > iou(seg.labels == k, comp)


def test_without_shape_sigma_the_estimate_is_the_keep_out_shape():
    truth = disc((50, 50), 25, 25, 8)
    seg = build(truth, [(25, 25)], told=BLUR, shape_sigma_m=None)
    assert seg.estimate is seg.labels
    thr = segment_obstacles(np.ones((4, 4)), alpha=0.5)
    assert thr.estimate is thr.labels
    plain = Segmentation(np.zeros((2, 2), np.int32), np.zeros((2, 2), np.int32), 0, 0.5)
    assert plain.estimate is plain.labels


def test_the_records_blur_equal_to_the_fits_gives_the_same_shape():
    """Told the same blur twice, the two fits differ at most by the rounding of the blur."""
    truth = disc((50, 50), 25, 25, 8)
    seg = build(truth, [(25, 25)], told=BLUR, shape_sigma_m=BLUR * H)
    assert np.array_equal(seg.estimate, seg.labels)


@pytest.mark.parametrize("bad", [0.0, -0.01, math.nan, math.inf, "0.1"])
def test_bad_shape_sigma_is_refused(bad):
    with pytest.raises(ParameterError, match="shape_sigma_m"):
        build(disc((30, 30), 15, 15, 5), [(15, 15)], told=BLUR, shape_sigma_m=bad)
