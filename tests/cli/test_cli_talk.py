"""A CLI that talks (issue 11 part 3) and stays light (issue 10).

- ``swarmtopo --help`` and ``import swarmtopo`` load no numba, scipy or matplotlib (checked in a
  fresh interpreter through ``sys.modules``);
- ``-q``/``-v`` and, without a terminal, one stderr line per build stage with its time;
- numba's compile time is kept out of ``timings_s`` (reference: the wall clock around the stage
  and a kernel compiled inside it) and announced once;
- every subcommand has a description, an epilog with an example, and user-word metavars;
- every stage the README names is reachable from ``import swarmtopo``.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarmtopo.cli import build_parser, main
from swarmtopo.cli._talk import COMPILE_NOTICE, configure_logging, jit_notice
from swarmtopo.pipeline._build import _Stages

HEAVY = ("numba", "scipy", "matplotlib")
README = Path(__file__).resolve().parents[2] / "README.md"


def _fresh(code: str) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_help_loads_none_of_the_heavy_libraries():
    out = _fresh("import sys\nfrom swarmtopo.cli import main\n"
                 "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
                 f"print('HEAVY', [m for m in {HEAVY!r} if m in sys.modules])")
    assert "COMMAND" in out and "build" in out
    assert out.strip().splitlines()[-1] == "HEAVY []"


def test_import_swarmtopo_is_light_and_loads_the_stages_on_use():
    out = _fresh(f"import sys, swarmtopo\nprint([m for m in {HEAVY!r} if m in sys.modules])\n"
                 "swarmtopo.gvd.wave_propagation\nprint('numba' in sys.modules)")
    assert out.split() == ["[]", "True"]


def _readme_stages() -> set[str]:
    """``swarmtopo.a.b`` names in the README and the packages of its layout block."""
    text = README.read_text()
    names = set(re.findall(r"`(swarmtopo(?:\.[A-Za-z_]\w*)+)", text))
    not_packages = ("tests", "benchmarks", "cli", "fuzz", "scripts", "docs")
    names |= {f"swarmtopo.{m}" for m in re.findall(r"^([a-z]\w*)/\s", text, flags=re.M) if m not in not_packages}
    return names


def test_every_stage_the_readme_names_is_reachable_from_import_swarmtopo():
    names = sorted(_readme_stages())
    assert {"swarmtopo.gvd", "swarmtopo.pipeline.build_map", "swarmtopo.swarm.simulate"} <= set(names)
    code = ("import swarmtopo\nmissing = []\n"
            f"for name in {names!r}:\n"
            "    obj = swarmtopo\n"
            "    for part in name.split('.')[1:]:\n"
            "        obj = getattr(obj, part, None)\n"
            "    if obj is None:\n        missing.append(name)\n"
            "print(missing)")
    assert _fresh(code).strip() == "[]"


def _subparsers():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return sub.choices


def test_every_subcommand_has_a_description_an_example_and_user_metavars():
    for name, p in _subparsers().items():
        assert p.description and len(p.description) > 30, name
        assert p.epilog and f"swarmtopo {name}" in p.epilog, f"{name}: no example in the epilog"
        text = p.format_help()
        # a metavar made from a dest (SIM_N_ROBOTS, OUT_DIR) is no user word
        assert not re.findall(r"\b[A-Z]+_[A-Z0-9_]+\b", text), f"{name}: {re.findall(r'[A-Z]+_[A-Z0-9_]+', text)}"
        # the examples keep their lines
        assert f"  swarmtopo {name}" in text


def test_verbosity_flags_before_or_after_the_command():
    p = build_parser()
    assert p.parse_args(["-q", "presets"]).quiet is True
    assert p.parse_args(["presets", "-vv"]).verbose == 2
    with pytest.raises(SystemExit):
        p.parse_args(["presets", "-v", "-q"])


def _build(tmp_path, capsys, *flags):
    log = tmp_path / "log.npz"
    assert main(["simulate", "square-1", "-o", str(log), "--robots", "4", "--duration", "8", "-q"]) == 0
    capsys.readouterr()
    out = tmp_path / "out"
    assert main(["build", str(log), "--domain", "square-1", "-o", str(out), "--resolution", "0.1",
                 "--no-figures", *flags]) == 0
    return json.loads((out / "summary.json").read_text()), capsys.readouterr()


def test_without_a_terminal_each_stage_is_one_line_with_its_time(tmp_path, capsys):
    summary, cap = _build(tmp_path, capsys, "--bootstrap", "20")
    lines = [ln for ln in cap.err.splitlines() if re.match(r"swarmtopo: build \d/\d: ", ln)]
    assert len(lines) == len(summary["timings_s"]) == 6
    for ln in lines:
        assert re.search(r": [a-z ]+ \d+\.\d\d s$", ln), ln
    assert "probability map" in lines[0]
    assert "wrote the map" in cap.err
    assert "wrote" in cap.out  # stdout keeps its two lines
    assert "compile_s" in summary and summary["compile_s"] >= 0


def test_quiet_says_nothing_but_the_result(tmp_path, capsys):
    _, cap = _build(tmp_path, capsys, "--bootstrap", "20", "-q")
    # warnings (this tiny log covers little of the domain) still show; nothing else does
    assert all("warning" in line for line in cap.err.splitlines()), cap.err
    assert cap.out.startswith("wrote ")


def test_verbose_logs_debug():
    log = configure_logging(1)
    assert log.isEnabledFor(10)
    log = configure_logging(-1)
    assert not log.isEnabledFor(20)
    configure_logging(0)


def _fresh_kernel():
    """A numba kernel compiled for the first time when called (a new function each call)."""
    from numba import njit

    src = f"def k_{time.perf_counter_ns()}(n):\n    s = 0.0\n    for i in range(n):\n        s += i ** 0.5\n    return s\n"
    ns: dict = {}
    exec(src, ns)  # a new code object: never in numba's cache
    return njit(next(v for k, v in ns.items() if k.startswith("k_")))


def test_compile_time_stays_out_of_the_stage_timings():
    kernel = _fresh_kernel()
    extra: dict = {}
    stages = _Stages(None, 1, extra)
    t0 = time.perf_counter()
    with stages.stage("kernel", "kernel"):
        kernel(1000)
        busy = time.perf_counter()
        while time.perf_counter() - busy < 0.05:  # 50 ms of real work
            pass
    wall = time.perf_counter() - t0
    assert stages.compile_s > 0.01  # compiling even a tiny kernel takes tens of ms; running it, microseconds
    assert extra["compile_s"] == pytest.approx(stages.compile_s, abs=1e-6)
    assert stages.timings["kernel"] + stages.compile_s == pytest.approx(wall, abs=0.005)
    assert stages.timings["kernel"] >= 0.05  # the work stays


def test_the_first_compile_is_announced_once(capsys):
    configure_logging(0)
    a, b = _fresh_kernel(), _fresh_kernel()
    with jit_notice() as clock:
        a(10)
        b(10)
    err = capsys.readouterr().err
    assert err.count(COMPILE_NOTICE) == 1
    assert clock.compiled == 2 and "compiled 2 numba kernel(s)" in err
    with jit_notice() as clock:  # nothing to compile: silence
        a(10)
    assert capsys.readouterr().err == "" and clock.compiled == 0


def test_the_map_is_written_before_the_figures(tmp_path, capsys, monkeypatch):
    import swarmtopo.plot

    def broken(result, fig_dir):
        raise OSError(28, "No space left on device", str(fig_dir))

    monkeypatch.setattr(swarmtopo.plot, "write_build_figures", broken)
    log = tmp_path / "log.npz"
    assert main(["simulate", "square-1", "-o", str(log), "--robots", "3", "--duration", "4", "-q"]) == 0
    out = tmp_path / "out"
    assert main(["build", str(log), "--domain", "square-1", "-o", str(out), "--resolution", "0.1",
                 "--bootstrap", "10", "-q"]) == 2
    assert "No space left" in capsys.readouterr().err
    for name in ("summary.json", "maps.npz", "topomap.json"):
        assert (out / name).exists(), name
