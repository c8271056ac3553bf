"""Evaluation metrics on constructed maps whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from swarmtopo.errors import ParameterError, PlanningError
from swarmtopo.evaluate import agvd_betti, evaluate_map, ground_truth
from swarmtopo.grid import Grid
from swarmtopo.gvd import wall_edge_labels
from swarmtopo.logs import RobotLog

H = 0.05


def _grid(ny: int, nx: int, h: float = H) -> Grid:
    return Grid(h, (0.0, 0.0), (ny, nx))


def _two_squares() -> tuple[np.ndarray, Grid]:
    """40 x 40 cells with two 8 x 8 square obstacles."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[8:16, 8:16] = True
    occ[24:32, 22:30] = True
    return occ, _grid(40, 40)


# --------------------------------------------------------------------------- perfect map


def test_perfect_map_gives_iou_one_and_zero_gvd_error():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid, name="two squares")
    ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth)  # planner="auto"
    assert ev.true_obstacles == 2 and ev.n_obstacles == 2 and ev.count_correct
    assert ev.iou == (1.0, 1.0) and ev.mean_iou == 1.0
    assert ev.agvd_error_mean_m == 0.0 and ev.agvd_error_p95_m == 0.0 and ev.agvd_error_max_m == 0.0
    assert ev.agvd_cells_in_obstacles == 0
    assert ev.agvd_betti == (1, 2) and ev.agvd_loops == (1, 1) and ev.agvd_topology_ok
    assert ev.free_as_obstacle_fraction == 0.0 and ev.obstacle_as_free_fraction == 0.0
    assert ev.planning_method == "swarmtopo.topomap"
    assert ev.planning_pairs == 100 and ev.planning_success == 1.0 and ev.planning_safe == 1.0
    assert ev.nees is None
    assert ev.map_correct


def test_perfect_map_against_gvd_reference_when_available():
    gvd = pytest.importorskip("swarmtopo.gvd")
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    ref = gvd.reference_gvd(truth.labels, grid)
    ev = evaluate_map(np.clip(truth.labels, 0, None), ref, truth, planner=None)
    assert ev.agvd_reference == "swarmtopo.gvd.reference_gvd"
    assert ev.agvd_error_max_m == 0.0
    assert ev.agvd_betti == gvd.betti_numbers(ref)


def test_ground_truth_components_and_walls():
    occ, grid = _two_squares()
    occ[0:5, 30:35] = True  # attached to the bottom wall: not an interior obstacle
    truth = ground_truth(occ, grid)
    assert truth.n_obstacles == 2
    assert set(np.unique(truth.labels)) == {-1, 0, 1, 2}
    assert (truth.labels[0:5, 30:35] == -1).all()
    assert (truth.sites[0:5, 30:35] == -1).all()  # nearest of the edges it touches: bottom
    assert not truth.gvd[occ].any()
    # a cell on the left edge is one cell (centre to centre) from the ring outside the grid
    assert truth.clearance[20, 0] == pytest.approx(H)


def test_wall_sites_follow_the_gvd_edge_rule():
    """Wall-attached cells get site -k for the grid edge k (1 bottom .. 4 left) of gvd.wall_edge_labels."""
    occ = np.zeros((12, 10), dtype=bool)
    occ[0:4, 0:4] = True  # bottom-left corner block: bottom and left touched, ties go to the bottom
    occ[5:12, 9] = True  # along the right wall up to the top row: right and top touched
    occ[11, 2:5] = True  # on the top wall only
    occ[0:3, 6] = True  # a bar standing on the bottom wall: all bottom, even its top cell
    truth = ground_truth(occ, _grid(12, 10))
    edge = wall_edge_labels(truth.labels)
    wall = truth.labels == -1
    assert wall.sum() == occ.sum() and (edge[~wall] == 0).all()
    assert np.array_equal(truth.sites[wall], -edge[wall])
    assert truth.sites[0, 0] == -1 and truth.sites[3, 0] == -4 and truth.sites[0, 3] == -1
    assert truth.sites[3, 3] == -1  # tie (3 cells to bottom and left): bottom first
    assert truth.sites[5, 9] == -2 and truth.sites[11, 9] == -2 and truth.sites[10, 9] == -2
    assert (truth.sites[11, 2:5] == -3).all() and (truth.sites[0:3, 6] == -1).all()


# --------------------------------------------------------------------------- segmentation IoU


@pytest.mark.parametrize(("sx", "sy"), [(0, 0), (1, 0), (2, 0), (0, 3), (2, 2), (5, 1)])
def test_shifted_obstacle_iou_is_the_analytic_overlap(sx, sy):
    a = 10  # square side, cells
    occ = np.zeros((40, 40), dtype=bool)
    occ[12:12 + a, 12:12 + a] = True
    seg = np.zeros((40, 40), dtype=np.int32)
    seg[12 + sy:12 + sy + a, 12 + sx:12 + sx + a] = 1
    truth = ground_truth(occ, _grid(40, 40))
    ev = evaluate_map(seg, truth.gvd, truth, planner=None)
    inter = (a - sx) * (a - sy)
    expected = inter / (2 * a * a - inter)
    assert ev.iou == (pytest.approx(expected, abs=1e-15),)
    assert ev.mean_iou == pytest.approx(expected, abs=1e-15)


def test_iou_takes_best_match_and_zero_without_overlap():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    seg = np.zeros(occ.shape, dtype=np.int32)
    seg[8:16, 8:12] = 1  # left half of obstacle 1: IoU 1/2
    seg[8:16, 12:14] = 2  # a quarter: IoU 1/4
    seg[35:38, 2:5] = 3  # overlaps nothing; obstacle 2 has no match
    ev = evaluate_map(seg, truth.gvd, truth, planner=None)
    assert ev.iou == (pytest.approx(0.5), 0.0)
    assert ev.mean_iou == pytest.approx(0.25)
    assert ev.n_obstacles == 3 and not ev.count_correct
    # the map's segmented cells that are truly free: 9 cells of obstacle 3
    assert ev.free_as_obstacle_fraction == pytest.approx(9 / (~occ).sum())
    assert ev.obstacle_as_free_fraction == pytest.approx((128 - 48) / 128)


def test_the_iou_is_the_estimates_and_the_keep_out_iou_the_obstacles():
    """Keep-out shapes one cell larger all round, estimates exact: IoU 1, keep-out IoU 64 / 100."""
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    est = np.clip(truth.labels, 0, None).astype(np.int32)
    keep = np.zeros_like(est)
    keep[7:17, 7:17] = 1
    keep[23:33, 21:31] = 2
    ev = evaluate_map(keep, truth.gvd, truth, planner=None, estimate=est)
    assert ev.iou == (1.0, 1.0) and ev.mean_iou == 1.0
    assert ev.keepout_iou == (pytest.approx(64 / 100), pytest.approx(64 / 100))
    assert ev.mean_keepout_iou == pytest.approx(0.64)
    # the area fractions read the keep-out shapes, which the roadmap is built on
    assert ev.free_as_obstacle_fraction == pytest.approx(72 / (~occ).sum())
    alone = evaluate_map(keep, truth.gvd, truth, planner=None)
    assert alone.iou == alone.keepout_iou == ev.keepout_iou
    d = ev.to_dict()
    assert d["keepout_iou"] == [pytest.approx(0.64)] * 2 and d["mean_keepout_iou"] == pytest.approx(0.64)
    with pytest.raises(ParameterError, match="estimate"):
        evaluate_map(keep, truth.gvd, truth, planner=None, estimate=est[:-1])


def test_planner_cells_in_obstacles_count_the_true_cells_plans_may_cross():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    perfect = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth)
    assert perfect.planner_cells_in_obstacles == 0
    one = np.clip(truth.labels, 0, None).astype(np.int32)
    one[one == 2] = 0  # obstacle 2 (8 x 8 cells) missed: every one of its cells is free in the map
    missed = evaluate_map(one, truth.gvd & (truth.labels == 0), truth)
    assert missed.planner_cells_in_obstacles == 64
    assert evaluate_map(one, truth.gvd, truth, planner=None).planner_cells_in_obstacles is None
    assert missed.to_dict()["planner_cells_in_obstacles"] == 64


def test_n_obstacles_overrides_labels():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, n_obstacles=3, planner=None)
    assert ev.n_obstacles == 3 and not ev.count_correct


# --------------------------------------------------------------------------- AGVD geometry


def _corridor() -> tuple[np.ndarray, Grid]:
    """20 cells wide, 60 tall, no obstacle: the GVD in the middle rows is columns 9 and 10."""
    return np.zeros((60, 20), dtype=bool), _grid(60, 20)


def test_offset_line_has_the_offset_as_error_and_known_clearance():
    occ, grid = _corridor()
    truth = ground_truth(occ, grid)
    assert truth.gvd[20:40, 9].all() and truth.gvd[20:40, 10].all()
    assert not truth.gvd[20:40, :9].any() and not truth.gvd[20:40, 11:].any()
    agvd = np.zeros(occ.shape, dtype=bool)
    agvd[20:40, 13] = True  # three cells right of column 10
    ev = evaluate_map(np.zeros(occ.shape, np.int32), agvd, truth, planner=None)
    assert ev.agvd_error_mean_m == pytest.approx(3 * H)
    assert ev.agvd_error_p95_m == pytest.approx(3 * H)
    assert ev.agvd_error_max_m == pytest.approx(3 * H)
    # column 13 to the ring just outside column 19: 7 cells between centres
    assert ev.agvd_min_clearance_m == pytest.approx(7 * H)
    assert ev.agvd_cells_in_obstacles == 0
    assert ev.agvd_betti == (1, 0) and ev.agvd_topology_ok  # no obstacle, no loop


def test_agvd_cells_inside_obstacles_are_counted_and_have_zero_clearance():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    agvd = truth.gvd.copy()
    agvd[10:13, 10] = True  # three cells inside obstacle 1
    ev = evaluate_map(np.clip(truth.labels, 0, None), agvd, truth, planner=None)
    assert ev.agvd_cells_in_obstacles == 3
    assert ev.agvd_min_clearance_m == 0.0
    assert ev.agvd_error_max_m > 0


def test_empty_agvd_gives_nan_geometry():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    ev = evaluate_map(np.clip(truth.labels, 0, None), np.zeros(occ.shape, bool), truth)
    assert math.isnan(ev.agvd_error_mean_m) and math.isnan(ev.agvd_min_clearance_m)
    assert ev.agvd_betti == (0, 0) and not ev.agvd_topology_ok
    assert ev.planning_success == 0.0 and math.isnan(ev.planning_safe)
    d = ev.to_dict()
    assert d["agvd_error_mean_m"] is None and d["planning_safe"] is None


# --------------------------------------------------------------------------- AGVD topology


def _ring(mask: np.ndarray, y0: int, y1: int, x0: int, x1: int) -> None:
    mask[y0, x0:x1 + 1] = mask[y1, x0:x1 + 1] = True
    mask[y0:y1 + 1, x0] = mask[y0:y1 + 1, x1] = True


def test_loops_must_enclose_exactly_one_obstacle_each():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    seg = np.clip(truth.labels, 0, None)
    good = np.zeros(occ.shape, dtype=bool)
    _ring(good, 5, 19, 5, 19)
    _ring(good, 21, 35, 19, 33)
    good[19:22, 19] = True  # join the rings
    ev = evaluate_map(seg, good, truth, planner=None)
    assert ev.agvd_betti == (1, 2) and ev.agvd_loops == (1, 1) and ev.agvd_topology_ok

    both = np.zeros(occ.shape, dtype=bool)
    _ring(both, 3, 36, 3, 36)  # one loop around both obstacles
    ev = evaluate_map(seg, both, truth, planner=None)
    assert ev.agvd_betti == (1, 1) and ev.agvd_loops == (2,) and not ev.agvd_topology_ok

    empty_loop = good.copy()
    _ring(empty_loop, 30, 37, 2, 8)  # a loop around free space only
    ev = evaluate_map(seg, empty_loop, truth, planner=None)
    assert ev.agvd_betti == (2, 3) and 0 in ev.agvd_loops and not ev.agvd_topology_ok

    split = good.copy()
    split[19:22, 19] = False  # two components
    ev = evaluate_map(seg, split, truth, planner=None)
    assert ev.agvd_betti == (2, 2) and not ev.agvd_topology_ok


def test_perfect_map_of_a_domain_split_in_two_rooms_has_the_right_topology():
    """A wall from the south to the north edge makes two free regions: the exact AGVD has one
    component per room (b0 = 2), which is correct, not a broken roadmap."""
    from swarmtopo.domain import OccupancyGrid
    from swarmtopo.pipeline import build_from_occupancy

    occ = np.zeros((40, 60), dtype=bool)
    occ[:, 28:32] = True  # the wall
    occ[15:25, 10:18] = True  # one obstacle in the west room
    grid = _grid(40, 60)
    r = build_from_occupancy(OccupancyGrid(occ, grid))
    truth = ground_truth(occ, grid)
    ev = evaluate_map(r.segmentation.labels, r.agvd.mask, truth, planner=None)
    assert ev.true_obstacles == 1 and ev.agvd_betti == (2, 1) and ev.agvd_loops == (1,)
    assert ev.agvd_topology_ok and ev.map_correct
    # a roadmap of the west room only (the robots never reached the east one) is still correct ...
    west = r.agvd.mask & (np.arange(60)[None, :] < 28)
    assert evaluate_map(r.segmentation.labels, west, truth, planner=None).agvd_topology_ok
    # ... but one broken into two pieces inside a room is not
    broken = west.copy()
    broken[:, 5] = False
    ev = evaluate_map(r.segmentation.labels, broken, truth, planner=None)
    assert ev.agvd_betti[0] > 1 and not ev.agvd_topology_ok


@pytest.mark.parametrize("gap", [2, 3])
def test_the_exact_agvd_runs_through_a_narrow_gap(gap):
    """Two obstacles `gap` cells apart: the exact map's AGVD passes between them."""
    from swarmtopo.domain import OccupancyGrid
    from swarmtopo.pipeline import build_from_occupancy

    occ = np.zeros((40, 60), dtype=bool)
    occ[12:28, 10:28] = True
    occ[12:28, 28 + gap:50] = True
    grid = _grid(40, 60)
    r = build_from_occupancy(OccupancyGrid(occ, grid))
    truth = ground_truth(occ, grid)
    assert r.agvd.mask[12:28, 28:28 + gap].any(axis=1).all()  # the AGVD does run through the gap
    ev = evaluate_map(r.segmentation.labels, r.agvd.mask, truth, planner=None)
    (p,) = [p for p in ev.passages if p.sites == (1, 2)]
    assert p.width_m == pytest.approx(gap * H)  # the free width: sum of the two cells' clearances
    assert p.crossed and ev.narrowest_passage_crossed


def test_agvd_betti_matches_an_euler_characteristic_count():
    """b0 by 8-connected labelling, b1 by the independent Euler count of tests/_reference/digital.py."""
    from _reference.digital import betti_1

    rng = np.random.default_rng(3)
    for _ in range(20):
        m = rng.random((15, 17)) < 0.45
        _, b0 = ndimage.label(m, structure=np.ones((3, 3), bool))
        assert agvd_betti(m) == (b0, betti_1(m))


def test_agvd_betti_of_known_shapes():
    rings = np.zeros((7, 13), bool)
    rings[1:6, 1:6] = rings[1:6, 7:12] = True
    rings[3, 3] = rings[3, 9] = False
    assert agvd_betti(rings) == (2, 2)
    rings[3, 6] = True  # joined: one component, still two holes
    assert agvd_betti(rings) == (1, 2)
    diagonal = np.eye(4, dtype=bool)  # 8-connected: one component, and the background is not cut
    assert agvd_betti(diagonal) == (1, 0)
    assert agvd_betti(np.zeros((3, 3), bool)) == (0, 0)


# --------------------------------------------------------------------------- planning


class _Refuses:
    def plan(self, start, goal):
        raise PlanningError("no")


class _ThroughObstacle:
    """Plans every pair through the centre of the first square (an unsafe path)."""

    def plan(self, start, goal):
        return np.array([start, [0.6, 0.6], goal])


class _PathObject:
    def __init__(self, pts):
        self.points = pts


class _Straight:
    def plan(self, start, goal):
        return _PathObject(np.array([start, goal]))


def test_planning_counts_planned_and_safe_paths():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    seg = np.clip(truth.labels, 0, None)
    ev = evaluate_map(seg, truth.gvd, truth, planner=_Refuses(), n_pairs=10)
    assert (ev.planning_pairs, ev.planning_planned, ev.planning_safe_paths) == (10, 0, 0)
    assert ev.planning_success == 0.0 and math.isnan(ev.planning_safe)
    ev = evaluate_map(seg, truth.gvd, truth, planner=_ThroughObstacle(), n_pairs=10)
    assert ev.planning_success == 1.0 and ev.planning_safe == 0.0
    ev = evaluate_map(seg, truth.gvd, truth, planner=None)
    assert ev.planning_pairs == 0 and math.isnan(ev.planning_success) and ev.planning_method == "none"


def test_planning_pairs_are_fixed_by_the_seed():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    seg = np.clip(truth.labels, 0, None)
    a = evaluate_map(seg, truth.gvd, truth, planner=_Straight(), n_pairs=50, seed=7)
    b = evaluate_map(seg, truth.gvd, truth, planner=_Straight(), n_pairs=50, seed=7)
    assert a.planning_safe_paths == b.planning_safe_paths
    assert 0 < a.planning_safe < 1  # some straight lines cross an obstacle, some do not


def test_a_topomap_planner_object_is_named_and_its_paths_are_safe():
    from swarmtopo.topomap import TopoMap

    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    seg = np.clip(truth.labels, 0, None)
    planner = TopoMap.from_arrays(truth.gvd, seg, grid)
    ev = evaluate_map(seg, truth.gvd, truth, planner=planner, n_pairs=20)
    assert ev.planning_method == "swarmtopo.topomap"
    assert ev.planning_success == 1.0 and ev.planning_safe == 1.0
    assert evaluate_map(seg, truth.gvd, truth, planner=_Straight(), n_pairs=1).planning_method == "_Straight"


def test_a_path_through_the_corner_of_two_occupied_cells_is_a_collision():
    """2 x 2 cells, the two off-diagonal ones occupied: the straight line between the free cells'
    centres passes through the single point where the two obstacle squares touch."""
    occ = np.array([[False, True], [True, False]])
    grid = Grid(1.0, (0.0, 0.0), (2, 2))
    truth = ground_truth(occ, grid)
    ev = evaluate_map(np.where(occ, -1, 0), np.zeros((2, 2), bool), truth, planner=_Straight(), n_pairs=40)
    assert ev.planning_planned == 40
    # start and goal are the two free cells' centres: only the pairs that stay in one cell are safe
    assert 0 < ev.planning_safe_paths < 40


@pytest.mark.parametrize("name", ["agvd", "topomap", ""])
def test_planner_strings_other_than_auto_are_rejected(name):
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    with pytest.raises(ParameterError, match=r"planner: expected a planner object, 'auto' or None"):
        evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, planner=name)


# --------------------------------------------------------------------------- failure indicators


def test_a_missed_gap_is_reported():
    """Two obstacles 4 cells apart; a map that merges them misses the gap."""
    occ = np.zeros((40, 60), dtype=bool)
    occ[12:28, 10:28] = True
    occ[12:28, 32:50] = True  # gap: columns 28..31
    grid = _grid(40, 60)
    truth = ground_truth(occ, grid)
    ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, planner=None)
    narrow = ev.passages[0]
    assert narrow.sites == (1, 2) and narrow.width_m == pytest.approx(4 * H) and narrow.crossed
    assert ev.narrowest_passage_m == pytest.approx(4 * H) and ev.narrowest_passage_crossed is True

    merged = occ.copy()
    merged[12:28, 28:32] = True
    mtruth = ground_truth(merged, grid)
    seg = np.clip(mtruth.labels, 0, None)
    ev = evaluate_map(seg, mtruth.gvd, truth, planner=None)
    assert ev.n_obstacles == 1 and not ev.count_correct
    assert ev.narrowest_passage_crossed is False
    truth_passage = [p for p in ev.passages if p.sites == (1, 2)][0]
    assert not truth_passage.crossed
    assert ev.free_as_obstacle_fraction == pytest.approx(16 * 4 / (~occ).sum())
    assert ev.iou == (pytest.approx(16 * 18 / (16 * 40)), pytest.approx(16 * 18 / (16 * 40)))


# --------------------------------------------------------------------------- NEES and validation


def test_nees_from_a_log_with_true_positions():
    k = 6
    sigma = 0.1
    cov = np.tile(np.eye(2) * sigma**2, (k, 1, 1))
    mean = np.zeros((k, 2))
    true = np.column_stack([np.full(k, sigma), np.zeros(k)])  # one sigma off: NEES 1
    log = RobotLog(np.zeros(k, np.int64), np.arange(k, dtype=float), mean, cov, true)
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, planner=None, log=log)
    assert ev.nees == pytest.approx(1.0)
    no_truth = RobotLog(np.zeros(k, np.int64), np.arange(k, dtype=float), mean, cov, None)
    ev = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, planner=None, log=no_truth)
    assert ev.nees is None and ev.to_dict()["nees"] is None


def test_bad_arrays_raise_parameter_errors():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    with pytest.raises(ParameterError, match="obstacles: expected shape"):
        evaluate_map(np.zeros((3, 3), np.int32), truth.gvd, truth)
    with pytest.raises(ParameterError, match="agvd"):
        evaluate_map(np.zeros(occ.shape, np.int32), np.full(occ.shape, 0.5), truth)
    with pytest.raises(ParameterError, match="integer obstacle labels"):
        evaluate_map(np.zeros(occ.shape), truth.gvd, truth)
    with pytest.raises(ParameterError, match="n_pairs"):
        evaluate_map(np.zeros(occ.shape, np.int32), truth.gvd, truth, n_pairs=-1)


def test_to_dict_has_the_contract_keys():
    occ, grid = _two_squares()
    truth = ground_truth(occ, grid)
    d = evaluate_map(np.clip(truth.labels, 0, None), truth.gvd, truth, n_pairs=5).to_dict()
    for key in ("true_obstacles", "n_obstacles", "count_correct", "iou", "mean_iou", "agvd_error_mean_m",
                "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells_in_obstacles", "agvd_min_clearance_m",
                "agvd_betti", "agvd_topology_ok", "planning_success", "planning_safe", "nees"):
        assert key in d
    assert d["agvd_betti"] == [1, 2] and d["iou"] == [1.0, 1.0]
