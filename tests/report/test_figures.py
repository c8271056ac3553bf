"""swarmtopo.plot: every figure takes ax=None and returns its Axes; what each draws is checked on
constructed maps whose content is known."""

from __future__ import annotations

import numpy as np
import pytest

from swarmtopo import plot
from swarmtopo.domain import OccupancyGrid, load_domain, rasterize
from swarmtopo.grid import Grid
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import BuildParams, build_from_occupancy
from swarmtopo.topomap import TopoMap

H = 0.05
plt = plot.pyplot()  # the Agg backend unless one was chosen


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _two_squares() -> tuple[np.ndarray, Grid]:
    occ = np.zeros((40, 40), dtype=bool)
    occ[8:16, 8:16] = True
    occ[24:32, 22:30] = True
    return occ, Grid(H, (0.0, 0.0), (40, 40))


def _topomap() -> TopoMap:
    occ, grid = _two_squares()
    result = build_from_occupancy(OccupancyGrid(occ, grid, "two squares"), BuildParams())
    return TopoMap.from_result(result)


def test_plot_topomap_draws_every_edge_and_path():
    tm = _topomap()
    paths = tm.plan((0.1, 0.1), (1.9, 1.9), k=2).paths
    assert len(paths) == 2
    ax = plot.plot_topomap(tm, paths=paths)
    n_edges = tm.graph.number_of_edges()
    # one line per edge, one per path; the paths are drawn over the edges, with their own colours
    assert len(ax.lines) == n_edges + len(paths)
    for line, path in zip(ax.lines[n_edges:], paths):
        assert np.allclose(line.get_xydata(), path.polyline)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[:2] == ["roadmap", "roadmap node"]
    assert labels[2].startswith(f"path 1: {paths[0].length:.2f} m") and labels[3].startswith("path 2")
    assert labels[4:] == ["start", "goal"]
    # the roadmap lies under every path
    assert max(line.get_zorder() for line in ax.lines[:n_edges]) < min(line.get_zorder() for line in ax.lines[n_edges:])
    marks = {c.get_label(): c.get_offsets()[0] for c in ax.collections}
    assert np.allclose(marks["start"], paths[0].polyline[0]) and np.allclose(marks["goal"], paths[0].polyline[-1])
    # the legend is outside the map
    assert ax.get_legend().get_bbox_to_anchor().y1 < ax.get_window_extent().y0 + 1
    assert ax.get_title() == f"roadmap: {tm.graph.number_of_nodes()} nodes, {n_edges} edges, 2 obstacle(s)"
    assert ax.get_xlim() == (0.0, 2.0) and ax.get_ylim() == (0.0, 2.0)


def test_plot_topomap_into_given_axes_without_paths_or_nodes():
    tm = _topomap()
    fig, ax = plt.subplots()
    assert plot.plot_topomap(tm, ax=ax, nodes=False, title="t") is ax
    assert ax.get_legend() is None and not ax.collections and ax.get_title() == "t"
    assert len(ax.lines) == tm.graph.number_of_edges()


def test_write_build_figures_writes_the_papers_figures(tmp_path):
    domain = load_domain("square-3")
    occ = rasterize(domain, 0.05)
    result = build_from_occupancy(occ, BuildParams(resolution=0.05), domain=domain)
    written = plot.write_build_figures(result, tmp_path / "figs")
    # no barcode for an occupancy build (no persistent homology); the truth figure with a domain
    assert [p.name for p in written] == ["p_free.png", "segmentation.png", "agvd.png", "agvd_truth.png"]
    for p in written:
        assert p.parent == tmp_path / "figs" and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(p.name for p in written)
    assert not plt.get_fignums()  # every figure closed


def test_plot_wave_stage_colours_the_reached_cells_by_site():
    grid = Grid(1.0, (0.0, 0.0), (3, 4))
    distance = np.array([[0.0, 1.0, 2.0, 3.0]] * 3)
    sites = np.array([[1, 1, 2, 2]] * 3)
    obstacles = np.zeros((3, 4), np.int32)
    obstacles[:, 0] = 1
    agvd = np.zeros((3, 4), bool)
    agvd[:, 2] = True
    ax = plot.plot_wave_stage(distance, sites, grid, 2.0, obstacles=obstacles, agvd=agvd)
    img, occ, front = (np.ma.getdata(im.get_array()) for im in ax.images)
    assert np.array_equal(img, [[0, 1, 2, 0]] * 3)  # obstacle and unreached cells are white (0)
    assert np.array_equal(np.ma.getmaskarray(ax.images[1].get_array()), obstacles == 0)
    assert np.array_equal(~np.ma.getmaskarray(ax.images[2].get_array()), agvd)  # the front reached so far
    assert ax.get_title() == "wave distance ≤ 2 m"


def _groups() -> list[dict]:
    rate = {(5, 20.0): 0.0, (50, 20.0): 0.5, (5, 80.0): 0.5, (50, 80.0): 1.0}
    return [{"domain": dom, "robots": n, "duration_s": t, "speed_m_s": 0.2, "count_correct_rate": r}
            for dom in ("a", "b") for (n, t), r in rate.items()]


def test_plot_success_rate_draws_one_line_per_duration():
    ax = plot.plot_success_rate(_groups(), "a", n_seeds=4)
    assert [line.get_label() for line in ax.lines] == ["T = 20 s", "T = 80 s"]
    assert np.array_equal(ax.lines[0].get_xydata(), [[5, 0.0], [50, 0.5]])
    assert np.array_equal(ax.lines[1].get_xydata(), [[5, 0.5], [50, 1.0]])
    assert ax.get_xscale() == "log"  # 50 >= 4 * 5
    assert ax.get_title() == "a: correct number of obstacles (4 seeds)"
    ax = plot.plot_success_rate(_groups(), "b", n_seeds=4, show_speed=True)
    assert ax.lines[0].get_label() == "T = 20 s, v = 0.2 m/s"


def test_write_success_figure_has_one_panel_per_domain(tmp_path):
    path = plot.write_success_figure(_groups(), tmp_path / "s.png", n_seeds=4)
    assert path == tmp_path / "s.png" and path.read_bytes()[:4] == b"\x89PNG"
    assert not plt.get_fignums()


def _log() -> RobotLog:
    k = 12
    t = np.arange(k, dtype=float)
    mean = np.stack([0.2 + 0.05 * t, np.full(k, 0.2)], axis=1)
    cov = np.tile(np.eye(2) * 1e-4, (k, 1, 1))
    return RobotLog(np.zeros(k, np.int64), t, mean, cov, None)


@pytest.mark.parametrize("draw", [
    lambda ax, occ, grid: plot.plot_domain(load_domain("square-3"), ax),
    lambda ax, occ, grid: plot.plot_log(_log(), None, ax),
    lambda ax, occ, grid: plot.plot_probability(np.where(occ, 0.0, 0.9), grid, ax),
    lambda ax, occ, grid: plot.plot_filtration(np.where(occ, 0.0, 0.9), grid, 0.5, ax),
    lambda ax, occ, grid: plot.plot_segmentation(occ.astype(np.int32), grid, ax),
    lambda ax, occ, grid: plot.plot_agvd(~occ, grid, ax, obstacles=occ.astype(np.int32)),
    lambda ax, occ, grid: plot.plot_barcode([{"dim": 0, "birth": 0.1, "death": None}], ax),
    lambda ax, occ, grid: plot.plot_wave_stage(np.ones(occ.shape), np.ones(occ.shape, int), grid, 0.5, ax,
                                               obstacles=occ.astype(int), agvd=~occ),
    lambda ax, occ, grid: plot.plot_topomap(_topomap(), ax=ax),
])
def test_every_plot_draws_into_the_given_axes_or_a_new_one(draw):
    occ, grid = _two_squares()
    fig, ax = plt.subplots()
    assert draw(ax, occ, grid) is ax
    new = draw(None, occ, grid)
    assert new is not ax and new.figure is not fig
