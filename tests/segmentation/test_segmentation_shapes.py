"""Obstacle segmentation on constructed grids: labels, ordering, walls, boundaries, validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from swarmtopo.errors import ParameterError, TopologyError
from swarmtopo.segmentation import Segmentation, obstacle_boundary, segment_obstacles, segment_occupancy
from swarmtopo.topology import persistent_homology

CROSS = ndimage.generate_binary_structure(2, 1)


def disc(shape, cy, cx, r):
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (y - cy) ** 2 + (x - cx) ** 2 <= r**2


def expected_boundary(mask):
    return mask & ~ndimage.binary_erosion(mask, structure=CROSS, border_value=0)


def check_boundary(seg: Segmentation, mask: np.ndarray) -> None:
    b = expected_boundary(mask)
    np.testing.assert_array_equal(seg.boundary != 0, b)
    np.testing.assert_array_equal(seg.boundary[b], seg.labels[b])


def p_of(occupied: np.ndarray) -> np.ndarray:
    return np.where(occupied, 0.0, 1.0)


def test_single_disc():
    occ = disc((40, 50), 20, 25, 7)
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 1 and seg.alpha == 0.5
    np.testing.assert_array_equal(seg.labels, occ.astype(np.int32))
    assert seg.labels.dtype == np.int32 and seg.boundary.dtype == np.int32
    check_boundary(seg, occ)
    assert seg.shape == (40, 50)
    cells = seg.boundary_cells(1)
    assert cells.shape[1] == 2 and np.all(seg.boundary[cells[:, 0], cells[:, 1]] == 1)
    np.testing.assert_array_equal(seg.obstacle(1), occ)
    np.testing.assert_array_equal(seg.obstacle_cells, occ)


def test_disc_and_rectangle_ordered_by_lowest_flat_index():
    occ = np.zeros((40, 40), bool)
    occ[25:35, 5:15] = True  # rectangle: higher rows
    occ |= disc(occ.shape, 10, 30, 5)  # disc: first cell at row 5
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 2
    assert np.all(seg.labels[occ & (np.arange(40)[:, None] < 20)] == 1)
    assert np.all(seg.labels[25:35, 5:15] == 2)
    check_boundary(seg, occ)


def test_labels_follow_first_raster_appearance():
    rng = np.random.default_rng(0)
    occ = rng.random((30, 30)) < 0.35
    seg = segment_occupancy(occ)
    order = []
    for v in seg.labels.ravel():
        if v > 0 and v not in order:
            order.append(v)
    assert order == list(range(1, seg.n_obstacles + 1))
    check_boundary(seg, occ)


def test_wall_attached_components_are_minus_one():
    occ = np.zeros((30, 40), bool)
    occ[0:8, 10:20] = True  # touches the bottom edge
    occ[10:20, 35:40] = True  # touches the right edge
    occ[12:18, 15:22] = True  # interior
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 1
    assert np.all(seg.labels[0:8, 10:20] == -1) and np.all(seg.labels[10:20, 35:40] == -1)
    assert np.all(seg.labels[12:18, 15:22] == 1)
    check_boundary(seg, occ)
    assert set(np.unique(seg.boundary).tolist()) == {-1, 0, 1}
    # wall cells on the grid edge are boundary cells (outside the grid is not obstacle)
    assert seg.boundary[0, 15] == -1 and seg.boundary[15, 39] == -1
    assert seg.boundary[3, 15] == 0
    assert seg.boundary_cells(-1).shape[0] == int(np.count_nonzero(seg.boundary == -1))


def test_diagonal_touching_obstacles_are_separate():
    occ = np.zeros((20, 20), bool)
    occ[4:9, 4:9] = True
    occ[9:14, 9:14] = True  # shares only the corner (8,8)-(9,9)
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 2
    assert seg.labels[8, 8] == 1 and seg.labels[9, 9] == 2
    check_boundary(seg, occ)
    bc = persistent_homology(p_of(occ))  # free space squeezes through the corner (8-conn)
    assert bc.n_obstacles == 2 and bc.n_components == 1


def test_nested_rings():
    n = 41
    c = n // 2
    outer = disc((n, n), c, c, 15) & ~disc((n, n), c, c, 12)
    inner = disc((n, n), c, c, 5)
    inner_ring_hole = disc((n, n), c, c, 2)
    occ = outer | (inner & ~inner_ring_hole)
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 2
    assert np.all(seg.labels[outer] == 1) and np.all(seg.labels[inner & ~inner_ring_hole] == 2)
    assert np.all(seg.labels[inner_ring_hole] == 0)
    check_boundary(seg, occ)
    bc = persistent_homology(p_of(occ))
    assert bc.n_obstacles == 2 and bc.n_components == 3
    seg2 = segment_obstacles(p_of(occ), alpha=bc.alpha_opt, n_obstacles=bc.n_obstacles)
    np.testing.assert_array_equal(seg2.labels, seg.labels)


def test_obstacle_with_pocket():
    occ = np.zeros((20, 20), bool)
    occ[5:15, 5:15] = True
    occ[8:12, 8:12] = False  # free pocket inside the obstacle
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 1
    check_boundary(seg, occ)
    assert seg.boundary[8, 7] == 1 and seg.boundary[6, 6] == 0


def test_all_free_all_occupied_and_tiny():
    seg = segment_occupancy(np.zeros((5, 6), bool))
    assert seg.n_obstacles == 0 and not seg.labels.any() and not seg.boundary.any()
    occ = np.ones((5, 6), bool)
    seg = segment_occupancy(occ)
    assert seg.n_obstacles == 0 and np.all(seg.labels == -1)
    check_boundary(seg, occ)
    assert seg.boundary[2, 2] == 0 and seg.boundary[0, 0] == -1
    seg = segment_occupancy(np.ones((1, 1), bool))
    assert seg.labels.tolist() == [[-1]] and seg.boundary.tolist() == [[-1]]


def test_threshold_is_strict_and_uses_same_array():
    p = np.array([[1.0, 1.0, 1.0, 1.0, 1.0], [1.0, 0.3, 0.4, 0.5, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]])
    seg = segment_obstacles(p, alpha=0.4)  # p < 0.4 only
    assert seg.labels[1].tolist() == [0, 1, 0, 0, 0]
    seg = segment_obstacles(p, delta=1.0 - 0.4)  # 1 - p > 1 - 0.4, the same cells
    assert seg.labels[1].tolist() == [0, 1, 0, 0, 0]
    assert segment_obstacles(p, alpha=0.5).labels[1].tolist() == [0, 1, 1, 0, 0]
    assert segment_obstacles(p, alpha=1.0).labels[1].tolist() == [0, 1, 1, 1, 0]
    assert segment_obstacles(p, alpha=0.0).n_obstacles == 0


def test_n_obstacles_mismatch_raises():
    occ = np.zeros((20, 20), bool)
    occ[5:10, 5:10] = True
    with pytest.raises(TopologyError, match="1 interior .* 2 H1 arrow"):
        segment_obstacles(p_of(occ), alpha=0.5, n_obstacles=2)
    assert segment_obstacles(p_of(occ), alpha=0.5, n_obstacles=1).n_obstacles == 1


@pytest.mark.parametrize(
    "kw, needle",
    [
        ({}, "neither"),
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"delta": -0.2}, "delta"),
        ({"alpha": 0.4, "delta": 0.4}, "1 - delta"),
        ({"alpha": 0.5, "n_obstacles": -1}, "n_obstacles"),
        ({"alpha": 0.5, "n_obstacles": True}, "n_obstacles"),
        ({"alpha": 0.5, "n_obstacles": 1.0}, "n_obstacles"),
    ],
)
def test_parameter_validation(kw, needle):
    with pytest.raises(ParameterError, match=needle):
        segment_obstacles(np.ones((3, 3)), **kw)


def test_p_free_validation_and_keyword_only():
    with pytest.raises(ParameterError, match="2-D"):
        segment_obstacles(np.ones(4), alpha=0.5)
    with pytest.raises(ParameterError, match=r"\[0, 1\]"):
        segment_obstacles(np.full((2, 2), 2.0), alpha=0.5)
    with pytest.raises(TypeError):
        segment_obstacles(np.ones((2, 2)), 0.5)  # type: ignore[misc]


def test_segment_occupancy_inputs():
    occ = np.zeros((10, 10), bool)
    occ[3:6, 3:6] = True
    ref = segment_occupancy(occ)
    np.testing.assert_array_equal(segment_occupancy(occ.astype(np.uint8)).labels, ref.labels)
    np.testing.assert_array_equal(segment_occupancy(occ.astype(float)).labels, ref.labels)
    np.testing.assert_array_equal(segment_obstacles(p_of(occ), alpha=0.5).labels, ref.labels)
    with pytest.raises(ParameterError, match="0/1"):
        segment_occupancy(occ * 2.5)
    with pytest.raises(ParameterError, match="2-D"):
        segment_occupancy(np.zeros(5, bool))
    with pytest.raises(ParameterError, match="dtype"):
        segment_occupancy(np.array([["a"]]))
    before = occ.copy()
    segment_occupancy(occ)
    np.testing.assert_array_equal(occ, before)


def test_result_is_immutable():
    seg = segment_occupancy(disc((10, 10), 5, 5, 2))
    with pytest.raises(ValueError):
        seg.labels[0, 0] = 3
    with pytest.raises(ValueError):
        seg.boundary[0, 0] = 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        seg.n_obstacles = 3  # type: ignore[misc]
    with pytest.raises(ParameterError):
        seg.obstacle(2)


@settings(max_examples=80, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 14), st.integers(1, 14))))
def test_random_masks_against_independent_computation(occ):
    seg = segment_occupancy(occ)
    check_boundary(seg, occ)
    np.testing.assert_array_equal(obstacle_boundary(occ), expected_boundary(occ))
    lab, n = ndimage.label(occ, structure=CROSS)
    touch = set(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]).tolist()) - {0}
    assert seg.n_obstacles == n - len(touch)
    np.testing.assert_array_equal(seg.labels == -1, np.isin(lab, list(touch)) & occ)
    np.testing.assert_array_equal(seg.labels == 0, ~occ)
    # each raw component maps to exactly one label
    for k in range(1, n + 1):
        assert len(np.unique(seg.labels[lab == k])) == 1
    # duality with the barcode of the exact occupancy map
    assert persistent_homology(p_of(occ)).n_obstacles == seg.n_obstacles
