"""Bars with locations: cripser's column order, the same bars as the flag complex, cells in holes."""

from __future__ import annotations

from collections import Counter

import cripser
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from _reference.flag_complex import flag_complex_persistence
from swarmtopo.errors import ParameterError
from swarmtopo.topology import NEVER_ENTERS, filtration_values, h1_death_cells, persistent_homology

CROSS = ndimage.generate_binary_structure(2, 1)
LEVELS = [0.0, 0.05, 0.0999, 0.1, 0.3, 0.5, 0.7, 0.9, 0.9001, 1.0]


def bars(bc) -> Counter:
    return Counter((b.dim, b.birth, b.death) for b in bc.bars)


def test_cripser_location_columns_on_a_hand_made_array():
    """Rows are (dim, birth, death, birth x, y, z, death x, y, z) with x the first axis (iy)."""
    a = np.full((5, 7), 0.1)
    a[0, 6] = 0.05  # the global minimum: the essential component is born here
    a[3, 5] = 0.5  # a one-cell pocket at row 3, column 5, dies when it enters at 0.5
    a[1, 2] = 2.0  # a one-cell hole at row 1, column 2 that never fills below 2
    out = np.asarray(cripser.computePH_T(a, maxdim=1, location="yes"))
    assert out.shape[1] == 9
    h0 = out[out[:, 0] == 0]
    assert h0.shape[0] == 1 and h0[0, 1] == 0.05 and tuple(h0[0, 3:5]) == (0, 6)
    assert tuple(h0[0, 6:8]) == (-1, -1)  # the essential class has no destroyer
    h1 = {row[2]: row for row in out[out[:, 0] == 1]}
    assert set(h1) == {0.5, 2.0}
    assert tuple(h1[0.5][6:8]) == (3, 5) and tuple(h1[2.0][6:8]) == (1, 2)
    # the library reads the same columns
    p = 1.0 - np.minimum(a, 1.0)  # f = a, and the 2.0 cell gets p = 0 (it never enters)
    bc = persistent_homology(p, locations=True)
    assert sorted(b.death_cell for b in bc.in_dim(1)) == [(1, 2), (3, 5)]
    assert bc.in_dim(0)[0].death_cell is None


def check_located(p: np.ndarray, **kw) -> None:
    plain = persistent_homology(p, **kw)
    loc = persistent_homology(p, locations=True, **kw)
    assert bars(loc) == bars(plain) == bars(flag_complex_persistence(p, **kw))
    assert persistent_homology(p, backend="gudhi", locations=True, **kw) == loc
    assert all(b.birth_cell is None and b.death_cell is None for b in plain.bars)
    assert (loc.delta_opt, loc.alpha_opt, loc.n_obstacles, loc.n_components) == (
        plain.delta_opt, plain.alpha_opt, plain.n_obstacles, plain.n_components)
    v = filtration_values(p, **kw)
    for b in loc.bars:
        assert v[b.birth_cell] == b.birth  # the creator enters at the birth
        if b.death_cell is None:
            assert b.dim == 0 and b.death is None
            continue
        d = v[b.death_cell]
        if b.death is None:
            assert d > loc.delta_max  # an arrow is killed by a cell that never enters
        else:
            assert d == b.death
        if b.dim == 1:
            # the destroyer fills the hole: its 4-component of {v >= d} is interior and all at d
            lab, _ = ndimage.label(v >= d, structure=CROSS)
            comp = lab == lab[b.death_cell]
            assert not (comp[0].any() or comp[-1].any() or comp[:, 0].any() or comp[:, -1].any())
            assert np.all(v[comp] == d)


@pytest.mark.parametrize("kind", [0, 1])
def test_random_grids_same_bars_and_cells_in_their_holes(kind):
    rng = np.random.default_rng(99 + kind)
    for _ in range(60):
        shape = tuple(int(s) for s in rng.integers(1, 12, 2))
        p = rng.choice(LEVELS, size=shape) if kind == 0 else rng.random(shape)
        check_located(p)


@settings(max_examples=80, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 9), st.integers(1, 9)),
              elements=st.one_of(st.sampled_from(LEVELS), st.floats(0.0, 1.0))))
def test_hypothesis_grids_same_bars_with_locations(p):
    check_located(p)


def test_custom_range_and_empty_complex():
    rng = np.random.default_rng(3)
    for _ in range(20):
        check_located(rng.random((7, 8)), delta_min=0.3, delta_max=0.6)
    empty = persistent_homology(np.zeros((4, 4)), locations=True)
    assert empty.bars == () and empty.n_obstacles == 0


def test_death_cell_of_each_hole_lies_inside_that_hole():
    """Three ring-shaped free bands around holes of different depth: each death cell is in its hole."""
    n = 60
    y, x = np.mgrid[0:n, 0:n]
    p = np.full((n, n), 0.9)
    holes = {(15, 15): 0.0, (15, 44): 0.3, (44, 30): 0.55}  # centre -> p_free inside
    masks = {}
    for (cy, cx), val in holes.items():
        m = (y - cy) ** 2 + (x - cx) ** 2 <= 36
        p[m] = val
        masks[(cy, cx)] = m
    h1 = persistent_homology(p, locations=True).in_dim(1)
    assert len(h1) == 3
    found = {c: [b for b in h1 if m[b.death_cell]] for c, m in masks.items()}
    assert all(len(v) == 1 for v in found.values())
    assert found[(15, 15)][0].death is None  # p = 0 never enters: an arrow
    assert found[(15, 44)][0].death == pytest.approx(0.7) and found[(44, 30)][0].death == pytest.approx(0.45)
    assert NEVER_ENTERS > 1.0


def test_locations_must_be_a_bool():
    with pytest.raises(ParameterError, match="locations: expected true or false"):
        persistent_homology(np.ones((3, 3)), locations=1)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 12), st.integers(1, 12)), elements=st.sampled_from(LEVELS)),
       st.sampled_from([(0.1, 0.9), (0.0, 1.0), (0.3, 0.7)]))
def test_h1_death_cells_are_the_located_barcodes_h1_bars_in_its_order(p, deltas):
    """Reference: the Bar objects of ``persistent_homology(..., locations=True)``, bar for bar."""
    lo, hi = deltas
    bc = persistent_homology(p, delta_min=lo, delta_max=hi, locations=True)
    ref = [b for b in bc.in_dim(1) if b.death_cell is not None]
    cells, pers = h1_death_cells(p, delta_min=lo, delta_max=hi)
    assert cells.shape == (len(ref), 2) and pers.shape == (len(ref),)
    assert cells.tolist() == [list(map(float, b.death_cell)) for b in ref]
    assert pers.tolist() == [(hi if b.death is None else min(b.death, hi)) - b.birth for b in ref]
    assert np.all(pers >= 0.0)  # an arrow born at delta_max lives for 0


def test_h1_death_cells_of_a_random_map_and_of_an_empty_complex():
    p = np.random.default_rng(5).random((60, 70))
    bc = persistent_homology(p, locations=True)
    ref = [b for b in bc.in_dim(1) if b.death_cell is not None]
    cells, pers = h1_death_cells(p)
    assert len(ref) > 50 and cells.tolist() == [list(map(float, b.death_cell)) for b in ref]
    assert pers.tolist() == [min(0.9 if b.death is None else b.death, 0.9) - b.birth for b in ref]
    empty_cells, empty_pers = h1_death_cells(np.zeros((4, 4)))  # nothing enters before delta_max
    assert empty_cells.shape == (0, 2) and empty_pers.shape == (0,)
    with pytest.raises(ParameterError, match="delta"):
        h1_death_cells(p, delta_min=0.9, delta_max=0.1)
