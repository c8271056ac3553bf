"""Duality: at alpha_opt the interior low-probability components are the H1 arrows."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from swarmtopo.segmentation import segment_obstacles
from swarmtopo.topology import cell_values, persistent_homology

LEVELS = [0.0, 0.05, 0.0999, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95, 1.0]


def bumps(n: int, centres, *, noise: float, seed: int, wall: bool = False) -> np.ndarray:
    """Smooth p_free: Gaussian obstacle bumps (and optionally a dark wall strip) plus noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:n, 0:n] / n
    occ = np.zeros((n, n))
    for cx, cy, r in centres:
        occ += 2.0 * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * r**2))
    if wall:
        occ += 2.0 * np.exp(-x / 0.03)
    free = 0.97 * (1.0 - np.clip(occ, 0.0, 1.0))
    smooth = ndimage.gaussian_filter(rng.standard_normal((n, n)), 2.0)
    smooth /= smooth.std()
    return np.clip(free + noise * (0.5 * rng.standard_normal((n, n)) + 0.5 * smooth), 0.0, 1.0)


def check_segmentation_duality(p: np.ndarray, backend: str = "cripser"):
    bc = persistent_homology(p, backend=backend)
    seg = segment_obstacles(p, alpha=bc.alpha_opt, n_obstacles=bc.n_obstacles)  # raises on mismatch
    seg_d = segment_obstacles(p, delta=bc.delta_opt, n_obstacles=bc.n_obstacles)
    np.testing.assert_array_equal(seg.labels, seg_d.labels)
    np.testing.assert_array_equal(seg.labels != 0, cell_values(p) > bc.delta_opt)
    assert seg.n_obstacles == bc.n_obstacles
    assert seg.alpha == bc.alpha_opt
    return bc, seg


CASES = [
    (80, [(0.3, 0.3, 0.05), (0.7, 0.3, 0.06), (0.5, 0.72, 0.07)], 3, False),
    (96, [(0.25, 0.5, 0.05), (0.75, 0.5, 0.05)], 2, True),
    (64, [(0.5, 0.5, 0.08)], 1, False),
    (72, [], 0, True),
]


@pytest.mark.parametrize("n, centres, n_expected, wall", CASES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bump_maps_with_noise(n, centres, n_expected, wall, seed):
    p = bumps(n, centres, noise=0.01, seed=seed, wall=wall)
    bc, seg = check_segmentation_duality(p)
    assert bc.n_obstacles == n_expected and bc.n_components == 1
    # every Gaussian centre lies in its own obstacle
    ids = {int(seg.labels[int(cy * n), int(cx * n)]) for cx, cy, _ in centres}
    assert ids == set(range(1, n_expected + 1))
    if wall:
        assert np.all(seg.labels[:, 0] == -1)


@pytest.mark.parametrize("seed", range(4))
def test_heavy_noise_still_dual(seed):
    """Noise creates spurious features; whatever the count, segmentation and barcode agree."""
    p = bumps(60, [(0.3, 0.4, 0.06), (0.7, 0.6, 0.05)], noise=0.08, seed=seed, wall=True)
    check_segmentation_duality(p)
    check_segmentation_duality(p, backend="gudhi")


@settings(max_examples=100, deadline=None)
@given(
    arrays(
        np.float64,
        st.tuples(st.integers(1, 12), st.integers(1, 12)),
        elements=st.one_of(st.sampled_from(LEVELS), st.floats(0.0, 1.0)),
    )
)
def test_hypothesis_duality(p):
    check_segmentation_duality(p)
