"""The three-state segmentation of significant features (segment_features), on synthetic maps.

The references are the true shapes the maps are made from: blurred discs (``p_free = 1 -`` the
Gaussian-smoothed indicator of the disc, a blurred step with its half-maximum on the disc's
edge), coverage maps set by hand, and hand-made features (birth, death, death cell).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy import ndimage

from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.segmentation import FREE, OBSTACLE, UNKNOWN, segment_features, segment_obstacles
from swarmtopo.topology import persistent_homology, significant_features

CROSS = ndimage.generate_binary_structure(2, 1)
H = 0.01  # metres per cell
BLUR = 3.0  # cells: the positional blur of the synthetic maps (sigma_eff = 3 cm)


def disc(shape, cy, cx, r):
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (y - cy) ** 2 + (x - cx) ** 2 <= r * r


def blurred(truth: np.ndarray) -> np.ndarray:
    """``p_free = 1 - G * truth`` (mode nearest: the grid's edge continues the map)."""
    return np.clip(1.0 - ndimage.gaussian_filter(truth.astype(float), BLUR, mode="nearest"), 0.0, 1.0)


def hole(cell, birth=0.1, death=0.9, significant=True):
    return SimpleNamespace(birth=birth, death_clipped=death, persistence=death - birth, death_cell=cell,
                           significant=significant)


def run(p, features, *, coverage=None, score=None, **kw):
    grid = Grid(H, (0.0, 0.0), p.shape)
    cov = np.ones(p.shape) if coverage is None else coverage
    return segment_features(p, features, score=p if score is None else score, coverage=cov,
                            sigma_eff_m=BLUR * H, grid=grid, **kw)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def check_consistent(seg):
    """state is exactly {0, 1, 2}-valued and agrees with labels and unknown_labels."""
    assert seg.state.dtype == np.int8
    assert set(np.unique(seg.state).tolist()) <= {FREE, OBSTACLE, UNKNOWN}
    np.testing.assert_array_equal(seg.state == OBSTACLE, seg.labels != 0)
    np.testing.assert_array_equal(seg.state == UNKNOWN, (seg.unknown_labels > 0) | seg.candidates)
    assert not (seg.candidates & (seg.unknown_labels > 0)).any()  # candidate holes are not unknown regions
    np.testing.assert_array_equal(seg.explored_state, np.where(seg.candidates, FREE, seg.state))
    assert sorted(set(np.unique(seg.labels[seg.labels > 0]).tolist())) == list(range(1, seg.n_obstacles + 1))
    assert len(seg.feature_index) == seg.n_obstacles
    # different labels never 4-adjacent; interior obstacles never on the grid border
    lab = seg.labels
    for a, b in ((lab[:, :-1], lab[:, 1:]), (lab[:-1, :], lab[1:, :])):
        assert not ((a != 0) & (b != 0) & (a != b)).any()
    edge = np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]])
    assert not (edge > 0).any()
    np.testing.assert_array_equal(seg.boundary != 0, (lab != 0) & ~ndimage.binary_erosion(lab != 0, CROSS))


TWO_DISCS = [((40, 45), 14), ((75, 110), 10)]


def two_disc_map(shape=(120, 150)):
    truths = [disc(shape, cy, cx, r) for (cy, cx), r in TWO_DISCS]
    return truths, blurred(truths[0] | truths[1])


def test_grown_obstacles_match_the_true_discs_and_cores_lie_inside():
    truths, p = two_disc_map()
    seg = run(p, [hole(c) for c, _ in TWO_DISCS])
    check_consistent(seg)
    assert seg.n_obstacles == 2
    for i, truth in enumerate(truths, start=1):
        grown = seg.labels == i
        assert iou(grown, truth) >= 0.8
        core = seg.core == i
        assert core.any() and not (core & ~truth).any()  # the ungrown core is inside the disc
        assert not (core & ~grown).any()  # growth only adds cells
    assert seg.feature_index == (0, 1)  # labels by lowest flat index: the lower disc first


def test_labels_follow_lowest_flat_index_not_feature_order():
    truths, p = two_disc_map()
    seg = run(p, [hole(TWO_DISCS[1][0]), hole(TWO_DISCS[0][0])])
    assert seg.n_obstacles == 2
    assert seg.feature_index == (1, 0)
    assert seg.labels[TWO_DISCS[0][0]] == 1 and seg.labels[TWO_DISCS[1][0]] == 2


def test_growth_reaches_the_half_maximum_edge_of_a_blurred_map():
    """With a core well inside the disc (a high birth), growth takes the obstacle to its edge."""
    shape = (100, 100)
    truth = disc(shape, 50, 50, 18)
    p = blurred(truth)
    seg = run(p, [hole((50, 50), birth=0.7, death=0.9)])  # mid-life 0.8: a core well inside
    core, grown = seg.core == 1, seg.labels == 1
    assert iou(core, truth) < 0.8 <= iou(grown, truth)
    d = ndimage.distance_transform_edt(~truth)
    assert d[grown].max() <= 3 * BLUR  # within the growth reach of 3 sigma_eff


def test_an_unexplored_low_probability_region_is_unknown_never_an_obstacle():
    truths, p = two_disc_map()
    cov = np.ones(p.shape)
    cov[55:100, 85:140] = 0.5  # the second disc's ring is poorly covered
    seg = run(p, [hole(c) for c, _ in TWO_DISCS], coverage=cov)
    check_consistent(seg)
    assert seg.n_obstacles == 1 and seg.feature_index == (0,)
    assert iou(seg.labels == 1, truths[0]) >= 0.8
    assert (seg.labels[truths[1]] == 0).all()
    assert (seg.state[truths[1]] == UNKNOWN).all()
    assert (seg.state[55:100, 85:140] == UNKNOWN).all()  # low coverage, not an obstacle
    (region,) = seg.unknown_regions
    assert region.label == 1
    assert region.area_m2 == pytest.approx((seg.state == UNKNOWN).sum() * H * H)
    assert region.bbox == pytest.approx((0.85, 1.40, 0.55, 1.00))
    assert region.mean_coverage == pytest.approx(0.5)
    assert region.to_dict()["bbox"] == list(region.bbox)


def test_the_ring_test_uses_the_level():
    truths, p = two_disc_map()
    cov = np.full(p.shape, 0.995)
    assert run(p, [hole(TWO_DISCS[0][0])], coverage=cov, level=0.99).n_obstacles == 1
    seg = run(p, [hole(TWO_DISCS[0][0])], coverage=cov, level=0.999)
    assert seg.n_obstacles == 0 and (seg.state[truths[0]] == UNKNOWN).all()


def test_an_obstacle_touching_the_boundary_is_a_wall():
    shape = (80, 100)
    truth = disc(shape, 0, 50, 15)  # a half disc on the south wall
    p = blurred(truth)
    seg = run(p, [])
    check_consistent(seg)
    assert seg.n_obstacles == 0
    walls = seg.labels == -1
    assert walls.any() and iou(walls, truth) >= 0.8
    assert (seg.state[walls] == OBSTACLE).all()
    assert seg.alpha == pytest.approx(0.1)  # wall cells: the cells that never enter (p_free < 0.1)


def test_an_unexplored_region_on_the_boundary_is_unknown_not_a_wall():
    shape = (80, 100)
    truth = disc(shape, 0, 50, 15)
    cov = np.ones(shape)
    cov[:30, 25:75] = 0.2
    seg = run(blurred(truth), [], coverage=cov)
    check_consistent(seg)
    assert not (seg.labels != 0).any()
    assert (seg.state[truth] == UNKNOWN).all()


def test_nested_features_get_separate_obstacles():
    """Two pits joined by a bridge: at the elder's mid-life level they are one component."""
    shape = (60, 90)
    f = np.full(shape, 0.05)
    a, c = disc(shape, 30, 25, 8), disc(shape, 30, 62, 8)
    f[a | c] = 0.95
    f[28:33, 25:62] = np.maximum(f[28:33, 25:62], 0.65)  # the bridge enters at 0.65
    p = 1.0 - f
    feats = [hole((30, 25), birth=0.1, death=0.9), hole((30, 62), birth=0.65, death=0.9)]
    seg = run(p, feats)
    check_consistent(seg)
    assert seg.n_obstacles == 2
    assert (seg.core[a] == seg.labels[30, 25]).all() and (seg.core[c] == seg.labels[30, 62]).all()
    assert seg.labels[30, 25] != seg.labels[30, 62]


def test_the_same_map_through_persistent_homology():
    truths, p = two_disc_map()
    feats = significant_features(persistent_homology(p, locations=True), sigma_p=0.05)
    seg = run(p, feats)
    assert seg.n_obstacles == 2
    assert all(feats[j].significant for j in seg.feature_index)
    for i, truth in enumerate(truths, start=1):
        assert iou(seg.labels == i, truth) >= 0.8


def test_insignificant_features_are_not_obstacles():
    _, p = two_disc_map()
    feats = [hole(TWO_DISCS[0][0], death=0.85, significant=False), hole(TWO_DISCS[1][0])]  # a finite bar
    seg = run(p, feats)
    assert seg.n_obstacles == 1 and seg.feature_index == (1,)
    assert seg.labels[TWO_DISCS[0][0]] == 0 and seg.state[TWO_DISCS[0][0]] == FREE


def test_insignificant_arrows_are_unknown_by_default():
    """A pocket no record reached (an arrow) whose persistence is too low to count: not known free."""
    truths, p = two_disc_map()
    feats = [hole(TWO_DISCS[0][0], birth=0.7, significant=False), hole(TWO_DISCS[1][0])]
    seg = run(p, feats)
    check_consistent(seg)
    assert seg.n_obstacles == 1 and seg.state[TWO_DISCS[0][0]] == UNKNOWN
    assert not ((seg.unknown_labels > 0) & ~truths[0]).any()
    free = run(p, feats, uncertain=())
    assert free.state[TWO_DISCS[0][0]] == FREE and not free.unknown.any()


def test_close_obstacles_are_grown_without_touching():
    shape = (70, 90)
    truth_a, truth_b = disc(shape, 35, 30, 12), disc(shape, 35, 57, 12)  # 3 free cells apart: blurred shut
    p = blurred(truth_a | truth_b)
    feats = significant_features(persistent_homology(p, locations=True), sigma_p=0.05)
    seg = run(p, feats)
    check_consistent(seg)  # in particular: the two grown obstacles are not 4-adjacent
    assert seg.n_obstacles == 2
    assert {int(seg.labels[35, 30]), int(seg.labels[35, 57])} == {1, 2}


def test_features_that_share_a_region_without_a_separating_birth_give_one_obstacle():
    """Hand-made features not of one filtration: the more persistent one keeps the region."""
    shape = (70, 90)
    p = blurred(disc(shape, 35, 30, 12) | disc(shape, 35, 57, 12))
    seg = run(p, [hole((35, 30), birth=0.1), hole((35, 57), birth=0.05)])  # no birth above the mid-lives
    assert seg.n_obstacles == 1 and seg.feature_index == (1,)
    assert seg.core[35, 30] == seg.core[35, 57] == 1


def test_threshold_segmentations_keep_their_results_and_get_a_two_state_map():
    p = np.full((5, 6), 0.9)
    p[2, 2:4] = 0.0
    p[0, 0] = 0.0
    seg = segment_obstacles(p, alpha=0.5)
    np.testing.assert_array_equal(seg.state, (seg.labels != 0).astype(np.int8))
    assert seg.feature_index == () and seg.unknown_regions == () and seg.core is None
    assert not seg.unknown.any() and not seg.unknown_labels.any()
    with pytest.raises(ValueError):
        seg.state[0, 0] = 2


@pytest.mark.parametrize("change, match", [
    ({"score": np.ones((3, 3))}, "score"),
    ({"score": -np.ones((40, 40))}, "score"),
    ({"coverage": np.full((40, 40), 1.5)}, "coverage"),
    ({"sigma_eff_m": 0.0}, "sigma_eff_m"),
    ({"level": 1.0}, "level"),
    ({"delta_min": 0.9, "delta_max": 0.1}, "delta_max"),
    ({"features": [hole((40, 3))]}, r"features\[0\]"),
    ({"features": [object()]}, r"features\[0\]"),
    ({"grid": "grid"}, "grid"),
])
def test_invalid_inputs_are_named(change, match):
    p = np.full((40, 40), 0.9)
    kw = {"score": p, "coverage": np.ones_like(p), "sigma_eff_m": 0.03, "grid": Grid(H, (0.0, 0.0), p.shape)}
    features = change.pop("features", [])
    kw.update(change)
    with pytest.raises(ParameterError, match=match):
        segment_features(p, features, **kw)


def test_uncertain_features_become_unknown_not_free():
    truths, p = two_disc_map()
    feats = [hole(TWO_DISCS[0][0]), hole(TWO_DISCS[1][0], death=0.85, significant=False)]
    plain = run(p, feats)
    assert plain.n_obstacles == 1 and (plain.state[TWO_DISCS[1][0]] == FREE)
    seg = run(p, feats, uncertain=[1])
    check_consistent(seg)
    assert seg.n_obstacles == 1 and seg.feature_index == (0,)
    core = seg.unknown_labels > 0
    assert core[TWO_DISCS[1][0]] and not (core & ~truths[1]).any()  # its mid-life region, inside the disc
    np.testing.assert_array_equal(seg.labels, plain.labels)  # the obstacles are not affected
    assert run(p, feats, uncertain=[0]).n_obstacles == 1  # a significant feature stays an obstacle
    with pytest.raises(ParameterError, match="uncertain"):
        run(p, feats, uncertain=[2])


def test_candidate_holes_grow_as_obstacles_do_and_are_blocked_but_explored():
    truths, p = two_disc_map()
    (c0, _), (c1, _) = TWO_DISCS
    feats = [hole(c0), hole(c1, death=0.85, significant=False)]
    seg = run(p, feats, candidates=[1])
    check_consistent(seg)
    assert seg.n_obstacles == 1 and seg.feature_index == (0,)
    np.testing.assert_array_equal(seg.labels, run(p, feats).labels)  # the counted obstacle is not affected
    counted = run(p, [hole(c0), hole(c1, death=0.85)])  # the same hole, counted
    np.testing.assert_array_equal(seg.candidates, counted.labels == counted.labels[c1])  # grown the same way
    assert iou(seg.candidates, truths[1]) > 0.9  # to the true disc's edge
    assert (seg.state[seg.candidates] == UNKNOWN).all() and seg.unknown_regions == ()
    assert not run(p, feats).candidates.any()
    with pytest.raises(ParameterError, match="candidates"):
        run(p, feats, candidates=[5])


def _fit_setup(truth, core):
    """The smoothed score of a blurred `truth` (free level 1) as segment_features smooths it, the
    core's ids and its nearest-core maps."""
    from swarmtopo.segmentation._features import SMOOTH_SIGMAS, smoothed_score
    from swarmtopo.segmentation._grow import nearest_core

    smooth = smoothed_score(blurred(truth), SMOOTH_SIGMAS * BLUR)
    ids = core.astype(np.int32)
    return smooth, ids, nearest_core(ids)


def test_the_fitted_level_of_a_straight_edge_is_half_its_height():
    from swarmtopo.segmentation._features import BLUR_SMOOTHED
    from swarmtopo.segmentation._grow import fit_thresholds

    shape = (80, 120)
    truth = np.zeros(shape, bool)
    truth[:, :60] = True  # a wall-like straight edge at x = 60
    core = np.zeros(shape, bool)
    core[:, :54] = True  # within the reach of 3 sigma_eff of the edge
    smooth, ids, near = _fit_setup(truth, core)
    thr = fit_thresholds(ids, np.array([1.0]), smooth, sigma_cells=BLUR_SMOOTHED * BLUR, reach_cells=3 * BLUR,
                         avoid=np.zeros(shape, bool), nearest=near)
    assert thr[0] == pytest.approx(0.5, abs=0.051)  # one step of the levels' grid
    nan = fit_thresholds(ids, np.array([np.nan]), smooth, sigma_cells=BLUR_SMOOTHED * BLUR, reach_cells=3 * BLUR,
                         avoid=np.zeros(shape, bool), nearest=near)
    assert np.isnan(nan[0])


@pytest.mark.parametrize("radius", [5, 6, 8, 12])
def test_a_small_disc_grows_past_its_half_height_contour_to_its_edge(radius, monkeypatch):
    # a disc of radius comparable to the blur (3 cells) blocks less than half the blur at its edge,
    # so its half-height contour lies inside it; the fitted level reaches the edge
    import swarmtopo.segmentation._grow as grow_module

    shape = (80, 80)
    truth = disc(shape, 40, 40, radius)
    p = blurred(truth)
    seg = run(p, [hole((40, 40), birth=0.6, death=0.9)])  # mid-life 0.75: a core well inside
    check_consistent(seg)
    fitted = iou(seg.labels == 1, truth)
    assert fitted >= 0.85
    monkeypatch.setattr(grow_module, "FIT_LEVELS", (0.5,))  # the half-height rule alone
    half = iou(run(p, [hole((40, 40), birth=0.6, death=0.9)]).labels == 1, truth)
    assert half < fitted


def test_with_candidates_blocks_only_free_cells_and_keeps_them_explored():
    from swarmtopo.segmentation import Segmentation, with_candidates

    rng = np.random.default_rng(3)
    labels = np.zeros((20, 20), np.int32)
    labels[5:9, 5:9] = 1
    state = (labels != 0).astype(np.int8)
    state[15:, 15:] = 2  # unexplored
    state.setflags(write=False)
    labels.setflags(write=False)
    seg = Segmentation(labels, labels.copy(), 1, 0.5, state=state)
    cells = rng.random((20, 20)) < 0.5
    out = with_candidates(seg, cells)
    free = state == 0
    np.testing.assert_array_equal(out.state, np.where(cells & free, 2, state))
    np.testing.assert_array_equal(out.candidates, cells & free)
    np.testing.assert_array_equal(out.explored_state, state)  # the added cells are explored free space
    np.testing.assert_array_equal(seg.state, state)  # the input is unchanged
    assert out.labels is seg.labels and out.n_obstacles == 1 and not out.state.flags.writeable
    with pytest.raises(ParameterError, match="cells"):
        with_candidates(seg, np.zeros((3, 3), bool))
