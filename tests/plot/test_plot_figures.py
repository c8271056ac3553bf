"""The figures of issue 10/11: rasters drawn as images (cheap on big maps), legends that do not cover
the data, the truth outlined, the true GVD beside the AGVD, a sample of robots.

References: block reductions written with plain loops, the raster itself, and the exact
reference GVD of the test's own map.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.patches import PathPatch

from swarmtopo import plot
from swarmtopo.domain import Domain, OccupancyGrid, load_domain
from swarmtopo.domain._model import RasterMap
from swarmtopo.grid import Grid
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, build_from_occupancy
from swarmtopo.plot._base import MAX_DISPLAY_PIXELS, display_raster
from swarmtopo.plot._figures import truth_figure

plt = plot.pyplot()  # the Agg backend


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _blocks(a: np.ndarray, k: int, fn) -> np.ndarray:
    ny, nx = a.shape
    out = np.empty((-(-ny // k), -(-nx // k)), dtype=float)
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = fn(a[i * k:(i + 1) * k, j * k:(j + 1) * k])
    return out


@pytest.mark.parametrize("shape", [(2500, 1300), (1001, 1001), (999, 3001)])
def test_display_raster_matches_block_loops(shape):
    rng = np.random.default_rng(1)
    mask = rng.random(shape) < 0.001
    vals = rng.random(shape)
    k = -(-max(shape) // MAX_DISPLAY_PIXELS)
    small = display_raster(mask, "any")
    assert max(small.shape) <= MAX_DISPLAY_PIXELS
    np.testing.assert_array_equal(small, _blocks(mask, k, np.max).astype(bool))
    np.testing.assert_allclose(display_raster(vals, "mean"), _blocks(vals, k, np.mean))
    np.testing.assert_array_equal(display_raster(vals, "pick"), vals[::k, ::k])


def test_small_rasters_are_drawn_cell_by_cell():
    a = np.arange(12).reshape(3, 4)
    assert display_raster(a) is a


def test_a_one_cell_line_survives_the_reduction_of_a_big_map():
    n = 3000
    agvd = np.zeros((n, n), bool)
    agvd[1234, :] = True  # a one-cell-thick horizontal roadmap edge
    ax = plot.plot_agvd(agvd, Grid(0.01, (0.0, 0.0), (n, n)))
    shown = np.asarray(ax.images[-1].get_array().mask)  # masked where there is no AGVD
    assert max(shown.shape) <= MAX_DISPLAY_PIXELS
    rows = np.nonzero(~shown.all(axis=1))[0]
    k = -(-n // MAX_DISPLAY_PIXELS)
    assert rows.tolist() == [1234 // k] and (~shown[1234 // k]).all()


def _raster_domain() -> Domain:
    free = np.ones((40, 60), bool)
    free[10:20, 10:25] = False
    free[25:30, 40:55] = False
    return Domain("raster", 3.0, 2.0, raster=RasterMap(free, 0.05, (0.0, 0.0)))


def test_a_map_server_domain_is_drawn_as_its_raster_not_as_polygons():
    d = _raster_domain()
    ax = plot.plot_domain(d)
    assert not [p for p in ax.patches if isinstance(p, PathPatch)]
    img = ax.images[0]
    np.testing.assert_array_equal(~np.asarray(img.get_array().mask), ~d.raster.free)
    assert tuple(img.get_extent()) == (0.0, 3.0, 0.0, 2.0)


def test_probability_is_an_image_in_the_papers_bands():
    grid = Grid(0.1, (0.0, 0.0), (5, 6))
    p = np.linspace(0, 0.9, 30).reshape(5, 6)
    ax = plot.plot_probability(p, grid)
    img = ax.images[0]
    np.testing.assert_allclose(img.get_array(), p)
    np.testing.assert_allclose(img.norm.boundaries, np.linspace(0, 0.9, 11))


def test_segmentation_has_a_legend_beside_the_map_and_the_true_outlines():
    labels = np.zeros((40, 40), np.int32)
    for k in range(10):
        labels[2 + 4 * (k // 5) * 2:4 + 4 * (k // 5) * 2, 2 + 7 * (k % 5):5 + 7 * (k % 5)] = k + 1
    labels[0, :] = -1
    truth = labels != 0
    ax = plot.plot_segmentation(labels, Grid(0.05, (0.0, 0.0), (40, 40)), boundary=(labels > 0).astype(np.int32),
                                truth=truth)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:8] == [f"obstacle {k}" for k in range(1, 9)]
    assert "... 2 more" in texts and "attached to the wall" in texts and "obstacle boundary" in texts
    assert "true obstacles (outline)" in texts
    assert ax.get_legend().get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1  # beside, not over
    assert [c for c in ax.collections if hasattr(c, "levels") and list(c.levels) == [0.5]]  # the truth's contour


def test_segmentation_pales_the_keep_out_margin_outside_the_estimate():
    labels = np.zeros((40, 40), np.int32)
    labels[10:30, 10:30] = 1
    estimate = np.zeros_like(labels)
    estimate[12:28, 12:28] = 1
    grid = Grid(0.05, (0.0, 0.0), (40, 40))
    ax = plot.plot_segmentation(labels, grid, estimate=estimate)
    assert "keep-out margin (pale)" in [t.get_text() for t in ax.get_legend().get_texts()]
    wash = ax.get_images()[-1]
    shown = ~np.ma.getmaskarray(wash.get_array())
    np.testing.assert_array_equal(shown, (labels > 0) & (estimate == 0))
    same = plot.plot_segmentation(labels, grid, estimate=labels)  # no margin: nothing washed, no entry
    assert "keep-out margin (pale)" not in [t.get_text() for t in same.get_legend().get_texts()]
    assert len(same.get_images()) == 1


def test_segmentation_outlines_a_shapes_domain_with_its_polygons():
    d = load_domain("square-3")
    grid = Grid(0.05, (0.0, 0.0), (40, 40))
    ax = plot.plot_segmentation(np.zeros((40, 40), np.int32), grid, truth=d)
    outlines = [p for p in ax.patches if isinstance(p, PathPatch)]
    assert len(outlines) == len(d.obstacles)
    assert all(p.get_facecolor()[3] == 0 for p in outlines)  # outlines, not fills


def _log(n_robots: int) -> RobotLog:
    robot = np.repeat(np.arange(n_robots), 5)
    t = np.tile(np.arange(5.0), n_robots)
    mean = np.column_stack([0.1 + 0.05 * t + 0.01 * robot, 0.1 + 0.05 * robot])
    cov = np.tile(np.eye(2) * 1e-4, (len(robot), 1, 1))
    return RobotLog(robot=robot, t=t, mean=mean, cov=cov)


def test_the_trajectories_are_a_spread_sample_with_the_legend_outside():
    d = load_domain("square-1")
    ax = plot.plot_log(_log(10), d, n_robots=4)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts[:4] == ["robot 0", "robot 3", "robot 6", "robot 9"]
    assert "estimate (mean)" in texts and "2-sigma ellipse" in texts
    assert ax.get_legend().get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1
    assert ax.get_title().startswith("4 of 10 robots")


def _two_squares() -> tuple[np.ndarray, Grid]:
    occ = np.zeros((40, 40), bool)
    occ[8:16, 8:16] = True
    occ[24:32, 22:30] = True
    return occ, Grid(0.05, (0.0, 0.0), (40, 40))


def test_the_truth_figure_puts_the_true_gvd_beside_the_agvd():
    from swarmtopo._digital import interior_components
    from swarmtopo.gvd import reference_gvd

    occ, grid = _two_squares()
    result = build_from_occupancy(OccupancyGrid(occ, grid, "two"), BuildParams())
    fig = truth_figure(result.agvd.mask, occ, grid)
    left, right = fig.axes[:2]
    assert left.get_title() == "built roadmap (AGVD)" and right.get_title().startswith("true GVD")
    drawn = ~np.asarray(right.images[-1].get_array().mask)
    np.testing.assert_array_equal(drawn, reference_gvd(interior_components(occ)[0], grid))
    assert "ground truth" in fig.get_suptitle()


def test_build_figures_of_an_occupancy_build_include_the_truth_figure(tmp_path):
    occ, grid = _two_squares()
    result = build_from_occupancy(OccupancyGrid(occ, grid, "two"), BuildParams())
    written = {p.name for p in plot.write_build_figures(result, tmp_path)}
    assert {"p_free.png", "segmentation.png", "agvd.png", "agvd_truth.png"} <= written


def test_plans_mark_start_and_goal_over_the_roadmap():
    from swarmtopo.topomap import TopoMap

    occ, grid = _two_squares()
    tm = TopoMap.from_result(build_from_occupancy(OccupancyGrid(occ, grid, "two"), BuildParams()))
    paths = tm.plan((0.2, 0.2), (1.8, 1.8), k=1).paths
    ax = plot.plot_topomap(tm, paths=paths)
    marks = {c.get_label(): c for c in ax.collections if isinstance(c, PathCollection)}
    assert {"start", "goal", "roadmap node"} <= set(marks)
    assert marks["start"].get_zorder() > max(line.get_zorder() for line in ax.lines)
