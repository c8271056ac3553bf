"""``swarmtopo experiment --resume`` and ``--domains``; the progress that counts runs.

Reference: a complete run of the same experiment without interruption (its ``results.csv``),
and the list of runs the runner was actually called with.
"""

from __future__ import annotations

import csv
import math

import pytest

from swarmtopo.cli import main
from swarmtopo.experiment import RUN_COLUMNS, RunSpec, load_experiment, run_experiment
from swarmtopo.experiment._resume import ROWS_FILE

EXP = "domains: [square-1]\nrobots: [10, 20]\ndurations: 100\nseeds: 3\n"


def _row(spec: RunSpec, error: str = "") -> dict:
    row = {c: math.nan for c in RUN_COLUMNS}
    row.update(run=spec.run, domain=spec.domain_label, robots=spec.n_robots, duration_s=spec.duration,
               speed_m_s=0.2, seed=spec.seed, true_obstacles=1, n_obstacles=1, count_correct=True,
               map_correct=True, agvd_topology_ok=True, mean_iou=0.5 + 0.01 * spec.seed, planning_success=1.0,
               planning_safe=1.0, narrowest_passage_crossed=True, time_total_s=0.01, planning_method="fake", error=error)
    return row


class _Runner:
    """Records the runs it is called with; raises KeyboardInterrupt at run `stop` (an interruption)."""

    def __init__(self, stop: int | None = None, fail: set[str] | None = None) -> None:
        self.calls: list[str] = []
        self.stop, self.fail = stop, fail or set()

    def __call__(self, spec: RunSpec) -> dict:
        if self.stop is not None and len(self.calls) == self.stop:
            raise KeyboardInterrupt
        self.calls.append(spec.run)
        return _row(spec, "TopologyError: boom" if spec.run in self.fail else "")


def _csv(path):
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k != "time_total_s"} for r in csv.DictReader(fh)]


@pytest.fixture()
def exp_file(tmp_path):
    path = tmp_path / "e.yaml"
    path.write_text(EXP)
    return path


def test_resume_runs_only_what_is_missing_and_gives_the_uninterrupted_tables(tmp_path, exp_file):
    full = run_experiment(exp_file, tmp_path / "ref", jobs=1, runner=_Runner())
    interrupted = _Runner(stop=4)
    with pytest.raises(KeyboardInterrupt):
        run_experiment(exp_file, tmp_path / "out", jobs=1, runner=interrupted)
    assert len(interrupted.calls) == 4
    assert len((tmp_path / "out" / ROWS_FILE).read_text().splitlines()) == 4
    calls = []
    rest = _Runner()
    res = run_experiment(exp_file, tmp_path / "out", jobs=1, runner=rest, resume=True,
                         progress=lambda d, t: calls.append((d, t)))
    names = [s.run for s in load_experiment(exp_file).runs()]
    assert rest.calls == names[4:]  # only the two runs that had not finished
    assert calls == [(4, 6), (5, 6), (6, 6)]  # the bar counts runs, the resumed ones included
    assert _csv(res.files["csv"]) == _csv(full.files["csv"])
    # resuming a finished experiment runs nothing
    again = _Runner()
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=again, resume=True)
    assert again.calls == []


def test_resume_reruns_failed_runs_and_runs_whose_settings_changed(tmp_path, exp_file):
    names = [s.run for s in load_experiment(exp_file).runs()]
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=_Runner(fail={names[1]}))
    rerun = _Runner()
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=rerun, resume=True)
    assert rerun.calls == [names[1]]
    exp_file.write_text(EXP + "build: {resolution: 0.05}\n")  # same run names, other settings
    changed = _Runner()
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=changed, resume=True)
    assert changed.calls == names


def test_without_resume_everything_runs_again(tmp_path, exp_file):
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=_Runner())
    again = _Runner()
    run_experiment(exp_file, tmp_path / "out", jobs=1, runner=again)
    assert len(again.calls) == 6


def test_cli_domains_replace_the_files_domains(tmp_path, exp_file, capsys):
    assert main(["experiment", str(exp_file), "--domains", "arena", "square-3", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "12 runs" in out and "arena-r10-T100-s0" in out and "square-3-r20-T100-s2" in out
    assert "square-1" not in out.replace(str(exp_file), "")
    domain = tmp_path / "d.yaml"
    domain.write_text("name: d\nwidth: 1.0\nheight: 1.0\nobstacles:\n  - rectangle: [0.3, 0.3, 0.6, 0.6]\n")
    assert main(["experiment", str(exp_file), "--domains", str(domain), "--dry-run"]) == 0
    assert "d-r10-T100-s0" in capsys.readouterr().out
    assert main(["experiment", str(exp_file), "--domains", "no-such-domain", "--dry-run"]) == 2
    assert "no-such-domain" in capsys.readouterr().err
