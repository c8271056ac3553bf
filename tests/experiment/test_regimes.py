"""The regime sweep: Wilson intervals, the per-seed draw, the shipped file and the report table."""

from __future__ import annotations

import collections
import csv
import math

import pytest

from swarmtopo.errors import ParameterError
from swarmtopo.experiment import (
    PAPER_LIKE_COVERAGE,
    RUN_COLUMNS,
    RunSpec,
    load_experiment,
    parse_experiment,
    parse_seeds,
    random_domain,
    regime_groups,
    regime_table,
    run_domain,
    run_experiment,
    wilson_interval,
)

# --------------------------------------------------------------------------- Wilson interval


def test_wilson_interval_matches_the_formula_worked_by_hand():
    # k = 3, n = 10, z = 1.96: p = 0.3, z^2 = 3.8416, z^2/n = 0.38416, z^2/(2n) = 0.19208,
    # p(1-p)/n = 0.021, z^2/(4n^2) = 0.009604, sqrt(0.030604) = 0.1749400, times z = 0.3428824;
    # lower = (0.3 + 0.19208 - 0.3428824) / 1.38416 = 0.1077893,
    # upper = (0.3 + 0.19208 + 0.3428824) / 1.38416 = 0.6032265
    lo, hi = wilson_interval(3, 10)
    assert lo == pytest.approx(0.1077893, abs=1e-6) and hi == pytest.approx(0.6032265, abs=1e-6)
    # k = n = 50: lower = 1 / (1 + z^2/n) = 50 / 53.8416
    lo, hi = wilson_interval(50, 50)
    assert lo == pytest.approx(50 / 53.8416, rel=1e-12) and hi == 1.0


def test_wilson_interval_properties():
    for n in (1, 7, 200):
        for k in range(n + 1):
            lo, hi = wilson_interval(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
            lo2, hi2 = wilson_interval(n - k, n)
            assert lo == pytest.approx(1 - hi2, abs=1e-12) and hi == pytest.approx(1 - lo2, abs=1e-12)
    assert wilson_interval(5, 20, z=2.576)[0] < wilson_interval(5, 20)[0]  # 99 % is wider
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


@pytest.mark.parametrize(("args", "pattern"), [((3, 2), "k: expected at most n"), ((-1, 2), "k: expected"),
                                               ((1.0, 2), "k: expected an integer"), ((1, 2, 0.0), "z: expected")])
def test_wilson_interval_rejects_bad_counts(args, pattern):
    with pytest.raises(ParameterError, match=pattern):
        wilson_interval(*args)


# --------------------------------------------------------------------------- the per-seed draw

SWEEP = {"random_domains": {"n_obstacles": [1, 3]}, "robots": [4, 10, 300], "durations": [80, 1600],
         "speed": [0.1, 0.2], "regime": "per-seed", "max_robot_seconds": 48000, "seeds": "0:300"}


def test_each_seed_draws_one_allowed_regime_deterministically():
    exp = parse_experiment(SWEEP)
    runs = exp.runs()
    assert exp.n_runs == len(runs) == 300 and [r.seed for r in runs] == list(range(300))
    allowed = {(n, t, v) for n in (4, 10, 300) for t in (80.0, 1600.0) for v in (0.1, 0.2) if n * t <= 48000}
    drawn = collections.Counter((r.n_robots, r.duration, r.speed) for r in runs)
    assert set(drawn) == allowed  # (300, 1600) is left out, every other combination occurs
    assert max(drawn.values()) < 3 * min(drawn.values())  # roughly uniform
    again = parse_experiment(SWEEP).with_seeds(range(100, 110)).runs()
    assert [(r.n_robots, r.duration, r.speed) for r in again] == [(r.n_robots, r.duration, r.speed)
                                                                   for r in runs[100:110]]
    assert runs[5].run == f"random-r{runs[5].n_robots}-T{runs[5].duration:g}-v{runs[5].speed:g}-s5"


def test_a_run_gets_the_random_domain_of_its_seed():
    exp = parse_experiment(SWEEP)
    a, b = exp.runs()[7], exp.runs()[8]
    da, db = run_domain(a), run_domain(b)
    assert da.to_dict()["obstacles"] == run_domain(a).to_dict()["obstacles"]
    assert da.to_dict()["obstacles"] != db.to_dict()["obstacles"]
    assert 1 <= len(da.obstacles) <= 3 and da.name == "random-7"
    # the domain stream is not the simulation's: the seed's plain generator gives another domain
    assert random_domain(7, n_obstacles=(1, 3)).to_dict()["obstacles"] != da.to_dict()["obstacles"]


def test_grid_regime_with_random_domains_crosses_every_combination_with_every_seed():
    exp = parse_experiment({**SWEEP, "regime": "grid", "seeds": 2})
    assert exp.n_runs == 10 * 2 == len(exp.runs())  # 12 combinations less (300 robots, 1600 s) x 2 speeds


def test_the_shipped_regimes_experiment():
    exp = load_experiment("regimes")
    assert exp.regime == "per-seed" and exp.domains == ("random",) and exp.seeds == tuple(range(13000, 13200))
    assert exp.robots == (4, 10, 25, 50, 100, 300) and exp.durations == (80.0, 160.0, 400.0, 800.0, 1600.0)
    assert exp.speeds == (0.1, 0.2) and dict(exp.random_domains)["min_passage"] == 0.15
    assert all(n * t <= exp.max_robot_seconds for n, t, _ in exp.combinations)
    dev = exp.with_seeds(parse_seeds("0:100"))
    assert dev.n_runs == 100 and dev.runs()[0].run.endswith("-s0")


def test_seed_ranges():
    assert parse_seeds("1000:1200") == tuple(range(1000, 1200))
    assert parse_experiment({**SWEEP, "seeds": "5:8"}).seeds == (5, 6, 7)
    for bad in ("a:b", "5:5", "3,3", "-2:1"):
        with pytest.raises(ParameterError, match="seeds"):
            parse_seeds(bad)


@pytest.mark.parametrize(("change", "pattern"), [
    ({"domains": ["square-1"]}, "'domains' and 'random_domains': expected one of them"),
    ({"random_domains": {"colour": 1}}, r"field 'random_domains': unknown key\(s\) 'colour'"),
    ({"random_domains": {"width": [3, 2]}}, "field 'random_domains': width: expected low <= high"),
    ({"random_domains": {"kinds": ["star"]}}, "field 'random_domains': kinds: expected one of"),
    ({"regime": "random"}, "field 'regime': expected one of 'grid', 'per-seed'"),
    ({"max_robot_seconds": 10}, "field 'max_robot_seconds': every combination"),
    ({"max_robot_seconds": -1}, "field 'max_robot_seconds': expected a positive"),
    ({"seeds": "x"}, "field 'seeds': expected 'A:B'"),
])
def test_bad_sweep_fields_name_the_field(change, pattern):
    with pytest.raises(ParameterError, match=pattern):
        parse_experiment({**SWEEP, **change}, source="sweep.yaml")


# --------------------------------------------------------------------------- the report's groups


def _row(robots, correct, verdict, *, paper=False, iou=0.9, cells=0, points=0, error="", planned=1.0,
         duration=160.0, speed=0.2):
    row = dict.fromkeys(RUN_COLUMNS)
    row.update(robots=robots, count_correct=correct, verdict=verdict, paper_like=paper, mean_iou=iou,
               agvd_cells_in_obstacles=cells, planning_points_in_obstacles=points, error=error,
               planning_success=planned, duration_s=duration, speed_m_s=speed)
    return row


def test_regime_groups_count_rate_and_interval_per_group():
    rows = ([_row(50, True, "confident", paper=True, iou=0.8)] * 6 + [_row(50, False, "confident", paper=True)]
            + [_row(4, False, "uncertain", iou=0.1, cells=5, points=2, planned=0.2)] * 3
            + [_row(4, True, "uncertain", iou=0.6, planned=0.5),
               _row(4, False, "", error="TopologyError: x", iou=math.nan, planned=math.nan)])
    g = {x["group"]: x for x in regime_groups(rows)}
    assert list(g) == ["all runs", "paper-like coverage", "below paper-like coverage",
                       "paper-like, paths <= 32 m per robot", "paper-like, longer paths", "4 robots", "50 robots"]
    a = g["all runs"]
    assert (a["runs"], a["errors"], a["correct"], a["confident_wrong"], a["uncertain"], a["confident"]) == (
        12, 1, 7, 1, 4, 7)
    assert (a["correct_low"], a["correct_high"]) == wilson_interval(7, 12) and a["correct_rate"] == 7 / 12
    assert a["mean_iou_correct"] == pytest.approx((6 * 0.8 + 0.6) / 7) and a["iou_runs"] == 7
    assert a["roadmap_cells_in_obstacles"] == 15 and a["runs_with_roadmap_cells_in_obstacles"] == 3
    assert a["path_points_in_obstacles"] == 6 and a["runs_with_path_points_in_obstacles"] == 3
    p = g["paper-like coverage"]
    assert (p["runs"], p["correct"], p["confident_wrong"]) == (7, 6, 1)
    assert g["4 robots"]["runs"] == 5 and g["4 robots"]["confident"] == 0
    # every paper-like row here drives the paper's 160 s x 0.2 m/s = 32 m: all in the short-path group
    assert g["paper-like, paths <= 32 m per robot"]["runs"] == 7 and g["paper-like, longer paths"]["runs"] == 0
    # the failed run has no planning figure: the mean is over the other four
    assert g["4 robots"]["planning_success"] == pytest.approx((3 * 0.2 + 0.5) / 4) and g["4 robots"]["planning_runs"] == 4
    assert a["planning_success"] == pytest.approx((7 * 1.0 + 3 * 0.2 + 0.5) / 11)
    table = regime_table(list(g.values()))
    assert "| 12 (1 error) | all runs | 0.583 [" in table and "(7/12)" in table
    assert "| 7 | paper-like coverage |" in table and "15 (3)" in table
    assert table.splitlines()[0].endswith("| pairs planned |") and "| 0.28 |" in table  # 4 robots: 1.1 / 4


def test_paper_like_coverage_is_the_papers_robot_metres_per_square_metre():
    assert PAPER_LIKE_COVERAGE == 400.0


def test_paper_like_runs_split_by_each_robots_path():
    """The split is by duration x speed against 32 m (the paper's 160 s at 0.2 m/s), boundary
    included; the runs below paper-like coverage are in neither part."""
    rows = [_row(300, True, "confident", paper=True, duration=160.0, speed=0.2),   # 32 m: the paper's
            _row(300, True, "confident", paper=True, duration=80.0, speed=0.1),    # 8 m
            _row(10, False, "uncertain", paper=True, duration=1600.0, speed=0.1),  # 160 m
            _row(25, True, "uncertain", paper=True, duration=400.0, speed=0.2),    # 80 m
            _row(4, False, "uncertain", paper=False, duration=80.0, speed=0.1)]
    g = {x["group"]: x for x in regime_groups(rows)}
    short, longer = g["paper-like, paths <= 32 m per robot"], g["paper-like, longer paths"]
    assert (short["runs"], short["correct"], short["confident"]) == (2, 2, 2)
    assert (longer["runs"], longer["correct"], longer["uncertain"]) == (2, 1, 2)
    assert short["runs"] + longer["runs"] == g["paper-like coverage"]["runs"]


def _fake_run(spec: RunSpec) -> dict:
    """Right with 50 robots or more; confident when right or with 4 robots."""
    ok = spec.n_robots >= 50
    row = dict.fromkeys(RUN_COLUMNS)
    row.update(run=spec.run, domain=spec.domain_label, robots=spec.n_robots, duration_s=spec.duration,
               speed_m_s=spec.speed, seed=spec.seed, count_correct=ok, map_correct=ok, mean_iou=0.9,
               verdict="confident" if ok or spec.n_robots == 4 else "uncertain", paper_like=ok,
               agvd_cells_in_obstacles=0, planning_points_in_obstacles=0, time_total_s=0.01, error="")
    return row


def test_a_per_seed_experiment_writes_the_regime_report(tmp_path):
    exp = parse_experiment({**SWEEP, "seeds": "0:40"})
    res = run_experiment(exp, tmp_path / "out", jobs=1, runner=_fake_run)
    assert len(res.rows) == 40 and res.groups[0]["group"] == "all runs" and res.groups[0]["runs"] == 40
    md = (tmp_path / "out" / "results.md").read_text(encoding="utf-8")
    assert "confident & wrong" in md and "Wilson 95 %" in md and "seeds 0-39" in md
    with open(tmp_path / "out" / "summary.csv", newline="") as fh:
        summary = list(csv.DictReader(fh))
    assert [r["group"] for r in summary][:3] == ["all runs", "paper-like coverage", "below paper-like coverage"]
    four = next(g for g in res.groups if g["group"] == "4 robots")
    assert four["confident_wrong"] == four["runs"] > 0
    assert not (tmp_path / "out" / "success_vs_robots.png").exists()


def test_a_tiny_real_regime_sweep(tmp_path, capsys):
    """Two seeds on small random domains at a coarse resolution, through the command line."""
    pytest.importorskip("swarmtopo.swarm")
    from swarmtopo.cli import main

    exp_file = tmp_path / "tiny.yaml"
    exp_file.write_text("""\
random_domains: {width: [1.5, 1.6], n_obstacles: [1, 2]}
robots: [8]
durations: [30]
speed: [0.2]
regime: per-seed
seeds: "3:5"
build: {resolution: 0.05}
evaluation: {pairs: 5}
""")
    assert main(["experiment", str(exp_file), "-o", str(tmp_path / "out"), "--jobs", "1"]) == 0
    assert "| 2 | all runs |" in capsys.readouterr().out
    with open(tmp_path / "out" / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["run"] for r in rows] == ["random-r8-T30-v0.2-s3", "random-r8-T30-v0.2-s4"]
    for r in rows:
        assert r["error"] == "", r["error"]
        assert int(r["true_obstacles"]) >= 0 and int(r["records"]) > 0
        area = float(r["free_area_m2"])
        assert 1.5**2 - 2 * 0.36 < area < 1.6**2
        assert float(r["robot_m_per_m2"]) == pytest.approx(8 * 30 * 0.2 / area)
        assert r["paper_like"] == "false" and r["verdict"] in ("confident", "uncertain")
        assert int(r["planning_points_in_obstacles"]) >= 0 and 0 <= float(r["n_obstacles_confidence"]) <= 1
    md = (tmp_path / "out" / "results.md").read_text(encoding="utf-8")
    assert "| 2 | all runs |" in md and "| 2 | 8 robots |" in md
