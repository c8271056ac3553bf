"""The parallel feature transform (swarmtopo._edt) against scipy's distance_transform_edt.

scipy is the independent reference: indices (which of several equally near zero cells, too),
their dtype and the distances must be identical, for any thread count.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy import ndimage

from swarmtopo._edt import distance_and_feature_transform, feature_transform
from swarmtopo.errors import ParameterError


def assert_same_as_scipy(mask: np.ndarray) -> None:
    """Indices and distances of both functions equal scipy's, dtypes and shapes included."""
    ref_d, ref_i = ndimage.distance_transform_edt(mask, return_indices=True)
    ind = feature_transform(mask)
    assert ind.dtype == ref_i.dtype and ind.shape == ref_i.shape
    assert np.array_equal(ind, ref_i)
    dist, ind2 = distance_and_feature_transform(mask)
    assert dist.dtype == ref_d.dtype and dist.shape == ref_d.shape
    assert np.array_equal(dist, ref_d)
    assert np.array_equal(ind2, ref_i)


def tie_patterns() -> dict[str, np.ndarray]:
    """Masks full of equidistant zero cells (nonzero: not a feature)."""
    yy, xx = np.mgrid[:41, :37]
    out = {
        "checkerboard": (yy + xx) % 2 == 0,
        "checkerboard_3": ((yy // 3) + (xx // 3)) % 2 == 0,
        "lattice_5": ~((yy % 5 == 0) & (xx % 5 == 0)),
        "lattice_7x4": ~((yy % 7 == 0) & (xx % 4 == 0)),
        "corners": np.ones((41, 37), bool),
        "diagonal": yy != xx,
        "antidiagonal": yy + xx != 40,
        "cross": (yy != 20) & (xx != 18),
        "ring": np.abs(np.hypot(yy - 20, xx - 18) - 12) > 0.5,
        "all_zero": np.zeros((41, 37), bool),
        "no_zero": np.ones((41, 37), bool),
        "centre": (yy != 20) | (xx != 18),
        "corner": (yy != 0) | (xx != 0),
        "square_ring": ~(((np.abs(yy - 20) == 10) & (np.abs(xx - 18) <= 10))
                         | ((np.abs(xx - 18) == 10) & (np.abs(yy - 20) <= 10))),
    }
    out["corners"][[0, 0, -1, -1], [0, -1, 0, -1]] = False
    return out


@pytest.mark.parametrize("name", sorted(tie_patterns()))
def test_tie_patterns_match_scipy(name: str) -> None:
    mask = tie_patterns()[name]
    assert_same_as_scipy(mask)
    assert_same_as_scipy(mask.T)
    assert_same_as_scipy(mask[::-1, ::-1])


@pytest.mark.parametrize("shape", [(1, 1), (1, 2), (1, 17), (17, 1), (2, 1), (1, 300), (300, 1), (2, 2), (3, 130)])
def test_thin_grids_match_scipy(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(sum(shape))
    for p in (0.0, 0.3, 0.7, 0.95, 1.0):
        assert_same_as_scipy(rng.random(shape) < p)


def test_empty_grid_matches_scipy() -> None:
    for shape in ((0, 4), (4, 0), (0, 0)):
        assert_same_as_scipy(np.ones(shape, bool))


def test_random_masks_match_scipy() -> None:
    rng = np.random.default_rng(7)
    for _ in range(300):
        ny, nx = (int(v) for v in rng.integers(1, 60, 2))
        p = float(rng.choice([0.0, 0.02, 0.2, 0.5, 0.8, 0.97, 0.995, 1.0]))
        assert_same_as_scipy(rng.random((ny, nx)) < p)


def test_sparse_large_mask_matches_scipy() -> None:
    rng = np.random.default_rng(3)
    mask = np.ones((300, 257), bool)
    mask[rng.integers(0, 300, 12), rng.integers(0, 257, 12)] = False
    assert_same_as_scipy(mask)
    mask[:, 200:] = True  # columns without any zero cell
    assert_same_as_scipy(mask)


@settings(deadline=None, max_examples=200)
@given(hnp.arrays(np.bool_, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=24)))
def test_any_mask_matches_scipy(mask: np.ndarray) -> None:
    assert_same_as_scipy(mask)


@settings(deadline=None, max_examples=60)
@given(st.integers(1, 30), st.integers(1, 30), st.integers(0, 2**32 - 1), st.floats(0.5, 1.0))
def test_sparse_random_masks_match_scipy(ny: int, nx: int, seed: int, p: float) -> None:
    assert_same_as_scipy(np.random.default_rng(seed).random((ny, nx)) < p)


def test_input_kinds() -> None:
    rng = np.random.default_rng(5)
    ints = rng.integers(-2, 3, (23, 31)) * (rng.random((23, 31)) < 0.9)
    assert_same_as_scipy(ints)  # int: nonzero (negative too) is not a feature
    assert_same_as_scipy(ints.astype(np.float32))
    big = rng.random((40, 50)) < 0.9
    assert_same_as_scipy(big[::2, 1::3])  # non-contiguous views
    assert_same_as_scipy(np.asfortranarray(big))
    assert_same_as_scipy(big.T)
    assert np.array_equal(feature_transform(big.tolist()), feature_transform(big))  # array_like


def test_thread_count_does_not_matter() -> None:
    rng = np.random.default_rng(11)
    masks = [rng.random((257, 301)) < 0.995, tie_patterns()["lattice_5"], rng.random((3, 1000)) < 0.9]
    nt = numba.get_num_threads()
    try:
        results = []
        for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS), nt}):  # type: ignore[attr-defined]
            numba.set_num_threads(threads)
            results.append([distance_and_feature_transform(m) for m in masks])
    finally:
        numba.set_num_threads(nt)
    for other in results[1:]:
        for (d0, i0), (d1, i1) in zip(results[0], other):
            assert np.array_equal(d0, d1) and np.array_equal(i0, i1)


@pytest.mark.parametrize("bad", [np.ones(5, bool), np.ones((2, 3, 4), bool), np.bool_(True)])
def test_non_2d_is_refused(bad: np.ndarray) -> None:
    with pytest.raises(ParameterError, match=r"mask: expected a 2-D array"):
        feature_transform(bad)
    with pytest.raises(ParameterError, match=r"mask: expected a 2-D array"):
        distance_and_feature_transform(bad)
