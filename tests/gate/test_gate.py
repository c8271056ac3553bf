"""The input gates of swarmtopo._gate: regular files, YAML/JSON budgets, images, NPZ headers, the cell budget."""

from __future__ import annotations

import io
import os
import threading
import zipfile

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from swarmtopo._gate import (
    DEFAULT_MAX_CELLS,
    cell_budget,
    check_cells,
    check_image,
    current_max_cells,
    load_json,
    load_yaml,
    open_regular,
    read_bytes,
    read_npz,
)
from swarmtopo.errors import LogFormatError, ParameterError
from swarmtopo.grid import Grid


def _in_time(fn, seconds=5.0):
    """Run `fn` in a thread; fail when it has not returned within `seconds` (a hang)."""
    box: dict = {}

    def target():
        try:
            box["value"] = fn()
        except BaseException as err:
            box["error"] = err

    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), "hung"
    if "error" in box:
        raise box["error"]
    return box.get("value")


# --------------------------------------------------------------------------- regular files


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX")
def test_a_fifo_is_refused_at_once(tmp_path):
    os.mkfifo(tmp_path / "p")
    with pytest.raises(ParameterError, match="expected a regular file .*FIFO"):
        _in_time(lambda: read_bytes(tmp_path / "p", limit=10, what="log"))


def test_directories_devices_and_missing_files(tmp_path):
    with pytest.raises(ParameterError, match="directory"):
        read_bytes(tmp_path, limit=10, what="log")
    if os.path.exists("/dev/zero"):
        with pytest.raises(LogFormatError, match="character device"):
            read_bytes("/dev/zero", limit=10, what="log", error=LogFormatError)
    with pytest.raises(ParameterError, match="no such log"):
        read_bytes(tmp_path / "nope", limit=10, what="log")


def test_the_size_limit_is_checked_before_reading(tmp_path):
    (tmp_path / "f").write_bytes(b"x" * 11)
    assert read_bytes(tmp_path / "f", limit=11, what="f") == b"x" * 11
    with pytest.raises(ParameterError, match="at most 10 bytes, got 11 bytes"):
        read_bytes(tmp_path / "f", limit=10, what="f")
    with open_regular(tmp_path / "f", limit=11, what="f") as fh:
        assert fh.read() == b"x" * 11


# --------------------------------------------------------------------------- YAML


DOCS = ["a: 1\nb: [1, 2.5, x]\n", "base: &b {x: 1}\nother: *b\n", "- [1, 2]\n- {k: v}\n", "x: null\n", "1e-5\n"]


@pytest.mark.parametrize("doc", DOCS)
def test_ordinary_yaml_reads_as_the_safe_loader_does(doc):
    assert load_yaml(doc, path="d.yaml") == yaml.safe_load(doc)


def test_an_alias_bomb_is_refused_before_it_expands():
    doc = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"b{i}: &b{i} [{', '.join(['*' + ('a' if i == 0 else f'b{i - 1}')] * 10)}]\n" for i in range(9))
    with pytest.raises(ParameterError, match=r"d\.yaml: line \d+ malformed YAML: .*alias"):
        _in_time(lambda: load_yaml(doc, path="d.yaml"))


def test_deep_yaml_is_refused_without_a_recursion_error():
    with pytest.raises(ParameterError, match="nesting"):
        load_yaml("[" * 3000 + "]" * 3000, path="d.yaml")
    assert load_yaml("[" * 30 + "]" * 30, path="d.yaml") is not None


def test_yaml_errors_are_one_short_line():
    with pytest.raises(ParameterError) as info:
        load_yaml("a: [1, 2\nb: " + "x" * 10000, path="d.yaml")
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


# --------------------------------------------------------------------------- JSON


def test_json_depth_big_ints_and_nan():
    assert load_json('{"a": [1, 2.5, null]}', path="s.json") == {"a": [1, 2.5, None]}
    with pytest.raises(ParameterError, match="nesting"):
        load_json("[" * 100000 + "]" * 100000, path="s.json")
    with pytest.raises(ParameterError, match="nesting"):
        load_json("[" * 70 + "]" * 70, path="s.json")
    with pytest.raises(ParameterError, match="malformed JSON"):
        load_json("1" * 5000, path="s.json")
    with pytest.raises(ParameterError, match="not a JSON number"):
        load_json("[NaN]", path="s.json", allow_nan=False)


# --------------------------------------------------------------------------- the cell budget


def test_the_cell_budget_and_its_context():
    assert current_max_cells() == DEFAULT_MAX_CELLS
    assert check_cells((7000, 7000), what="g") == 49_000_000
    with pytest.raises(ParameterError, match="--max-cells"):
        check_cells((8000, 8000), what="g")
    with cell_budget(100):
        assert current_max_cells() == 100
        with pytest.raises(ParameterError, match="expected at most 100 cells"):
            Grid(0.1, (0.0, 0.0), (11, 10))
    assert current_max_cells() == DEFAULT_MAX_CELLS
    with pytest.raises(ParameterError, match="max_cells"), cell_budget(0):
        pass
    with pytest.raises(ParameterError, match="about 10\\^400"):
        check_cells((10**400, 1), what="g")


# --------------------------------------------------------------------------- images


def test_image_dimensions_are_checked_before_decoding():
    from PIL import Image

    buf = io.BytesIO()
    Image.new("L", (40, 30), 200).save(buf, format="PNG")
    with cell_budget(1199), pytest.raises(ParameterError, match="expected at most 1199 cells"):
        check_image(io.BytesIO(buf.getvalue()), where="m.png")
    with check_image(io.BytesIO(buf.getvalue()), where="m.png") as img:
        assert img.size == (40, 30) and np.asarray(img).mean() == 200


def test_a_pgm_header_beyond_pil_bomb_limit_is_one_error():
    data = io.BytesIO(b"P5\n200000 200000\n255\n" + b"\0" * 10)
    with pytest.raises(ParameterError, match="--max-cells"):
        check_image(data, where="m.pgm")


# --------------------------------------------------------------------------- NPZ


arrays = st.one_of(
    hnp.arrays(np.float64, hnp.array_shapes(max_dims=2, max_side=5)),
    hnp.arrays(np.int32, hnp.array_shapes(max_dims=2, max_side=5)),
    hnp.arrays(np.bool_, hnp.array_shapes(max_dims=2, max_side=5)),
)


@given(members=st.dictionaries(st.sampled_from(["a", "b", "c"]), arrays, min_size=1), compressed=st.booleans())
def test_read_npz_equals_numpy_load(tmp_path_factory, members, compressed):
    path = tmp_path_factory.mktemp("npz") / "x.npz"
    (np.savez_compressed if compressed else np.savez)(path, **members)
    got = read_npz(path, what="test")
    with np.load(path) as want:
        assert set(got) == set(want.files)
        for k in got:
            assert got[k].dtype == want[k].dtype and got[k].shape == want[k].shape
            assert got[k].tobytes() == want[k].tobytes()


def test_npz_members_are_checked_from_their_headers(tmp_path):
    np.savez(tmp_path / "c.npz", x=np.ones(3, complex))
    with pytest.raises(ParameterError, match="'x': expected float or integer or unsigned integer or bool"):
        read_npz(tmp_path / "c.npz", what="t")
    np.savez(tmp_path / "big.npz", x=np.ones(101))
    with pytest.raises(ParameterError, match="at most 100 values"):
        read_npz(tmp_path / "big.npz", what="t", max_elements=100)
    np.savez(tmp_path / "s.npz", x=np.ones((2, 3)))
    with pytest.raises(ParameterError, match=r"has shape \(2, 3\), expected \(3, 2\)"):
        read_npz(tmp_path / "s.npz", what="t", shape=(3, 2))
    raw = (tmp_path / "s.npz").read_bytes()
    (tmp_path / "t.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ParameterError, match="cannot read t"):
        read_npz(tmp_path / "t.npz", what="t")


def test_npz_ratio_and_method_bounds(tmp_path):
    buf = io.BytesIO()
    np.save(buf, np.zeros(2**21))
    with zipfile.ZipFile(tmp_path / "z.npz", "w", compression=zipfile.ZIP_BZIP2) as zf:
        zf.writestr("x.npy", buf.getvalue())
    with pytest.raises(ParameterError, match="stored or deflated"):
        read_npz(tmp_path / "z.npz", what="t")
