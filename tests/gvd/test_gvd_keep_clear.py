"""keep_clear: the AGVD cells whose clearance lower bound is positive, against scipy's distance transform."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.gvd import keep_clear, wave_propagation
from swarmtopo.segmentation import segment_occupancy

H = 0.05


def _agvd(seed):
    rng = np.random.default_rng(seed)
    occ = np.zeros((40, 50), bool)
    for _ in range(4):
        y, x = rng.integers(5, 35), rng.integers(5, 45)
        occ[y:y + rng.integers(2, 6), x:x + rng.integers(2, 6)] = True
    seg = segment_occupancy(occ)
    return wave_propagation(seg.labels, seg.boundary, Grid(H, (0.0, 0.0), occ.shape)), occ


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 0.4))
def test_kept_cells_are_those_whose_distance_to_the_nearest_blocked_cell_clears_the_margin(seed, margin):
    agvd, occ = _agvd(seed)
    # the nearest site: an obstacle cell or the virtual frame just outside the grid
    dist = ndimage.distance_transform_edt(~np.pad(occ, 1, constant_values=True))[1:-1, 1:-1] * H
    kept = keep_clear(agvd, margin)
    expected = agvd.mask & (dist - H / 2 > margin) if margin > 0 else agvd.mask
    np.testing.assert_array_equal(kept.mask, expected)
    assert margin == 0 or not kept.mask.flags.writeable
    np.testing.assert_array_equal(kept.distance, agvd.distance)


def test_a_zero_margin_keeps_the_agvd_and_a_wide_one_empties_it():
    agvd, _ = _agvd(1)
    assert keep_clear(agvd, 0.0) is agvd
    assert agvd.mask.any() and not keep_clear(agvd, 10.0).mask.any()


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_keep_clear_refuses_a_bad_margin(bad):
    agvd, _ = _agvd(1)
    with pytest.raises(ParameterError, match="margin_m"):
        keep_clear(agvd, bad)
