"""The whole-folder atomic build: a rebuild killed at any moment leaves the old folder or the new one.

A helper process builds two different maps once (``square-1``, one obstacle, and ``square-3``,
three), then for each trial forks a child that writes one of them over the output folder; the
test kills the child with SIGKILL after a random delay within the write's duration, 50 times,
and checks the invariant each time: the folder is exactly the old build or exactly the new one
(file set, summary, maps and roadmap agree), with no hidden temporary file in it.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from swarmtopo._io import atomic_folder, recover_folder
from swarmtopo.errors import ParameterError
from swarmtopo.outputs import load_maps, load_summary

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork and SIGKILL")

SERVER = textwrap.dedent("""
    import os, sys
    from swarmtopo.domain import load_domain, rasterize
    from swarmtopo.pipeline import BuildParams, build_from_occupancy, write_outputs
    out = sys.argv[1]
    builds = {}
    for name in ("square-1", "square-3"):
        d = load_domain(name)
        builds[name] = build_from_occupancy(rasterize(d, 0.1), BuildParams(resolution=0.1), domain=d)
    print("ready", flush=True)
    for line in sys.stdin:
        name, figures = line.split()
        pid = os.fork()
        if pid == 0:
            write_outputs(builds[name], out, figures=figures == "1")
            os._exit(0)
        print(pid, flush=True)
        _, status = os.waitpid(pid, 0)
        print("done", status, flush=True)
""")


def _state(out: Path) -> tuple[str, frozenset[str]]:
    """Which build the folder holds (by its obstacle count), checked across its files, and its file set."""
    assert out.is_dir()
    files = frozenset(str(p.relative_to(out)) for p in out.rglob("*"))
    assert not [f for f in files if Path(f).name.startswith(".")], files  # no hidden temporary file
    summary = load_summary(out)
    maps = load_maps(out, summary=summary)  # shapes, labels and topomap.json agree with the summary
    n = summary["n_obstacles"]
    assert int(maps["obstacles"].max()) == n
    graph = json.loads((out / "topomap.json").read_text())["graph"]
    assert graph["n_obstacles"] == n
    return {1: "square-1", 3: "square-3"}[n], files


def test_sigkill_at_random_moments_leaves_old_or_new(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", SERVER, str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"

        def write(name: str, figures: bool, delay: float | None) -> float:
            t0 = time.perf_counter()
            proc.stdin.write(f"{name} {int(figures)}\n")
            proc.stdin.flush()
            pid = int(proc.stdout.readline())
            if delay is not None:
                time.sleep(delay)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            assert proc.stdout.readline().startswith("done")
            return time.perf_counter() - t0

        files, duration = {}, {}
        for build in [("square-1", True), ("square-1", False), ("square-3", False), ("square-3", True)]:
            duration[build] = write(*build, None)
            files[build] = _state(out)
        rng = random.Random(12)
        seen = {"old": 0, "new": 0}
        current = ("square-3", True)
        for trial in range(50):
            target = ("square-1" if current[0] == "square-3" else "square-3", trial % 3 != 0)
            write(*target, rng.uniform(0.0, 1.1 * duration[target]))
            now = _state(out)
            assert now in (files[current], files[target]), (now, current, target)
            seen["new" if now == files[target] else "old"] += 1
            current = target if now == files[target] else current
        assert seen["old"] and seen["new"], seen  # the kills fell both before and after the swap
    finally:
        proc.stdin.close()
        proc.wait(timeout=30)


def test_a_rebuild_keeps_nothing_stale(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out, allowed=("a", "b"), complete="a") as stage:
        (stage / "a").write_text("1")
        (stage / "b").write_text("old")
    with atomic_folder(out, allowed=("a", "b"), complete="a") as stage:
        (stage / "a").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["a"] and (out / "a").read_text() == "2"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no sibling left


def test_a_failed_build_leaves_the_old_folder(tmp_path):
    out = tmp_path / "out"
    with atomic_folder(out, allowed=("a",), complete="a") as stage:
        (stage / "a").write_text("old")
    with pytest.raises(RuntimeError), atomic_folder(out, allowed=("a",), complete="a") as stage:
        (stage / "a").write_text("new")
        raise RuntimeError("killed")
    assert (out / "a").read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_folder_with_other_files_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ParameterError, match="'notes.txt'"), atomic_folder(out, allowed=("a",), complete="a"):
        pass
    assert (out / "notes.txt").read_text() == "mine"


def test_recovery_after_a_kill_between_the_two_renames(tmp_path):
    out = tmp_path / "out"
    staged = tmp_path / ".out.swarmtopo-new-x"
    aside = tmp_path / ".out.swarmtopo-old-y"
    staged.mkdir()
    (staged / "done").write_text("new")
    aside.mkdir()
    (aside / "done").write_text("old")
    recover_folder(out, complete="done")
    assert (out / "done").read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    incomplete = tmp_path / ".out.swarmtopo-new-z"
    incomplete.mkdir()
    out.rename(aside)
    recover_folder(out, complete="done")  # the staged one is incomplete: the old folder comes back
    assert (out / "done").read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_run_keeps_its_own_log_and_build_drops_a_stale_one(tmp_path):
    from swarmtopo.cli import main

    out = tmp_path / "out"
    assert main(["run", "square-1", "-o", str(out), "--robots", "5", "--duration", "5", "--resolution", "0.1",
                 "--bootstrap", "5", "-q"]) == 0
    assert (out / "log.npz").is_file() and (out / "figures" / "trajectories.png").is_file()
    log = tmp_path / "other.csv"
    rows = ["robot,t,x,y,var_x,cov_xy,var_y"] + [f"0,{k},{0.2 + 0.05 * k},0.5,0.001,0,0.001" for k in range(20)]
    log.write_text("\n".join(rows) + "\n")
    assert main(["build", str(log), "--domain", "square-1", "-o", str(out), "--resolution", "0.1", "--bootstrap", "5",
                 "--no-figures", "-q"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["maps.npz", "summary.json", "topomap.geojson",
                                                     "topomap.graphml", "topomap.json"]
    assert np.asarray(load_maps(out)["p_free"]).shape == (20, 20)
