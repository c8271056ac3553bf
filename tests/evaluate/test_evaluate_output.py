"""Evaluating output folders (summary.json + maps.npz) and the ``swarmtopo evaluate`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarmtopo.cli import main
from swarmtopo.domain import load_domain, rasterize
from swarmtopo.errors import DomainError, ParameterError, SwarmtopoError
from swarmtopo.evaluate import (
    evaluate_and_write,
    evaluate_output,
    format_evaluation,
    ground_truth,
    load_evaluation,
    resolve_log,
)
from swarmtopo.logs import RobotLog, write_log
from swarmtopo.outputs import MAP_ARRAYS, OPTIONAL_MAP_ARRAYS, load_maps, load_summary

H = 0.1


def _write_out(out, domain_name: str = "square-3", h: float = H, *, perfect: bool = True):
    """An output folder built by hand from the exact map (no pipeline needed)."""
    domain = load_domain(domain_name)
    occ = rasterize(domain, h)
    truth = ground_truth(occ.occupied, occ.grid, name=domain.name)
    labels = np.clip(truth.labels, 0, None).astype(np.int32)
    if not perfect:
        labels = np.zeros_like(labels)
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out / "maps.npz", p_free=np.where(occ.occupied, 0.0, 0.9), obstacles=labels,
                        agvd=truth.gvd, boundary=np.zeros_like(labels), distance=truth.clearance,
                        sites=truth.sites)
    summary = {"version": "test", "source": "log", "n_obstacles": int(labels.max()), "delta_opt": 0.5,
               "alpha_opt": 0.5, "barcode": [], "grid": occ.grid.to_dict(), "agvd": {"cells": int(truth.gvd.sum())},
               "parameters": {"resolution": h}, "timings_s": {}, "domain": domain.to_dict()}
    (out / "summary.json").write_text(json.dumps(summary))
    return out, truth


def test_hand_made_folder_uses_the_domain_recorded_in_the_summary(tmp_path):
    out, truth = _write_out(tmp_path / "out")
    ev = evaluate_output(out, n_pairs=20)  # domain from summary.json (preset:square-3)
    assert ev.domain == "square-3" and ev.true_obstacles == 3 and ev.count_correct
    assert ev.mean_iou == 1.0 and ev.agvd_error_max_m == 0.0 and ev.agvd_topology_ok
    assert ev.nees is None  # no log.npz


def test_pipeline_on_the_exact_map_scores_perfectly(tmp_path):
    pipeline = pytest.importorskip("swarmtopo.pipeline")
    domain = load_domain("square-3")
    result = pipeline.build_from_occupancy(rasterize(domain, 0.04), pipeline.BuildParams(resolution=0.04),
                                           domain=domain)
    pipeline.write_outputs(result, tmp_path, figures=False)
    ev = evaluate_output(tmp_path, domain="square-3")
    assert ev.count_correct and ev.iou == (1.0, 1.0, 1.0)
    assert ev.agvd_cells_in_obstacles == 0 and ev.agvd_topology_ok
    assert ev.agvd_error_max_m <= 0.04 + 1e-12
    assert ev.planning_success == 1.0 and ev.planning_safe == 1.0
    assert ev.narrowest_passage_crossed is True


def test_grid_mismatch_is_a_domain_error(tmp_path):
    out, _ = _write_out(tmp_path / "out")
    with pytest.raises(DomainError, match=r"summary\.json: grid .* does not match domain 'arena'"):
        evaluate_output(out, domain="arena")


def test_missing_or_malformed_files_name_the_file(tmp_path):
    with pytest.raises(ParameterError, match=r"summary\.json: no such file"):
        evaluate_output(tmp_path, domain="square-3")
    out, _ = _write_out(tmp_path / "out")
    (out / "maps.npz").unlink()
    with pytest.raises(ParameterError, match=r"maps\.npz: no such file"):
        evaluate_output(out)
    (out / "summary.json").write_text("{not json")
    with pytest.raises(ParameterError, match=r"summary\.json: cannot read summary"):
        evaluate_output(out)


def _rewrite_maps(out, **changes):
    with np.load(out / "maps.npz") as z:
        maps = {k: z[k] for k in z.files}
    maps.update(changes)
    np.savez_compressed(out / "maps.npz", **{k: v for k, v in maps.items() if v is not None})


def test_load_maps_and_summary_read_a_folder(tmp_path):
    out, truth = _write_out(tmp_path / "out")
    summary = load_summary(out)
    assert summary["grid"] == truth.grid.to_dict()
    maps = load_maps(out)
    assert set(maps) == set(MAP_ARRAYS) - set(OPTIONAL_MAP_ARRAYS)  # a folder written without them
    assert all(a.shape == truth.grid.shape for a in maps.values())
    assert np.array_equal(maps["agvd"], truth.gvd) and maps["agvd"].dtype == bool
    again = load_maps(out, summary=summary, required=())
    assert all(np.array_equal(again[k], maps[k]) for k in maps)


@pytest.mark.parametrize(("content", "message"), [
    ("{not json", r"summary\.json: cannot read summary"),
    ("[1, 2]", r"summary\.json: missing field 'grid'"),
    ('{"version": "x"}', r"summary\.json: missing field 'grid'"),
    ('{"grid": {"resolution": 0.1}}', r"summary\.json: field 'grid': expected \{resolution, origin, shape\}"),
    ('{"grid": {"resolution": 0.1, "origin": [0, 0], "shape": [0, 3]}}', r"summary\.json: field 'grid'"),
])
def test_malformed_summary_names_the_file(tmp_path, content, message):
    out, _ = _write_out(tmp_path / "out")
    (out / "summary.json").write_text(content)
    for load in (load_summary, load_maps, evaluate_output):
        with pytest.raises(ParameterError, match=message):
            load(out)


def test_malformed_maps_name_the_file_and_what_was_expected(tmp_path):
    out, truth = _write_out(tmp_path / "out")
    ny, nx = truth.grid.shape
    _rewrite_maps(out, p_free=None)
    with pytest.raises(ParameterError, match=r"maps\.npz: missing array\(s\) 'p_free'; expected p_free, obstacles, "
                                             r"agvd"):
        load_maps(out)
    # the metrics need only obstacles and agvd (planner="auto" loads swarmtopo.topomap, which wants p_free)
    assert evaluate_output(out, planner=None).count_correct
    _rewrite_maps(out, agvd=None)
    with pytest.raises(ParameterError, match=r"maps\.npz: missing array\(s\) 'agvd'"):
        evaluate_output(out)
    out, _ = _write_out(tmp_path / "out2")
    _rewrite_maps(out, sites=np.zeros((ny + 1, nx), np.int32))
    shape_msg = rf"maps\.npz: array 'sites' has shape \({ny + 1}, {nx}\), expected \({ny}, {nx}\) \(the grid of"
    with pytest.raises(ParameterError, match=shape_msg):
        load_maps(out)
    with pytest.raises(ParameterError, match=shape_msg):
        evaluate_output(out)


@pytest.mark.parametrize("content", [b"", b"not an npz archive " * 8, b"PK\x03\x04 truncated", b"npy"])
def test_unreadable_maps_are_a_parameter_error(tmp_path, content):
    out, _ = _write_out(tmp_path / "out")
    if content == b"npy":
        np.save(out / "plain.npy", np.zeros(3))
        (out / "plain.npy").replace(out / "maps.npz")
    else:
        (out / "maps.npz").write_bytes(content)
    with pytest.raises(ParameterError, match=r"maps\.npz: cannot read maps"):
        load_maps(out)


def test_log_npz_gives_the_nees(tmp_path):
    out, _ = _write_out(tmp_path / "out")
    k = 4
    cov = np.tile(np.eye(2) * 0.04, (k, 1, 1))
    mean = np.full((k, 2), 1.0)
    true = mean + np.array([0.2, 0.0])  # one sigma: NEES 1
    write_log(RobotLog(np.zeros(k, np.int64), np.arange(k, dtype=float), mean, cov, true), out / "log.npz")
    assert evaluate_output(out, n_pairs=5).nees == pytest.approx(1.0)
    assert evaluate_output(out, log=False, planner=None).nees is None


def test_evaluate_and_write(tmp_path):
    out, _ = _write_out(tmp_path / "out", perfect=False)
    ev = evaluate_and_write(out, "square-3")
    d = load_evaluation(out)
    assert d == json.loads(json.dumps(ev.to_dict()))
    assert d["n_obstacles"] == 0 and d["count_correct"] is False and d["iou"] == [0.0, 0.0, 0.0]
    assert "mean IoU" in format_evaluation(d)


def test_cli_evaluate_writes_json_and_prints_a_table(tmp_path, capsys):
    out, _ = _write_out(tmp_path / "out")
    assert main(["evaluate", str(out), "--domain", "square-3", "--pairs", "10"]) == 0
    text = capsys.readouterr().out
    assert "obstacles (map / true)" in text and "evaluation.json" in text
    d = json.loads((out / "evaluation.json").read_text())
    for key in ("true_obstacles", "n_obstacles", "count_correct", "iou", "mean_iou", "agvd_error_mean_m",
                "agvd_error_p95_m", "agvd_error_max_m", "agvd_cells_in_obstacles", "agvd_min_clearance_m",
                "agvd_betti", "agvd_topology_ok", "planning_success", "planning_safe", "nees"):
        assert key in d
    assert d["planning_pairs"] == 10


def test_cli_evaluate_bad_input_exits_2_with_one_line(tmp_path, capsys):
    out, _ = _write_out(tmp_path / "out")
    assert main(["evaluate", str(out), "--domain", "arena"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swarmtopo evaluate: error:") and "\n" not in err
    assert main(["evaluate", str(tmp_path / "nowhere")]) == 2


def test_resolve_log_finds_the_folder_log_or_takes_the_one_given(tmp_path):
    out, _ = _write_out(tmp_path / "out")
    assert resolve_log(out, None) is None and resolve_log(out, True) is None  # no log.npz yet
    k = 3
    mean = np.full((k, 2), 0.5)
    cov = np.tile(np.eye(2) * 1e-4, (k, 1, 1))
    log = RobotLog(np.zeros(k, np.int64), np.arange(k, dtype=float), mean, cov, None)
    assert resolve_log(out, log) is log
    write_log(log, out / "log.npz")
    for found in (resolve_log(out, None), resolve_log(out, True), resolve_log(tmp_path, out / "log.npz")):
        assert found is not None and np.array_equal(found.mean, mean) and np.array_equal(found.cov, cov)
    assert resolve_log(out, False) is None
    with pytest.raises(SwarmtopoError):
        resolve_log(tmp_path, tmp_path / "nowhere.npz")


def test_folder_built_with_a_relative_map_server_domain_evaluates_from_anywhere(tmp_path, monkeypatch):
    from PIL import Image

    here = tmp_path / "project"
    here.mkdir()
    pixels = np.full((20, 20), 254, np.uint8)
    pixels[8:12, 8:12] = 0  # one square obstacle in a 1 m x 1 m map
    Image.fromarray(pixels).save(here / "room.pgm")
    (here / "room.yaml").write_text("image: room.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                    "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    monkeypatch.chdir(here)  # the domain is given by a path relative to this folder
    assert main(["build", "--occupancy", "room.yaml", "-o", "out", "--no-figures", "-q"]) == 0
    summary = load_summary(here / "out")
    assert summary["domain_path"] == str((here / "room.yaml").resolve())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # "room.yaml" no longer resolves from here: only domain_path does
    ev = evaluate_output(here / "out", n_pairs=5)
    assert ev.true_obstacles == 1 and ev.count_correct


def test_maps_npz_is_a_numpy_archive_at_the_fast_zlib_level(tmp_path):
    import zipfile

    from swarmtopo.outputs import write_maps

    rng = np.random.default_rng(0)
    arrays = {"p_free": rng.random((64, 48)), "obstacles": rng.integers(-1, 5, (64, 48)).astype(np.int32),
              "agvd": rng.random((64, 48)) < 0.1}
    path = write_maps(tmp_path, arrays)
    with np.load(path) as z:  # numpy reads it back bit for bit
        assert sorted(z.files) == sorted(arrays)
        for k, v in arrays.items():
            assert z[k].dtype == v.dtype and np.array_equal(z[k], v)
    with zipfile.ZipFile(path) as zf:  # one deflated NAME.npy member per array, as numpy writes
        assert sorted(i.filename for i in zf.infolist()) == sorted(f"{k}.npy" for k in arrays)
        assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in zf.infolist())
