"""Build warnings: each is triggered by the input it describes and stays quiet on a clean preset log."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from swarmtopo.cli import main
from swarmtopo.domain import load_domain
from swarmtopo.logs import RobotLog, read_log, write_log
from swarmtopo.pipeline import BuildParams, build_map
from swarmtopo.pipeline._warnings import domain_mismatch, estimates_outside, skipped_topics, thin_coverage
from swarmtopo.swarm import SimulationParams, simulate

_spec = importlib.util.spec_from_file_location("_ros_bags", Path(__file__).parents[1] / "export" / "_ros_bags.py")
ros = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ros)  # the bag writer of tests/export

PARAMS = BuildParams(resolution=0.04)


@pytest.fixture(scope="module")
def domain():
    return load_domain("square-3")


@pytest.fixture(scope="module")
def clean_log(domain):
    """The paper's setting: 50 robots for 160 s."""
    return simulate(domain, SimulationParams(n_robots=50, duration=160.0), rng=2)


@pytest.fixture(scope="module")
def clean(clean_log, domain):
    return build_map(clean_log, domain, PARAMS)


def test_a_clean_preset_log_builds_without_warnings(clean):
    assert clean.warnings == ()
    assert clean.summary()["warnings"] == []


def test_another_domain_in_the_log_metadata(clean_log, clean):
    other = load_domain("square-4")
    line = domain_mismatch(clean_log, other)
    assert line is not None and "'square-3'" in line and "'square-4'" in line
    assert domain_mismatch(clean_log, load_domain("square-3")) is None
    assert line in build_map(clean_log, other, PARAMS).warnings
    assert domain_mismatch(clean_log, load_domain("arena")) is not None
    # the same shapes under another name (a copy of the preset file) are the same domain
    from swarmtopo.domain import Domain

    renamed = Domain("my-lab", clean.domain.width, clean.domain.height, clean.domain.origin,
                     clean.domain.obstacles, None, "lab.yaml")
    assert domain_mismatch(clean_log, renamed) is None
    smaller = Domain("square-3", 1.9, 2.0, (0.0, 0.0), (), None, "x.yaml")
    assert domain_mismatch(clean_log, smaller) is not None


def _shifted(log: RobotLog, robots: int, dx: float) -> RobotLog:
    mean = log.mean.copy()
    mean[log.robot < robots, 0] += dx
    return RobotLog(log.robot, log.t, mean, log.cov, log.true_pos, log.metadata)


def test_estimates_outside_the_domain_or_in_obstacles(clean_log, domain, clean):
    assert estimates_outside(clean_log, domain, clean.grid) is None
    moved = _shifted(clean_log, 5, 1.0)  # 10 % of the robots logged 1 m off (a frame not placed)
    # independent count: estimates 1 m right of a free point in a 2 m square land outside or in an obstacle
    # for a sizeable share; the warning needs more than 1 % of all records
    line = estimates_outside(moved, domain, clean.grid)
    assert line is not None and "position estimates" in line
    n_bad = int(line.split(" of ")[0])
    off = ~domain.is_free(moved.mean[:, 0], moved.mean[:, 1])
    assert 0.01 * len(moved) < n_bad <= off.sum()
    # a few stray estimates (below 1 %) stay quiet
    assert estimates_outside(_shifted(clean_log, 0, 0.0), domain, clean.grid) is None


def test_thin_coverage(domain, clean):
    assert thin_coverage(clean, domain) is None
    short = simulate(domain, SimulationParams(n_robots=50, duration=25.0), rng=2)
    result = build_map(short, domain, PARAMS)
    line = thin_coverage(result, domain)
    assert line is not None and "covers only" in line and line in result.warnings
    explored = (result.coverage[domain.is_free(*result.grid.centers())] >= 0.99).mean()
    assert f"{100 * explored:.0f} %" in line


def test_skipped_bag_topics(tmp_path, clean_log):
    small = RobotLog(clean_log.robot[:40], clean_log.t[:40], clean_log.mean[:40], clean_log.cov[:40])
    bag = ros.odometry_bag(tmp_path / "clean", small, {})
    assert skipped_topics(read_log(bag)) is None
    t0 = ros.T0
    topics = {"/robot0/odom": ros.ODOM, "/robot1/odom": ros.ODOM, "/robot2/pose": ros.POSE}
    msgs = [("/robot0/odom", ros.odom_msg(t0 + k, "map", 1.0, 1.0, 1e-4, 0.0, 1e-4)) for k in range(3)]
    msgs += [("/robot2/pose", ros.odom_msg(t0, "map", 1.0, 1.0, 0, 0, 0, ros.POSE))]
    log = read_log(ros.write_bag(tmp_path / "skips", topics, msgs))
    line = skipped_topics(log)
    assert line is not None and "/robot1/odom: no messages" in line and "/robot2/pose" in line
    assert "covariance" in line


def test_strict_turns_warnings_into_exit_2_and_warnings_reach_stderr_and_summary(tmp_path, clean_log, capsys):
    path = write_log(clean_log, tmp_path / "log.npz")
    base = ["build", str(path), "--domain", "square-4", "--resolution", "0.04", "--no-figures", "--bootstrap", "10"]
    assert main([*base, "-o", str(tmp_path / "strict"), "--strict"]) == 2
    err = capsys.readouterr().err
    assert "--strict" in err and "square-4" in err
    assert not (tmp_path / "strict" / "summary.json").exists()
    assert main([*base, "-o", str(tmp_path / "loose")]) == 0
    assert "warning: log metadata names the domain 'square-3'" in capsys.readouterr().err
    summary = json.loads((tmp_path / "loose" / "summary.json").read_text())
    assert any("square-3" in w for w in summary["warnings"])
    clean_out = tmp_path / "clean"
    assert main([*base[:3], "square-3", *base[4:], "-o", str(clean_out), "--strict"]) == 0
    assert json.loads((clean_out / "summary.json").read_text())["warnings"] == []


def test_summary_records_the_domain_path_absolute(tmp_path, clean_log, monkeypatch):
    import shutil

    from swarmtopo.domain import preset_path

    shutil.copy(preset_path("square-3"), tmp_path / "lab.yaml")
    path = write_log(clean_log, tmp_path / "log.npz")
    monkeypatch.chdir(tmp_path)
    assert main(["build", "log.npz", "--domain", "lab.yaml", "-o", "out", "--no-figures", "--resolution", "0.04",
                 "--bootstrap", "10"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["domain"]["source"] == "lab.yaml"  # as given
    assert summary["domain_path"] == str((tmp_path / "lab.yaml").resolve())
    assert Path(path).exists()
    assert np.isfinite(summary["n_obstacles"])
