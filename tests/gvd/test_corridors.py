"""The ``"corridors"`` roadmap: exact nearest sites, topology, retraction, corridor axes, precision.

Every check compares with a test-side reference: scipy's EDT with indices, a brute-force
nearest-site search, ``scipy.ndimage`` component labelling and a test-side corridor axis (cells
whose own nearest obstacle point and a neighbour's subtend at least 120 degrees at the cell).
"""

from __future__ import annotations

import numpy as np
import pytest
from _gvd_helpers import CROSS, MAPS, SQUARE, edt_nearest_sites, segment
from scipy import ndimage

from _reference.corridors import corridor_axis
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.gvd import betti_numbers, wave_propagation
from swarmtopo.gvd._corridors import corridor_roadmap
from swarmtopo.gvd._sites import node_kinds, site_labels

H = 0.05
RING = [(0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1)]


def _corridors(occupied: np.ndarray, **kw):
    obs, bnd = segment(occupied)
    return obs, wave_propagation(obs, bnd, Grid(H, (0.0, 0.0), obs.shape), roadmap="corridors", **kw)


def _random_map(rng: np.random.Generator, ny: int, nx: int, k: int) -> np.ndarray:
    occ = np.zeros((ny, nx), dtype=bool)
    for _ in range(k):
        y, x = rng.integers(0, ny), rng.integers(0, nx)
        occ[y:y + rng.integers(1, 6), x:x + rng.integers(1, 6)] = True
    if occ.all():
        occ[0, 0] = False
    return occ


RANDOM = [_random_map(np.random.default_rng(s), 24 + s % 7, 30 - s % 5, 4 + s % 9) for s in range(24)]


# --------------------------------------------------------------------------- nearest sites


@pytest.mark.parametrize("name", sorted(MAPS))
def test_labels_and_distances_are_the_edt_nearest_sites(name):
    obs, agvd = _corridors(MAPS[name])
    lab, dist, near = edt_nearest_sites(obs)
    free = obs == 0
    assert np.array_equal(agvd.labels[free], near[1:-1, 1:-1][free])
    np.testing.assert_allclose(agvd.distance[free], dist[1:-1, 1:-1][free] * H, rtol=0, atol=1e-12)
    assert (agvd.distance[~free] == 0).all()


@pytest.mark.parametrize("i", range(0, 24, 3))
def test_distances_match_a_brute_force_nearest_site_search(i):
    occ = RANDOM[i]
    obs, agvd = _corridors(occ)
    lab, _, _ = edt_nearest_sites(obs)
    sy, sx = np.nonzero(lab)
    ny, nx = obs.shape
    for y, x in zip(*np.nonzero(obs == 0), strict=True):
        d2 = (sy - (y + 1)) ** 2 + (sx - (x + 1)) ** 2
        best = d2.min()
        assert agvd.distance[y, x] == pytest.approx(np.sqrt(best) * H, abs=1e-12)
        assert agvd.labels[y, x] in set(lab[sy[d2 == best], sx[d2 == best]].tolist())


# --------------------------------------------------------------------------- topology


def _check_retract(occ: np.ndarray, obs: np.ndarray, mask: np.ndarray) -> None:
    """One roadmap component per free 8-region, one hole per interior obstacle, around it alone."""
    assert not (mask & (obs != 0)).any()
    free_comp, n_free = ndimage.label(obs == 0, structure=SQUARE)
    mask_comp, n_mask = ndimage.label(mask, structure=SQUARE)
    assert n_mask == n_free
    pairs = {(int(a), int(b)) for a, b in zip(free_comp[mask], mask_comp[mask], strict=True)}
    assert len(pairs) == n_free and len({a for a, _ in pairs}) == n_free
    n_o = int(obs.max(initial=0))
    assert betti_numbers(mask) == (n_free, n_o)
    holes, _ = ndimage.label(np.pad(~mask, 1, constant_values=True), structure=CROSS)
    outer = holes[0, 0]
    inner = holes[1:-1, 1:-1]
    owner = {}
    for k in range(1, n_o + 1):
        h = set(inner[obs == k].tolist())
        assert len(h) == 1 and outer not in h  # obstacle k lies in one hole, not outside
        owner[k] = h.pop()
    assert len(set(owner.values())) == n_o  # each hole holds exactly one obstacle


@pytest.mark.parametrize("name", sorted(MAPS))
def test_constructed_maps_give_a_deformation_retract(name):
    obs, agvd = _corridors(MAPS[name])
    _check_retract(MAPS[name], obs, agvd.mask)


@pytest.mark.parametrize("i", range(24))
def test_random_maps_give_a_deformation_retract(i):
    obs, agvd = _corridors(RANDOM[i])
    _check_retract(RANDOM[i], obs, agvd.mask)


def _ascent_end(d2: np.ndarray, free: np.ndarray, start: tuple[int, int]) -> tuple[int, int]:
    """Steepest ascent of the squared clearance (ties by flat index) from `start` to a local maximum."""
    ny, nx = d2.shape
    y, x = start
    while True:
        best, key = None, (d2[y, x], y * nx + x)
        for dy, dx in RING:
            v, u = y + dy, x + dx
            if 0 <= v < ny and 0 <= u < nx and free[v, u] and (d2[v, u], v * nx + u) > key:
                best, key = (v, u), (d2[v, u], v * nx + u)
        if best is None:
            return y, x
        y, x = best


@pytest.mark.parametrize("occ", [MAPS[k] for k in sorted(MAPS)] + RANDOM[::2],
                         ids=sorted(MAPS) + [f"random{i}" for i in range(0, 24, 2)])
def test_the_roadmap_is_reached_along_increasing_clearance(occ):
    """From every free cell with a clearance of at least 3 cells, the steepest clearance ascent
    ends on the roadmap (every local maximum that deep is a place of the roadmap)."""
    obs, agvd = _corridors(occ)
    _, dist, _ = edt_nearest_sites(obs)
    d2 = np.rint(dist[1:-1, 1:-1] ** 2).astype(np.int64)
    free = obs == 0
    starts = zip(*np.nonzero(free & (d2 >= 9)), strict=True)
    ends = {_ascent_end(d2, free, (int(y), int(x))) for y, x in starts}
    assert all(agvd.mask[e] for e in ends)


# --------------------------------------------------------------------------- corridors and dead ends


def test_a_comb_of_wall_attached_teeth_gets_a_branch_into_every_bay():
    """Teeth hanging from the north wall: one site with the walls, yet each bay between two teeth
    (a dead end lined by one obstacle on both sides) has its axis on the roadmap."""
    occ = np.zeros((60, 90), dtype=bool)
    for x0 in range(10, 80, 14):
        occ[25:, x0:x0 + 4] = True
    obs, agvd = _corridors(occ)
    assert obs.max(initial=0) == 0  # no interior obstacle: the paper's GVD has no edge in a bay
    axis, clr = corridor_axis(obs)
    dm = ndimage.distance_transform_edt(~agvd.mask)
    bays = axis & (clr >= 1.5)
    assert bays[30:, :].any()
    assert (dm[bays] <= 2).mean() >= 0.97
    for x0 in range(14, 66, 14):  # every bay between two teeth, down to 8 cells from its end
        assert agvd.mask[33:, x0:x0 + 10].any()
    gvd = wave_propagation(obs, segment(occ)[1], Grid(H, (0.0, 0.0), obs.shape), roadmap="gvd")
    assert not gvd.mask[40:, 14:66].any()  # the paper's GVD has no branch into the bays between teeth


def test_corner_spurs_and_short_notches_are_not_on_the_roadmap():
    """A square room: no spur into any corner, and a one-cell notch in a wall gets no branch."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 0] = occ[:, -1] = occ[0, :] = occ[-1, :] = True
    occ[0, 20] = False  # notch in the south wall
    obs, agvd = _corridors(occ)
    ys, xs = np.nonzero(agvd.mask)
    assert agvd.mask.sum() >= 1
    assert min(ys.min(), xs.min(), 39 - ys.max(), 39 - xs.max()) >= 8  # nowhere near a corner or wall


def test_unknown_regions_are_sites_of_their_own():
    occ = MAPS["pillars"]
    obs, bnd = segment(occ)
    unk = np.zeros(obs.shape, dtype=bool)
    unk[5:12, 60:70] = True  # interior unknown region
    agvd = wave_propagation(obs, bnd, Grid(H, (0.0, 0.0), obs.shape), roadmap="corridors", unknown=unk)
    assert agvd.n_unknown == 1
    assert betti_numbers(agvd.mask) == (1, int(obs.max()) + 1)
    assert not (agvd.mask & unk).any()


def test_a_bad_roadmap_name_is_refused():
    obs, bnd = segment(MAPS["disc"])
    with pytest.raises(ParameterError, match="roadmap"):
        wave_propagation(obs, bnd, Grid(H, (0.0, 0.0), obs.shape), roadmap="voronoi")


def test_progress_is_reported():
    seen = []
    _corridors(MAPS["L"], progress=seen.append)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)


@pytest.mark.parametrize("name", sorted(MAPS))
def test_the_stage_own_topology_check_passes(name):
    obs, bnd = segment(MAPS[name])
    n_o = int(obs.max(initial=0))
    mask, _, _ = corridor_roadmap(node_kinds(obs, bnd), site_labels(obs, n_o), n_o, check=True)
    assert np.array_equal(mask[1:-1, 1:-1], _corridors(MAPS[name])[1].mask)


def test_distance_order_is_the_stable_sort_on_any_thread_count():
    import numba

    from swarmtopo.gvd._corridor_kernels import distance_order

    rng = np.random.default_rng(4)
    nt = numba.get_num_threads()
    for m, top in ((1, 0), (7, 3), (10_001, 50), (40_000, 2)):  # sizes not divisible by the chunks
        free = (rng.random(m) < 0.7).astype(np.uint8)
        dist2 = np.where(free != 0, rng.integers(0, top + 1, m), 0).astype(np.int64)
        keep = np.flatnonzero(free)
        want = keep[np.lexsort((keep, dist2[keep]))]  # by clearance, then by flat index
        try:
            for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS), nt}):  # type: ignore[attr-defined]
                numba.set_num_threads(threads)
                for chunks in (threads, 3, 9):  # 9 is clipped to 8
                    np.testing.assert_array_equal(distance_order(free, dist2, int(dist2.max(initial=0)), chunks), want)
        finally:
            numba.set_num_threads(nt)
