"""The map's trust in the figures and the report: coverage, the three-state map, the verdict and
each obstacle's confidence. Constructed maps have known content; the report of a real build
must show what its summary.json says."""

from __future__ import annotations

import html
import json
import re

import numpy as np
import pytest

from swarmtopo import plot
from swarmtopo.confidence import ConfidenceParams
from swarmtopo.domain import load_domain
from swarmtopo.errors import ParameterError
from swarmtopo.grid import Grid
from swarmtopo.pipeline import BuildParams, build_map, write_outputs
from swarmtopo.report import render_report
from swarmtopo.swarm import SimulationParams, simulate

plt = plot.pyplot()


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _state() -> tuple[np.ndarray, Grid]:
    state = np.zeros((10, 12), np.int8)
    state[2:5, 2:5] = 1
    state[6:9, 7:11] = 2
    return state, Grid(0.1, (0.0, 0.0), (10, 12))


def test_plot_coverage_shows_the_values_and_the_level_contour():
    grid = Grid(0.1, (0.0, 0.0), (10, 12))
    cov = np.tile(np.linspace(0.0, 1.0, 12), (10, 1))
    ax = plot.plot_coverage(cov, grid, level=0.5)
    (im,) = ax.images
    np.testing.assert_array_equal(np.ma.getdata(im.get_array()), cov)
    assert im.get_clim() == (0.0, 1.0)
    assert len(ax.collections) >= 1  # the contour at the level
    assert len(plot.plot_coverage(cov, grid).collections) == 0
    with pytest.raises(ParameterError, match=r"coverage: expected shape \(10, 12\)"):
        plot.plot_coverage(cov[:, :-1], grid)


def test_plot_state_colours_each_state_and_labels_each_obstacle():
    state, grid = _state()
    obstacles = [{"label": 1, "centroid": [0.35, 0.35], "confidence": 0.875}, {"label": 2, "centroid": [0.9, 0.1],
                                                                            "confidence": None}]
    ax = plot.plot_state(state, grid, obstacles=obstacles)
    (im,) = ax.images
    np.testing.assert_array_equal(np.ma.getdata(im.get_array()), state)
    rgba = im.cmap(im.norm(np.array([0, 1, 2])))
    for k, colour in plot.STATE_COLOURS.items():
        assert np.allclose(rgba[k][:3], plt.matplotlib.colors.to_rgb(colour))
    assert [t.get_text() for t in ax.texts] == ["1: 0.88", "2"]
    assert ax.texts[0].xy == (0.35, 0.35)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["free", "obstacle", "unknown"]
    assert ax.get_title() == f"three-state map ({int((state == 2).sum())} unknown cells)"
    with pytest.raises(ParameterError, match="state: expected values 0, 1 or 2"):
        plot.plot_state(np.full_like(state, 3), grid)


@pytest.mark.parametrize("draw", [
    lambda ax: plot.plot_coverage(np.zeros((10, 12)), _state()[1], ax),
    lambda ax: plot.plot_state(*_state(), ax),
])
def test_trust_plots_draw_into_the_given_axes_or_a_new_one(draw):
    fig, ax = plt.subplots()
    assert draw(ax) is ax
    new = draw(None)
    assert new is not ax and new.figure is not fig


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    domain = load_domain("square-3")
    log = simulate(domain, SimulationParams(), rng=1)  # on this seed: three obstacles, no unknown space
    result = build_map(log, domain, BuildParams(resolution=0.04, confidence=ConfidenceParams(n_bootstrap=6)))
    out = write_outputs(result, tmp_path_factory.mktemp("trust"))
    return out, json.loads((out / "summary.json").read_text())


def test_build_figures_include_coverage_and_state(built):
    out, _ = built
    for name in ("coverage.png", "state.png"):
        assert (out / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_shows_the_verdict_coverage_state_and_each_obstacles_confidence(built):
    out, summary = built
    text = render_report(out, log=False)
    srcs = re.findall(r'<img src="([^"]+)"', text)
    # p_free, coverage, filtration, barcode, segmentation, state, wave, AGVD, roadmap
    assert len(srcs) == 9
    for section in ("id=verdict", "id=coverage", "id=state"):
        assert section in text
    verdict = text[text.index("id=verdict"):text.index("id=evaluation")]
    line = f"verdict: {summary['verdict']} ({summary['n_obstacles_confidence']:.2f}): {summary['n_obstacles']} obstacle"
    assert line in html.unescape(verdict)
    if summary["reason"]:
        assert html.escape(summary["reason"]) in verdict
    if summary["advice"]:
        assert html.escape(summary["advice"]) in verdict
    assert "area, best estimate [m²]</th><th>area, keep-out [m²]" in verdict
    rows = re.findall(r"<tr><td class=num>(\d+)</td><td class=num>([-\d.]+), ([-\d.]+)</td><td class=num>([\d.]+)</td>"
                      r"<td class=num>([\d.]+)</td><td class=num>([^<]+)</td></tr>", verdict)
    assert summary["obstacles"] and [int(r[0]) for r in rows] == [o["label"] for o in summary["obstacles"]]
    for r, o in zip(rows, summary["obstacles"]):
        assert float(r[3]) == pytest.approx(o["estimate_area_m2"], abs=5e-5)
        assert float(r[4]) == pytest.approx(o["area_m2"], abs=5e-5)
        assert float(r[5]) == pytest.approx(o["confidence"], rel=1e-5)
    for k, p in summary["n_obstacles_distribution"].items():
        tag = " (reported)" if int(k) == summary["n_obstacles"] else ""
        assert f"<tr><td class=num>{k}{tag}</td><td class=num>{float(p):.4f}</td></tr>" in verdict
    assert "Unknown regions" not in verdict and not summary["unknown_regions"]


def test_report_lists_the_unknown_regions(built, tmp_path):
    out, summary = built
    regions = [{"label": 1, "bbox": [0.1, 0.5, 1.2, 1.75], "area_m2": 0.125, "mean_coverage": 0.42},
               {"label": 2, "bbox": [1.5, 2.0, 0.0, 0.25], "area_m2": 0.0625, "mean_coverage": 0.9}]
    changed = {**summary, "unknown_regions": regions, "verdict": "uncertain", "reason": "x < y & z", "advice": ""}
    for name in ("maps.npz",):
        (tmp_path / name).write_bytes((out / name).read_bytes())
    (tmp_path / "summary.json").write_text(json.dumps(changed))
    verdict = render_report(tmp_path, log=False)
    verdict = verdict[verdict.index("id=verdict"):verdict.index("id=evaluation")]
    assert "<p class='bad'>verdict: uncertain (" in verdict and "x &lt; y &amp; z" in verdict
    assert "what would help" not in verdict
    rows = re.findall(r"<tr><td class=num>(\d+)</td><td class=num>\[([\d.]+), ([\d.]+)\]</td>"
                      r"<td class=num>\[([\d.]+), ([\d.]+)\]</td><td class=num>([\d.]+)</td>"
                      r"<td class=num>([\d.]+)</td></tr>", verdict)
    assert rows == [("1", "0.10", "0.50", "1.20", "1.75", "0.1250", "0.42"),
                    ("2", "1.50", "2.00", "0.00", "0.25", "0.0625", "0.9")]


def test_report_of_an_old_folder_says_it_has_no_verdict(built, tmp_path):
    out, summary = built
    old = {k: v for k, v in summary.items() if k not in ("n_obstacles_distribution", "n_obstacles_confidence",
                                                          "verdict", "reason", "advice", "obstacles",
                                                          "unknown_regions", "confidence_model")}
    (tmp_path / "summary.json").write_text(json.dumps(old))
    with np.load(out / "maps.npz") as z:
        np.savez_compressed(tmp_path / "maps.npz", **{k: z[k] for k in z.files if k not in ("coverage", "state")})
    text = render_report(tmp_path, log=False)
    assert "No verdict" in text and "id=coverage" not in text and "id=state" not in text
    assert len(re.findall(r"<img ", text)) == 7
