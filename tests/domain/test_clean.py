"""Cleaning of occupancy grids: specks and tiny free islands, against a test-side flood fill."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo.domain import OccupancyGrid
from swarmtopo.domain._clean import clean_occupancy
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid

H = 0.1


def _components(mask: np.ndarray, eight: bool) -> list[list[tuple[int, int]]]:
    """Test-side flood fill: the components of `mask` (4- or 8-connected), as cell lists."""
    ny, nx = mask.shape
    seen = np.zeros(mask.shape, dtype=bool)
    steps = [(-1, 0), (1, 0), (0, -1), (0, 1)] + ([(-1, -1), (-1, 1), (1, -1), (1, 1)] if eight else [])
    out = []
    for y in range(ny):
        for x in range(nx):
            if not mask[y, x] or seen[y, x]:
                continue
            stack, comp = [(y, x)], []
            seen[y, x] = True
            while stack:
                cy, cx = stack.pop()
                comp.append((cy, cx))
                for dy, dx in steps:
                    v, u = cy + dy, cx + dx
                    if 0 <= v < ny and 0 <= u < nx and mask[v, u] and not seen[v, u]:
                        seen[v, u] = True
                        stack.append((v, u))
            out.append(comp)
    return out


def _expected(occ: np.ndarray, max_cells: int) -> tuple[np.ndarray, int, int]:
    out = occ.copy()
    specks = [c for c in _components(occ, eight=False) if len(c) <= max_cells]
    for c in specks:
        for cell in c:
            out[cell] = False
    free = _components(~out, eight=True)
    largest = max(range(len(free)), key=lambda i: (len(free[i]), -i))
    islands = [c for i, c in enumerate(free) if len(c) <= max_cells and i != largest]
    for c in islands:
        for cell in c:
            out[cell] = True
    return out, len(specks), len(islands)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("max_cells", [1, 4, 9])
def test_matches_a_flood_fill_reference(seed, max_cells):
    rng = np.random.default_rng(seed)
    occ = rng.random((20, 25)) < 0.3 + 0.03 * seed
    grid = Grid(H, (0.0, 0.0), occ.shape)
    got = clean_occupancy(OccupancyGrid(occ, grid), max_cells * H * H)
    want, n_specks, n_islands = _expected(occ, max_cells)
    assert np.array_equal(got.occupancy.occupied, want)
    assert (got.specks_removed, got.free_islands_filled) == (n_specks, n_islands)
    assert got.occupancy.grid is grid
    assert got.summary() == {"min_obstacle_area_m2": max_cells * H * H, "specks_removed": n_specks,
                             "free_islands_filled": n_islands}


def test_zero_area_keeps_everything_and_the_same_object():
    occ = np.random.default_rng(0).random((10, 10)) < 0.4
    og = OccupancyGrid(occ, Grid(H, (0.0, 0.0), occ.shape))
    out = clean_occupancy(og, 0.0)
    assert out.occupancy is og and out.specks_removed == out.free_islands_filled == 0


@pytest.mark.parametrize("bad", [-0.1, float("nan"), "1"])
def test_a_bad_area_is_refused(bad):
    occ = np.zeros((4, 4), bool)
    with pytest.raises(ParameterError, match="min_obstacle_area"):
        clean_occupancy(OccupancyGrid(occ, Grid(H, (0.0, 0.0), occ.shape)), bad)
