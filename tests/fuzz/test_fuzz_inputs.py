"""Bounded fuzzing of every parser (the CI slice of ``make fuzz``): malformed logs, domains, maps,
output folders and experiment files give a one-line swarmtopo error (the CLI's exit 2) or a valid
result; never another exception, never a hang.

Each parser gets a few seconds of hypothesis examples here; ``make fuzz`` runs the atheris
targets of ``fuzz/`` for longer.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmtopo.cli import main
from swarmtopo.domain import load_domain
from swarmtopo.errors import SwarmtopoError
from swarmtopo.experiment import load_experiment
from swarmtopo.logs import read_log
from swarmtopo.outputs import load_maps, load_summary

FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
HEADER = "robot,t,x,y,var_x,cov_xy,var_y"
_n = 0


def _file(tmp_path_factory, name: str, data: bytes) -> Path:
    global _n
    _n += 1
    folder = tmp_path_factory.mktemp(f"f{_n}")
    path = folder / name
    path.write_bytes(data)
    return path


def one_line_or_ok(fn, *args):
    """``fn(*args)`` succeeds or raises a SwarmtopoError of one short line, within 10 s."""
    t0 = time.perf_counter()
    try:
        fn(*args)
    except SwarmtopoError as err:
        text = str(err)
        assert "\n" not in text.strip() and len(text) < 2000, text[:500]
    assert time.perf_counter() - t0 < 10.0


# --------------------------------------------------------------------------- strategies

tokens = st.sampled_from(["0", "1", "-1", "1e308", "nan", "inf", "1e400", "9223372036854775808", "2.5", "", " ",
                          '"', "#", "x", "1_0", "0x10", "1e-5", "-0", "\x00", "é", "\r", "'", "1.5e", ","])


@st.composite
def csv_bytes(draw):
    rows = [draw(st.sampled_from([HEADER, HEADER + ",true_x,true_y", "robot,t,x", HEADER + ",robot", ""]))]
    for _ in range(draw(st.integers(0, 6))):
        n = draw(st.integers(0, 10))
        rows.append(",".join(draw(st.lists(tokens, min_size=n, max_size=n))))
    text = draw(st.sampled_from(["\n", "\r\n", "\r"])).join(rows)
    if draw(st.booleans()):
        text = "# swarmtopo " + draw(st.sampled_from(["{", "[]", '{"a": ' * 30, "{}", '"x"'])) + "\n" + text
    return text.encode("utf-8", "surrogatepass")


dtypes = st.sampled_from(["<f8", "<f4", "<i8", "|b1", "<c16", "|O", "<U3", "|S2", "<u8", "<M8[s]", "<f2"])


@st.composite
def npz_bytes(draw):
    import io
    import zipfile

    from corpus._hostile_inputs import npy_bytes

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name in draw(st.lists(st.sampled_from([*HEADER.split(","), "metadata", "true_x"]), max_size=9)):
            shape = tuple(draw(st.lists(st.integers(0, 10**13), max_size=3)))
            header = {"descr": draw(dtypes), "fortran_order": draw(st.booleans()), "shape": shape}
            zf.writestr(name + ".npy", npy_bytes(header, draw(st.binary(max_size=64))))
    data = buf.getvalue()
    cut = draw(st.integers(0, len(data)))
    return data if draw(st.booleans()) else data[:cut]


yaml_scalars = st.sampled_from(["1", "1.0e300", "1" + "0" * 400, "yes", "'yes'", "null", "[]", "{}", "-1", "0",
                                "*a", "&a 1", "!!python/object:os.system ''", "[[[[[[]]]]]]", "nan", ".inf", "2.0",
                                "'x.pgm'", "[0, 0, 0]", "[0.1, 0.1, 0.5, 0.5]", "{center: [1, 1], radius: 0.2}"])
yaml_keys = st.sampled_from(["name", "width", "height", "obstacles", "image", "resolution", "origin", "negate",
                             "occupied_thresh", "free_thresh", "mode", "rectangle", "circle", "polygon", "robots",
                             "durations", "seeds", "domains"])


@st.composite
def yaml_bytes(draw):
    lines = [f"{draw(yaml_keys)}: {draw(yaml_scalars)}" for _ in range(draw(st.integers(0, 8)))]
    if draw(st.booleans()):
        lines.append("obstacles:\n  - " + "\n  - ".join(f"{draw(yaml_keys)}: {draw(yaml_scalars)}"
                                                       for _ in range(draw(st.integers(1, 3)))))
    return "\n".join(lines).encode()


# --------------------------------------------------------------------------- one test per parser


@FUZZ
@given(data=csv_bytes())
def test_csv_logs(tmp_path_factory, data):
    one_line_or_ok(read_log, _file(tmp_path_factory, "log.csv", data))


@pytest.mark.filterwarnings("ignore:Duplicate name")
@FUZZ
@given(data=npz_bytes())
def test_npz_logs(tmp_path_factory, data):
    one_line_or_ok(read_log, _file(tmp_path_factory, "log.npz", data))


@FUZZ
@given(data=yaml_bytes())
def test_domain_yaml(tmp_path_factory, data):
    one_line_or_ok(load_domain, _file(tmp_path_factory, "domain.yaml", data))


@FUZZ
@given(data=yaml_bytes())
def test_experiment_yaml(tmp_path_factory, data):
    one_line_or_ok(load_experiment, _file(tmp_path_factory, "exp.yaml", data))


@FUZZ
@given(header=st.sampled_from([b"P5", b"P2", b"P6", b"\x89PNG\r\n\x1a\n", b"BM", b"GIF89a"]),
       dims=st.tuples(st.integers(0, 10**11), st.integers(0, 10**11)), rest=st.binary(max_size=64))
def test_map_images(tmp_path_factory, header, dims, rest):
    image = _file(tmp_path_factory, "map.pgm", header + f"\n{dims[0]} {dims[1]}\n255\n".encode() + rest)
    yaml_path = image.parent / "map.yaml"
    yaml_path.write_text("image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
                         "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    one_line_or_ok(load_domain, yaml_path)


def _template_folder(root: Path) -> Path:
    from corpus._hostile_inputs import output_folder

    out = root / "template"
    if not out.exists():
        output_folder(out)
    return out


json_values = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(),
                                     st.text(max_size=5)),
                           lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner,
                                                                                        max_size=3), max_leaves=8)


@FUZZ
@given(key=st.sampled_from(["n_obstacles", "grid", "barcode", "obstacles", "unknown_regions", "domain", "delta_opt",
                            "alpha_opt", "format", "warnings", "verdict", "agvd", "log", "parameters"]),
       value=json_values, path=st.lists(st.sampled_from([0, "resolution", "origin", "shape", "birth"]), max_size=2))
def test_output_folders(tmp_path_factory, key, value, path):
    import shutil

    out = tmp_path_factory.mktemp("folder") / "out"
    shutil.copytree(_template_folder(tmp_path_factory.getbasetemp()), out)
    summary = json.loads((out / "summary.json").read_text())
    node = summary
    for p in [key, *path][:-1]:
        node = node[p] if isinstance(node, dict) and p in node else node
    last = [key, *path][-1]
    if isinstance(node, dict):
        node[last] = value
    (out / "summary.json").write_text(json.dumps(summary))
    one_line_or_ok(lambda o: load_maps(o, summary=load_summary(o)), out)


@settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=csv_bytes())
def test_the_cli_says_one_line(tmp_path_factory, data, capsys):
    path = _file(tmp_path_factory, "log.csv", data)
    status = main(["plot-log", str(path), "--domain", "square-1", "-o", str(path.parent / "f.png")])
    err = capsys.readouterr().err
    assert status in (0, 2) and "Traceback" not in err
    if status == 2:
        assert len(err.strip().splitlines()) == 1, err


# --------------------------------------------------------------------------- hang and memory limits

LIMITED = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))
from swarmtopo.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.skipif(sys.platform != "linux", reason="rlimits")
@pytest.mark.parametrize("case", ["bomb", "deep", "npz"])
def test_hostile_files_under_a_memory_cap_and_a_timeout(tmp_path, case):
    if case == "bomb":
        text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 14)) + "width: *a13\n"
        (tmp_path / "d.yaml").write_text(text)
        argv = ["build", str(tmp_path / "d.yaml"), "--domain", str(tmp_path / "d.yaml"), "-o", str(tmp_path / "o")]
        argv[1] = str(tmp_path / "log.csv")
        (tmp_path / "log.csv").write_text(HEADER + "\n0,0,1,1,0,0,0\n")
    elif case == "deep":
        (tmp_path / "o").mkdir()
        (tmp_path / "o" / "summary.json").write_text("[" * 10**6 + "]" * 10**6)
        argv = ["report", str(tmp_path / "o")]
    else:
        from corpus._hostile_inputs import npy_bytes, npz_file

        head = npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (2**28,)}, b"\0" * 4096)
        npz_file(tmp_path / "log.npz", [(f"{c}.npy", head) for c in HEADER.split(",")])
        argv = ["build", str(tmp_path / "log.npz"), "--domain", "square-1", "-o", str(tmp_path / "o")]
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", LIMITED, *argv], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PYTHONHASHSEED": "0"})
    assert time.perf_counter() - t0 < 30
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    usage = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert usage < 1_000_000, usage  # kB: under 1 GB
    assert np.isfinite(t0)
