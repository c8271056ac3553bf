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


def test_a_serpentine_corridor_is_followed_to_its_end():
    # one 4-connected corridor winding through the whole grid (rows joined at alternate ends),
    # beside a column it never touches: the fill takes every cell of the corridor and no other
    n = 41
    values = np.zeros((n, n))
    values[0:n:2, 1:n - 2] = 1.0  # 21 rows of n - 3 cells
    for r in range(0, n - 2, 2):
        values[r + 1, n - 3 if (r // 2) % 2 == 0 else 1] = 1.0  # 20 joints
    values[:, n - 1] = 1.0  # the separate column (column n - 2 stays zero)
    got = _component_at(values, 0.5, (0, 1))
    labels, count = ndimage.label(values > 0.5, structure=CROSS)
    assert count == 2
    assert np.array_equal(got, labels == labels[0, 1])
    assert int(got.sum()) == 21 * (n - 3) + 20 and not got[:, n - 1].any()
