"""The hostile-input corpus of issue 12: every class, each case refused with exit 2 and one line.

The files are made at test time (a few kB each): special files, YAML/JSON bombs, size lies,
numbers that parse but mean nothing, damaged output folders, identity and size limits.
"""

from __future__ import annotations

import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from _hostile_inputs import (
    HEADER,
    assert_refused,
    edit_summary,
    fifo,
    good_log,
    log_npz,
    map_yaml,
    npy_bytes,
    npz_file,
    output_folder,
    png_header,
    run_cli,
)

from swarmtopo.logs import read_log

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX special files")

BUILD = ["--resolution", "0.1", "--bootstrap", "5", "--no-figures"]


@pytest.fixture(scope="module")
def folder_template(tmp_path_factory) -> Path:
    return output_folder(tmp_path_factory.mktemp("corpus") / "out")


@pytest.fixture
def folder(tmp_path, folder_template) -> Path:
    out = tmp_path / "out"
    shutil.copytree(folder_template, out)
    return out


# --------------------------------------------------------------------------- special files


def test_fifo_as_log_domain_and_image(tmp_path, capsys):
    log = good_log(tmp_path / "log.csv")
    assert_refused(["build", fifo(tmp_path / "pipe.csv"), "--domain", "square-1", "-o", tmp_path / "o", *BUILD],
                   capsys, "expected a regular file", "FIFO")
    assert_refused(["build", log, "--domain", fifo(tmp_path / "pipe.yaml"), "-o", tmp_path / "o", *BUILD],
                   capsys, "expected a regular file", "FIFO")
    fifo(tmp_path / "map.pgm")
    assert_refused(["build", "--occupancy", map_yaml(tmp_path, "map.pgm"), "-o", tmp_path / "o"], capsys,
                   "map.yaml: image", "FIFO")


def test_fifo_as_the_domain_named_in_an_output_folder(tmp_path, folder, capsys):
    pipe = fifo(tmp_path / "dom.yaml")
    edit_summary(folder, lambda d: d["domain"].update(source=str(pipe)))
    assert_refused(["evaluate", folder], capsys, "FIFO")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_devices_as_log_and_domain(tmp_path, device, capsys):
    if not Path(device).exists():
        pytest.skip(f"no {device}")
    (tmp_path / "log.csv").symlink_to(device)
    (tmp_path / "dom.yaml").symlink_to(device)
    assert_refused(["build", tmp_path / "log.csv", "--domain", "square-1", "-o", tmp_path / "o", *BUILD], capsys,
                   "expected a regular file", "character device")
    assert_refused(["build", good_log(tmp_path / "g.csv"), "--domain", tmp_path / "dom.yaml", "-o", tmp_path / "o",
                    *BUILD], capsys, "character device")


def test_a_directory_as_a_log(tmp_path, capsys):
    (tmp_path / "log.csv").mkdir()
    assert_refused(["build", tmp_path / "log.csv", "--domain", "square-1", "-o", tmp_path / "o"], capsys,
                   "expected a regular file", "directory")


# --------------------------------------------------------------------------- YAML and JSON bombs


def _laughs(levels: int = 12) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels)]
    return "\n".join(lines) + f"\nwidth: *a{levels - 1}\nheight: 1.0\nobstacles: []\n"


def test_billion_laughs_in_a_domain_and_a_map_yaml(tmp_path, capsys):
    (tmp_path / "bomb.yaml").write_text(_laughs())
    line = assert_refused(["build", good_log(tmp_path / "g.csv"), "--domain", tmp_path / "bomb.yaml", "-o",
                           tmp_path / "o"], capsys, "bomb.yaml", "alias")
    assert len(line) < 500
    (tmp_path / "map.yaml").write_text(_laughs().replace("width:", "image: x.pgm\nresolution:"))
    assert_refused(["build", "--occupancy", tmp_path / "map.yaml", "-o", tmp_path / "o"], capsys, "alias")


def test_billion_laughs_in_an_experiment(tmp_path, capsys):
    (tmp_path / "exp.yaml").write_text(_laughs().replace("width:", "robots:"))
    assert_refused(["experiment", tmp_path / "exp.yaml", "--dry-run"], capsys, "alias")


def test_a_unicode_escape_beyond_u10ffff_in_yaml(tmp_path, capsys):
    # PyYAML's scanner calls chr() on the escape and raises OverflowError (found by the atheris fuzzer)
    text = 'name: "\\U7FFFFFFF"\nwidth: 1\nheight: 1\n'
    (tmp_path / "dom.yaml").write_text(text)
    (tmp_path / "exp.yaml").write_text(text.replace("width", "robots"))
    assert_refused(["simulate", tmp_path / "dom.yaml", "-o", tmp_path / "log.npz"], capsys, "dom.yaml", "malformed YAML")
    assert_refused(["experiment", tmp_path / "exp.yaml", "--dry-run"], capsys, "exp.yaml", "malformed YAML")


def test_deep_yaml_and_json(tmp_path, folder, capsys):
    (tmp_path / "deep.yaml").write_text("width: " + "[" * 5000 + "]" * 5000 + "\n")
    assert_refused(["build", good_log(tmp_path / "g.csv"), "--domain", tmp_path / "deep.yaml", "-o", tmp_path / "o"],
                   capsys, "nesting")
    (folder / "summary.json").write_text("[" * 100000 + "]" * 100000)
    assert_refused(["evaluate", folder], capsys, "nesting")
    assert_refused(["report", folder], capsys, "nesting")
    assert_refused(["plan", folder, "--start", "0.2", "0.2", "--goal", "1.8", "1.8"], capsys, "nesting")


def test_deep_json_metadata_in_a_csv_log(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text("# swarmtopo " + "[" * 50000 + "]" * 50000 + "\n" + HEADER + "\n0,0,1,1,0,0,0\n")
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "nesting")


# --------------------------------------------------------------------------- sizes


def test_a_pgm_claiming_1e10_pixels(tmp_path, capsys):
    (tmp_path / "big.pgm").write_bytes(b"P5\n100000 100000\n255\n" + b"\0" * 64)
    assert_refused(["build", "--occupancy", map_yaml(tmp_path, "big.pgm"), "-o", tmp_path / "o"], capsys,
                   "--max-cells")


def test_a_20k_png(tmp_path, capsys):
    png_header(tmp_path / "big.png", 20000, 20000)
    line = assert_refused(["build", "--occupancy", map_yaml(tmp_path, "big.png"), "-o", tmp_path / "o"], capsys,
                          "--max-cells")
    assert "400000000" in line


def test_an_npz_member_declaring_1e12_elements(tmp_path, capsys):
    head = npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (10**12,)}, b"\0" * 64)
    path = npz_file(tmp_path / "log.npz", [(f"{c}.npy", head) for c in HEADER.split(",")])
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "expected at most")


def _raw_npy(header: bytes) -> bytes:
    """A version-1.0 ``.npy`` member whose header is these bytes, padded as numpy pads it."""
    text = header + b" " * (64 - (10 + len(header) + 1) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text + b"\0" * 24


# numpy parses the header's dict with tokenize and literal_eval: an unclosed bracket (tokenize's
# TokenError, found by the atheris fuzzer), deep nesting, a dict that is no header, not Python
@pytest.mark.parametrize("header", [b"{'descr': '<f8', 'fortran_order': False, 'shape': (3,",
                                    b"{'descr': '<f8', 'fortran_order': False, 'shape': " + b"(" * 3000,
                                    b"{'descr': 3, 'fortran_order': False, 'shape': (3,), }",
                                    b"\x00\xff not python"])
def test_malformed_npy_headers(tmp_path, header, capsys):
    path = npz_file(tmp_path / "log.npz", [(f"{c}.npy", _raw_npy(header)) for c in HEADER.split(",")])
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "log.npz")


def test_a_small_npz_declaring_2gib(tmp_path, folder, capsys):
    head = npy_bytes({"descr": "<f8", "fortran_order": False, "shape": (2**14, 2**14)}, b"\0" * 1024)
    npz_file(folder / "maps.npz", [("p_free.npy", head)])
    assert_refused(["evaluate", folder], capsys, "maps.npz", "shape")


@pytest.mark.parametrize("width", ["1" + "0" * 400, "1e300", "1.0e300"])
def test_huge_widths(tmp_path, width, capsys):
    (tmp_path / "d.yaml").write_text(f"width: {width}\nheight: 1.0\nobstacles: []\n")
    assert_refused(["build", good_log(tmp_path / "g.csv"), "--domain", tmp_path / "d.yaml", "-o", tmp_path / "o"],
                   capsys, "width")


def test_a_fine_resolution_is_over_the_cell_budget_and_max_cells_raises_it(tmp_path, capsys):
    log = good_log(tmp_path / "g.csv")
    assert_refused(["build", log, "--domain", "square-1", "-o", tmp_path / "o", "--resolution", "1e-4"], capsys,
                   "--max-cells")
    assert_refused(["build", log, "--domain", "square-1", "-o", tmp_path / "o", "--resolution", "0.01",
                    "--max-cells", "1000"], capsys, "expected at most 1000 cells")


# --------------------------------------------------------------------------- numbers that parse but mean nothing


def test_1e308_coordinates(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text(f"{HEADER}\n0,0,1e308,1,0,0,0\n")
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "line 2", "field x")


def test_complex_npz_arrays(tmp_path, capsys):
    path = log_npz(tmp_path / "log.npz", x=np.full(3, 1 + 1j))
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "'x'", "complex")


@pytest.mark.filterwarnings("ignore:Duplicate name")
def test_duplicate_npz_members(tmp_path, capsys):
    good = log_npz(tmp_path / "good.npz")
    with np.load(good) as z:
        members = [(f"{k}.npy", _npy(z[k])) for k in z.files]
    path = npz_file(tmp_path / "log.npz", [*members, ("x.npy", _npy(np.full(3, 9.0)))])
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "'x.npy' twice")


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


@pytest.mark.parametrize("negate", ['"yes"', "yes", "true", "1.0"])
def test_negate_must_be_0_or_1(tmp_path, negate, capsys):
    png_header(tmp_path / "m.png", 4, 4)
    path = map_yaml(tmp_path, "m.png")
    path.write_text(path.read_text().replace("negate: 0", f"negate: {negate}"))
    assert_refused(["build", "--occupancy", path, "-o", tmp_path / "o"], capsys, "negate")


def test_estimates_50_m_outside_a_2_m_domain(tmp_path, capsys):
    log = good_log(tmp_path / "far.csv")
    with open(log, "a") as fh:
        fh.write("".join(f"{r},{100 + r},51.5,50.5,0.0004,0,0.0004\n" for r in range(3)))  # 50 m outside
    assert_refused(["build", log, "--domain", "square-1", "-o", tmp_path / "o", *BUILD], capsys,
                   "outside the domain", "--clip-outside")
    status, _, err = run_cli(["build", log, "--domain", "square-1", "-o", tmp_path / "o", *BUILD, "--clip-outside"],
                             capsys)
    assert status == 0, err
    warnings = json.loads((tmp_path / "o" / "summary.json").read_text())["warnings"]
    assert any("3 of 93 position estimates" in w and "--clip-outside" in w for w in warnings), warnings


# --------------------------------------------------------------------------- damaged output folders

DAMAGE = {
    "string for a number": lambda d: d.update(delta_opt="0.5"),
    "list for a mapping": lambda d: d.update(grid=[0.1, [0, 0], [20, 20]]),
    "bar without birth": lambda d: d.update(barcode=[{"dim": 1, "death": 0.5}]),
    "n_obstacles three": lambda d: d.update(n_obstacles="three"),
    "resolution changed": lambda d: d["grid"].update(resolution=0.05),
    "newer format": lambda d: d.update(format=99),
    "obstacle without centroid": lambda d: d.update(obstacles=[{"label": 1}]),
    "warnings not strings": lambda d: d.update(warnings=[1]),
    "big int shape": lambda d: d["grid"].update(shape=[10**400, 1]),
}


@pytest.mark.parametrize("case", sorted(DAMAGE))
@pytest.mark.parametrize("command", ["plan", "evaluate", "report"])
def test_damaged_summary(folder, case, command, capsys):
    edit_summary(folder, DAMAGE[case])
    extra = ["--start", "0.2", "0.2", "--goal", "1.8", "1.8"] if command == "plan" else []
    assert_refused([command, folder, *extra], capsys, "summary.json" if case != "resolution changed" else "json")


def test_maps_from_another_build(tmp_path, folder, capsys):
    other = output_folder(tmp_path / "other")
    edit_summary(other, lambda d: d.update(n_obstacles=0))
    shutil.copy(folder / "maps.npz", other / "maps.npz")  # 1 labelled obstacle beside a summary counting 0
    assert_refused(["evaluate", other], capsys, "labels obstacle 1", "different builds")


# --------------------------------------------------------------------------- identity and size


def test_robot_ids_beyond_int64(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text(f"{HEADER}\n9223372036854775808,0,1,1,0,0,0\n")
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "64 bits")
    path = log_npz(tmp_path / "log.npz", robot=np.full(3, 2**63, dtype=np.uint64))
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "int64")


def test_ids_2_53_and_2_53_plus_1_stay_two_robots(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text(f"{HEADER}\n9007199254740992,0,1,1,0,0,0\n9007199254740993,0,1,1,0,0,0\n")
    log = read_log(path)
    assert log.n_robots == 2 and sorted(log.robot.tolist()) == [2**53, 2**53 + 1]
    path = log_npz(tmp_path / "float.npz", robot=np.array([2.0**53, 2.0**53 + 2, 0.0]))
    assert_refused(["build", path, "--domain", "square-1", "-o", tmp_path / "o"], capsys, "2**53")


@pytest.mark.parametrize("flags", [["--dt", "1e-9"], ["--duration", "1e9"], ["--robots", "100000000"]])
def test_unbounded_simulations(tmp_path, flags, capsys):
    assert_refused(["simulate", "square-1", "-o", tmp_path / "log.npz", *flags], capsys, "robot-steps")


def test_an_experiment_with_a_million_seeds(tmp_path, capsys):
    (tmp_path / "exp.yaml").write_text("domains: [square-1]\nrobots: 5\ndurations: 10\nseeds: 1000000\n")
    assert_refused(["experiment", tmp_path / "exp.yaml", "--dry-run"], capsys, "seeds")
    (tmp_path / "exp.yaml").write_text("domains: [square-1]\nrobots: 5\ndurations: 10\nseeds: '0:1000000000000'\n")
    assert_refused(["experiment", tmp_path / "exp.yaml", "--dry-run"], capsys, "seeds")
