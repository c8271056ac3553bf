"""The HTML report: self-contained, and checked in a real browser (headless Chromium)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from swarmtopo.cli import main
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import ParameterError
from swarmtopo.evaluate import ground_truth
from swarmtopo.logs import RobotLog, write_log
from swarmtopo.report import render_report, write_report

H = 0.04


def _make_out(out: Path, *, with_log: bool = True) -> Path:
    """A complete output folder with plausible maps, barcode and log (no pipeline needed)."""
    domain = load_domain("square-3")
    occ = rasterize(domain, H)
    truth = ground_truth(occ.occupied, occ.grid, name=domain.name)
    rng = np.random.default_rng(0)
    p_free = np.clip(0.9 * truth.clearance / 0.15, 0.0, 0.9) * (1 - 0.1 * rng.random(occ.grid.shape))
    labels = np.clip(truth.labels, 0, None).astype(np.int32)
    boundary = np.where((labels > 0) & (truth.clearance == 0) & (np.roll(labels, 1, 0) == 0), labels, 0)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "maps.npz", p_free=p_free, obstacles=labels, agvd=truth.gvd,
                        boundary=boundary.astype(np.int32), distance=truth.clearance, sites=truth.sites)
    bars = ([{"dim": 0, "birth": 0.1, "death": None}] + [{"dim": 0, "birth": 0.1, "death": 0.1 + 0.05 * i}
                                                         for i in range(1, 6)]
            + [{"dim": 1, "birth": 0.2 + 0.05 * i, "death": None} for i in range(3)]
            + [{"dim": 1, "birth": 0.3, "death": 0.55}])
    summary = {"version": "0.1.0", "source": "log", "n_obstacles": 3, "delta_opt": 0.55, "alpha_opt": 0.45,
               "barcode": bars, "grid": occ.grid.to_dict(), "agvd": {"cells": int(truth.gvd.sum()),
                                                                   "method": "euclidean"},
               "parameters": {"resolution": H, "rescale": "quantile", "delta_min": 0.1, "delta_max": 0.9},
               "timings_s": {"probability_map": 0.5}, "domain": domain.to_dict(),
               "log": {"records": 60, "robots": 3, "metadata": {"parameters": {"n_robots": 3, "duration": 20.0},
                                                                "seed": 0}}}
    (out / "summary.json").write_text(json.dumps(summary))
    if with_log:
        k = 20
        t = np.tile(np.arange(k, dtype=float), 3)
        robot = np.repeat(np.arange(3), k)
        true = np.column_stack([0.2 + 0.08 * (t % 20), 0.15 + 0.5 * robot + 0.02 * t])
        var = 1e-4 * (1 + t)
        cov = np.zeros((3 * k, 2, 2))
        cov[:, 0, 0] = cov[:, 1, 1] = var
        mean = true + 0.01 * rng.standard_normal(true.shape)
        write_log(RobotLog(robot, t, mean, cov, true), out / "log.npz")
    return out


# --------------------------------------------------------------------------- without a browser


@pytest.fixture(scope="module")
def report_page(tmp_path_factory) -> Path:
    """One report, written by ``swarmtopo report OUT --evaluate`` and shared by the tests below."""
    out = _make_out(tmp_path_factory.mktemp("report") / "out")
    assert main(["report", str(out), "--evaluate"]) == 0
    assert (out / "evaluation.json").exists()
    return out / "report.html"


def test_report_is_self_contained(report_page):
    text = report_page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    srcs = re.findall(r'<img src="([^"]+)"', text)
    assert len(srcs) == 8  # trajectories, p_free, filtration, barcode, segmentation, wave, AGVD, roadmap
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    assert not re.search(r'(src|href)="(?!data:|#)', text)  # nothing loaded from outside
    assert "<script" not in text
    for heading in ("Fig. 2", "Fig. 3", "Fig. 4", "Fig. 5", "Fig. 6", "Fig. 7", "Robot trajectories",
                    "Evaluation against the true map", "Parameters"):
        assert heading in text
    assert "3 / 3 (correct)" in text and "over the true obstacles" in text
    roadmap = text[text.index("id=roadmap"):]
    assert "Roadmap graph and an example plan" in roadmap and "Example plan from" in roadmap
    assert "distinct homotopy classes" in roadmap
    assert "The true obstacles are outlined in red" in text
    assert "the true GVD of the true obstacles" in text  # beside the built AGVD


def test_report_without_log_or_evaluation(tmp_path):
    out = _make_out(tmp_path / "out", with_log=False)
    path = write_report(out, path=tmp_path / "page.html", title="no log")
    text = path.read_text(encoding="utf-8")
    assert len(re.findall(r"<img ", text)) == 7
    assert "No evaluation" in text and "<title>no log</title>" in text
    assert not (out / "report.html").exists()


def test_report_bad_folder_names_the_file(tmp_path):
    with pytest.raises(ParameterError, match=r"summary\.json: no such file"):
        render_report(tmp_path)
    assert main(["report", str(tmp_path)]) == 2


def test_report_bad_maps_name_the_file(tmp_path):
    out = _make_out(tmp_path / "out", with_log=False)
    with np.load(out / "maps.npz") as z:
        maps = {k: z[k] for k in z.files}
    np.savez_compressed(out / "maps.npz", **{k: v for k, v in maps.items() if k != "p_free"})
    with pytest.raises(ParameterError, match=r"maps\.npz: missing array\(s\) 'p_free'"):
        render_report(out)
    maps["distance"] = maps["distance"][:-1]
    np.savez_compressed(out / "maps.npz", **maps)
    with pytest.raises(ParameterError, match=r"maps\.npz: array 'distance' has shape .*\(the grid of summary\.json\)"):
        render_report(out)
    (out / "maps.npz").unlink()
    with pytest.raises(ParameterError, match=r"maps\.npz: no such file"):
        render_report(out)
    assert main(["report", str(out)]) == 2


def test_report_evaluation_that_is_not_an_object_names_the_file(tmp_path, capsys):
    out = _make_out(tmp_path / "out", with_log=False)
    (out / "evaluation.json").write_text("[1, 2]")
    with pytest.raises(ParameterError, match=r"evaluation\.json: expected a JSON object"):
        render_report(out)
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "evaluation.json" in err
    assert not (out / "report.html").exists()


# --------------------------------------------------------------------------- in the browser


@pytest.mark.browser
def test_report_renders_in_headless_chromium(headless_chrome, report_page, tmp_path):
    page = report_page
    driver = headless_chrome()
    driver.get(page.resolve().as_uri())
    assert driver.title == "swarmtopo report: square-3"
    images = driver.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth, i.naturalHeight]);")
    assert len(images) == 8
    for alt, complete, width, height in images:
        assert complete and width > 0 and height > 0, f"image {alt!r} did not load"
    logs = driver.get_log("browser")
    errors = [e for e in logs if e.get("level") == "SEVERE"]
    assert not errors, f"console errors: {errors}"
    height = int(driver.execute_script("return document.body.scrollHeight"))
    driver.set_window_size(1200, min(max(height, 900), 8000))
    shot = tmp_path / "report.png"
    assert driver.save_screenshot(str(shot))
    data = shot.read_bytes()
    assert len(data) > 10_000 and data[:8] == b"\x89PNG\r\n\x1a\n"
