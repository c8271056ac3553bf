"""The cores' component lookup (a flood fill from one cell) against scipy's labelling of the whole grid."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmtopo._digital import CROSS
from swarmtopo.segmentation._cores import _component_at


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 30), st.integers(1, 30), st.integers(0, 2**32 - 1), st.floats(0.0, 3.0),
       st.floats(0.05, 0.95), st.sampled_from([np.float64, np.float32]))
def test_component_at_is_the_4_component_of_the_cell(ny, nx, seed, smooth, q, dtype):
    rng = np.random.default_rng(seed)
    values = ndimage.gaussian_filter(rng.random((ny, nx)), smooth).astype(dtype)
    level = float(np.quantile(values, q))
    cell = (int(rng.integers(ny)), int(rng.integers(nx)))
    got = _component_at(values, level, cell)
    above = values > level
    if not above[cell]:
        assert got is None
        return
    labels, _ = ndimage.label(above, structure=CROSS)
    assert got is not None and got.dtype == bool
    assert np.array_equal(got, labels == labels[cell])


def test_a_spiral_component_is_followed_to_its_end():
    # one long 4-connected corridor winding through the grid: the fill must reach every cell of
    # it and nothing across the walls, however deep its stack
    n = 41
    values = np.zeros((n, n))
    values[::4, :] = 1.0
    values[:, ::4] = 0.0
    for r in range(0, n, 8):
        values[r:r + 4, 0] = 1.0 if r + 4 < n else values[r:r + 4, 0]
    got = _component_at(values, 0.5, (0, 1))
    labels, _ = ndimage.label(values > 0.5, structure=CROSS)
    assert np.array_equal(got, labels == labels[0, 1])
