"""The AGVD stage's input checks (one compiled pass) against whole-array numpy rules written here.

The reference raises the first broken rule, in the checks' order, naming the first offending
cell in row-major order; the checks must give the same message (or none) on random label arrays,
valid and broken.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.gvd._sites import site_labels, validate_boundary, validate_obstacles, wall_edge_labels


def reference_obstacles(obs: np.ndarray) -> str | None:
    n_o = int(obs.max(initial=0))
    if n_o > 0:
        counts = np.bincount(obs[obs > 0].ravel(), minlength=n_o + 1)
        missing = np.flatnonzero(counts[1:] == 0) + 1
        if missing.size:
            return f"missing {missing[:5].tolist()}"
    if (np.concatenate([obs[0], obs[-1], obs[:, 0], obs[:, -1]]) > 0).any():
        return "touches the grid boundary"
    for a, b, axis in ((obs[:, :-1], obs[:, 1:], "x"), (obs[:-1, :], obs[1:, :], "y")):
        bad = (a != 0) & (b != 0) & (a != b)
        if bad.any():
            iy, ix = np.argwhere(bad)[0]
            return f"along {axis} at (iy, ix) = ({iy}, {ix})"
    comp, n = ndimage.label(obs == -1)  # 4-connected components of the -1 cells, in scan order
    touching = np.zeros(n + 1, dtype=bool)
    touching[np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]])] = True
    if not touching[1:].all():
        iy, ix = np.argwhere(comp == int(np.flatnonzero(~touching[1:])[0]) + 1)[0]
        return f"labelled -1 at (iy, ix) = ({iy}, {ix}) does not touch the grid boundary"
    return None


def reference_boundary(bnd: np.ndarray, obs: np.ndarray) -> str | None:
    free = obs == 0
    if (bnd[free] != 0).any():
        return "expected 0 on free cells"
    pos = bnd > 0
    if (bnd[pos] != obs[pos]).any():
        return "is not a cell of obstacle i"
    if (obs[bnd == -1] != -1).any():
        return "is not a wall-attached cell"
    near = np.zeros_like(free)
    near[1:, :] |= free[:-1, :]
    near[:-1, :] |= free[1:, :]
    near[:, 1:] |= free[:, :-1]
    near[:, :-1] |= free[:, 1:]
    need = (obs > 0) & near
    bad = need & (bnd != obs)
    if bad.any():
        iy, ix = np.argwhere(bad)[0]
        return f"obstacle cell (iy, ix) = ({iy}, {ix}) borders free space"
    return None


def message(fn, *args) -> str | None:
    try:
        fn(*args)
    except ParameterError as err:
        return str(err)
    return None


@settings(max_examples=150, deadline=None)
@given(st.integers(2, 9), st.integers(2, 9), st.integers(0, 2**32 - 1), st.sampled_from([0.3, 0.6, 0.9]))
def test_obstacle_checks_match_the_numpy_rules(ny, nx, seed, density):
    rng = np.random.default_rng(seed)
    obs = np.where(rng.random((ny, nx)) < density, rng.integers(-1, 4, (ny, nx)), 0).astype(np.int32)
    if rng.random() < 0.5:  # often valid at the border, so the later rules are reached
        obs[0, :] = np.minimum(obs[0, :], 0)
        obs[-1, :] = np.minimum(obs[-1, :], 0)
        obs[:, 0] = np.minimum(obs[:, 0], 0)
        obs[:, -1] = np.minimum(obs[:, -1], 0)
    ref = reference_obstacles(obs)
    got = message(validate_obstacles, obs, Grid(0.1, (0.0, 0.0), obs.shape))
    if ref is None:
        assert got is None, got
    else:
        assert got is not None and ref in got, (ref, got)


@settings(max_examples=150, deadline=None)
@given(st.integers(2, 9), st.integers(2, 9), st.integers(0, 2**32 - 1))
def test_boundary_checks_match_the_numpy_rules(ny, nx, seed):
    rng = np.random.default_rng(seed)
    obs = np.where(rng.random((ny, nx)) < 0.5, rng.integers(-1, 3, (ny, nx)), 0).astype(np.int32)
    bnd = np.where(rng.random((ny, nx)) < 0.8, obs, rng.integers(-1, 3, (ny, nx))).astype(np.int32)
    ref = reference_boundary(bnd, obs)
    got = message(validate_boundary, bnd, obs)
    assert (got is None) == (ref is None), (ref, got)
    if ref is not None:
        assert ref in got, (ref, got)


def test_a_valid_map_passes_both_checks():
    obs = np.zeros((6, 7), np.int32)
    obs[2:4, 2:4] = 1
    obs[0, :] = -1
    bnd = np.where((obs == 1) | (obs == -1), obs, 0).astype(np.int32)
    o, n = validate_obstacles(obs, Grid(0.1, (0.0, 0.0), obs.shape))
    assert n == 1 and np.array_equal(o, obs)
    assert np.array_equal(validate_boundary(bnd, o), bnd)
    with pytest.raises(ParameterError, match=r"obstacle cell \(iy, ix\) = \(2, 2\) borders free space"):
        validate_boundary(np.where(obs == 1, 0, bnd).astype(np.int32), o)


def reference_site_labels(obs: np.ndarray, n_o: int) -> np.ndarray:
    """The padded site labels from wall_edge_labels (the numpy rule the evaluation uses too)."""
    ny, nx = obs.shape
    site = np.zeros((ny + 2, nx + 2), dtype=np.int32)
    site[:, 0], site[:, -1] = n_o + 4, n_o + 2  # west, east
    site[0, :], site[-1, :] = n_o + 1, n_o + 3  # south, north
    inner = site[1:-1, 1:-1]
    inner[obs > 0] = obs[obs > 0]
    edge = wall_edge_labels(obs)
    inner[edge > 0] = edge[edge > 0] + n_o
    return site


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 14), st.integers(1, 14), st.integers(0, 2**32 - 1), st.floats(0.0, 0.9))
def test_site_labels_match_the_wall_edge_rule(ny, nx, seed, wall):
    rng = np.random.default_rng(seed)
    obs = np.where(rng.random((ny, nx)) < wall, -1, 0).astype(np.int32)  # walls, some not on the border
    obs[rng.random((ny, nx)) < 0.1] = 1
    obs[rng.random((ny, nx)) < 0.05] = 2
    np.testing.assert_array_equal(site_labels(obs, 2), reference_site_labels(obs, 2))


def test_site_labels_break_ties_south_east_north_west():
    obs = np.full((5, 5), -1, dtype=np.int32)  # one component touching all four edges
    got = site_labels(obs, 0)[1:-1, 1:-1]
    assert got[2, 2] == 1 and got[0, 4] == 1 and got[2, 4] == 2 and got[4, 2] == 3 and got[2, 0] == 4
    np.testing.assert_array_equal(site_labels(obs, 0), reference_site_labels(obs, 0))
