"""Every bad robot log: a LogFormatError naming the file, the line (CSV) or robot (NPZ), and the rule."""

from __future__ import annotations

import io

import numpy as np
import pytest

from swarmtopo.errors import LogFormatError, SwarmtopoError
from swarmtopo.logs import RobotLog, read_log

HEADER = "robot,t,x,y,var_x,cov_xy,var_y"
GOOD_ROWS = ["0,0.0,0.1,0.2,0.01,0.0,0.01", "0,0.5,0.2,0.2,0.01,0.005,0.01", "1,0.0,1.0,1.0,0.04,0.0,0.09"]


def expect_error(path, *fragments):
    with pytest.raises(LogFormatError) as info:
        read_log(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    rest = msg.replace(str(path), "<file>")  # the rule and field, not words of the tmp path
    for fragment in fragments:
        assert fragment in rest, f"{fragment!r} not in {rest!r}"
    return msg


def csv_with(tmp_path, bad_row, *, at=1, header=HEADER, name="bad.csv"):
    """A CSV whose data row `at` (0-based) is `bad_row`; returns (path, line number of that row).

    The file starts with a metadata comment and has a blank line and a comment before the data,
    so the line number differs from the record index.
    """
    rows = list(GOOD_ROWS)
    rows[at] = bad_row
    lines = ['# swarmtopo {"seed": 1}', header, "", "# data follow"] + rows
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path, 5 + at


CSV_CASES = {
    # id: (bad row, fragments besides the file and line)
    "nan-x": ("0,0.5,nan,0.2,0.01,0.0,0.01", ["x", "finite"]),
    "inf-t": ("0,inf,0.2,0.2,0.01,0.0,0.01", ["t", "finite"]),
    "minus-inf-var": ("0,0.5,0.2,0.2,-inf,0.0,0.01", ["var_x"]),
    "nan-cov": ("0,0.5,0.2,0.2,0.01,NaN,0.01", ["cov_xy", "finite"]),
    "nan-robot": ("nan,0.5,0.2,0.2,0.01,0.0,0.01", ["robot", "finite"]),
    "negative-var-x": ("0,0.5,0.2,0.2,-0.01,0.0,0.01", ["var_x", "negative"]),
    "negative-var-y": ("0,0.5,0.2,0.2,0.01,0.0,-1e-12", ["var_y", "negative"]),
    "not-psd": ("0,0.5,0.2,0.2,0.01,0.02,0.01", ["positive semi-definite"]),
    "not-psd-zero-var": ("0,0.5,0.2,0.2,0.0,0.001,1.0", ["positive semi-definite"]),
    "text-field": ("0,0.5,abc,0.2,0.01,0.0,0.01", ["x", "number", "abc"]),
    "empty-field": ("0,0.5,,0.2,0.01,0.0,0.01", ["x", "number"]),
    "too-few-fields": ("0,0.5,0.2,0.2,0.01,0.0", ["fields"]),
    "too-many-fields": ("0,0.5,0.2,0.2,0.01,0.0,0.01,9", ["fields"]),
    "fractional-robot": ("0.5,0.5,0.2,0.2,0.01,0.0,0.01", ["robot"]),
    "negative-robot": ("-1,0.5,0.2,0.2,0.01,0.0,0.01", ["robot"]),
    "time-backwards": ("0,-0.25,0.2,0.2,0.01,0.0,0.01", ["backwards", "robot 0"]),
}


@pytest.mark.parametrize("case", sorted(CSV_CASES))
def test_csv_bad_record(tmp_path, case):
    row, fragments = CSV_CASES[case]
    path, line = csv_with(tmp_path, row)
    expect_error(path, f"line {line}", *fragments)


def test_csv_time_backwards_names_both_lines(tmp_path):
    path, line = csv_with(tmp_path, "0,-0.25,0.2,0.2,0.01,0.0,0.01", at=1)
    msg = expect_error(path, f"line {line}", "line 5", "backwards").replace(str(path), "<file>")
    assert msg.index(f"line {line}") < msg.index("line 5")  # the offending line comes first


def test_csv_time_backwards_with_interleaved_robots(tmp_path):
    # Robot 1's record sits between robot 0's; robot 0 still goes backwards in time.
    path = tmp_path / "inter.csv"
    path.write_text("\n".join([HEADER, "0,1.0,0,0,1,0,1", "1,5.0,0,0,1,0,1", "0,0.5,0,0,1,0,1"]) + "\n")
    expect_error(path, "line 4", "robot 0", "backwards")


def test_csv_equal_times_are_fine(tmp_path):
    path = tmp_path / "eq.csv"
    path.write_text("\n".join([HEADER, "0,1.0,0,0,1,0,1", "0,1.0,1,0,1,0,1"]) + "\n")
    assert len(read_log(path)) == 2


def test_psd_boundary_is_accepted(tmp_path):
    # var_x * var_y == cov_xy^2 exactly: singular but positive semi-definite.
    path = tmp_path / "sing.csv"
    path.write_text("\n".join([HEADER, "0,0,0,0,0.25,0.5,1.0", "0,1,0,0,0,0,0"]) + "\n")
    log = read_log(path)
    np.testing.assert_array_equal(log.cov[0], [[0.25, 0.5], [0.5, 1.0]])


@pytest.mark.parametrize(
    ("missing", "header"),
    [("robot", "t,x,y,var_x,cov_xy,var_y"), ("cov_xy", "robot,t,x,y,var_x,var_y"),
     ("var_y", "robot,t,x,y,var_x,cov_xy")],
)
def test_csv_missing_column(tmp_path, missing, header):
    path = tmp_path / "cols.csv"
    n = header.count(",") + 1
    path.write_text("# swarmtopo {}\n" + header + "\n" + ",".join(["0"] * n) + "\n", encoding="utf-8")
    expect_error(path, "line 2", "missing", missing)


def test_csv_only_one_true_column(tmp_path):
    path = tmp_path / "half.csv"
    path.write_text(HEADER + ",true_x\n0,0,0,0,1,0,1,0.5\n", encoding="utf-8")
    expect_error(path, "true_x", "true_y")


def test_csv_duplicate_header_column(tmp_path):
    path = tmp_path / "dup.csv"
    path.write_text(HEADER + ",x\n0,0,0,0,1,0,1,0\n", encoding="utf-8")
    expect_error(path, "line 1", "duplicate", "x")


@pytest.mark.parametrize(
    "text", ["", "\n\n", "# just a comment\n", '# swarmtopo {"a": 1}\n', HEADER + "\n", "# c\n" + HEADER + "\n\n"],
    ids=["empty", "blank", "comment", "metadata-only", "header-only", "header-and-blank"],
)
def test_csv_empty_log(tmp_path, text):
    path = tmp_path / "empty.csv"
    path.write_text(text, encoding="utf-8")
    expect_error(path, "empty")


@pytest.mark.parametrize("meta", ["{not json", "[1, 2]", '"text"', "3"], ids=["invalid", "list", "string", "number"])
def test_csv_bad_metadata(tmp_path, meta):
    path = tmp_path / "meta.csv"
    path.write_text(f"# swarmtopo {meta}\n{HEADER}\n0,0,0,0,1,0,1\n", encoding="utf-8")
    expect_error(path, "line 1", "metadata")


def test_csv_not_utf8(tmp_path):
    path = tmp_path / "latin.csv"
    path.write_bytes(b"# \xff\xfe caf\xe9\n" + HEADER.encode() + b"\n0,0,0,0,1,0,1\n")
    expect_error(path)



def test_csv_with_a_bom_is_read(tmp_path):
    """Spreadsheets write UTF-8 with a BOM; it is not part of the first column's name."""
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + (HEADER + "\n" + "\n".join(GOOD_ROWS) + "\n").encode())
    log = read_log(path)
    np.testing.assert_array_equal(log.robot, [0, 0, 1])
    np.testing.assert_array_equal(log.mean, [[0.1, 0.2], [0.2, 0.2], [1.0, 1.0]])


# --------------------------------------------------------------------------- NPZ


def good_columns(k=4):
    return {
        "robot": np.array([0, 0, 2, 2][:k]),
        "t": np.array([0.0, 1.0, 0.0, 2.0][:k]),
        "x": np.array([0.1, 0.2, 0.3, 0.4][:k]),
        "y": np.array([0.5, 0.6, 0.7, 0.8][:k]),
        "var_x": np.full(k, 0.01),
        "cov_xy": np.zeros(k),
        "var_y": np.full(k, 0.02),
    }


def npz_with(tmp_path, name="bad.npz", **changes):
    cols = good_columns()
    for key, value in changes.items():
        if value is None:
            cols.pop(key)
        else:
            cols[key] = value
    path = tmp_path / name
    np.savez(path, metadata=np.array('{"seed": 1}'), **cols)
    return path


NPZ_CASES = {
    # id: (column changes, fragments besides the file; record 3 is robot 2's second record)
    "nan-y": ({"y": np.array([0.5, 0.6, 0.7, np.nan])}, ["robot 2", "y", "finite"]),
    "inf-t": ({"t": np.array([0.0, np.inf, 0.0, 2.0])}, ["robot 0", "t", "finite"]),
    "nan-true": ({"true_x": np.array([0.0, 0.0, np.nan, 0.0]), "true_y": np.zeros(4)}, ["robot 2", "true_x"]),
    "negative-var": ({"var_y": np.array([0.02, 0.02, 0.02, -0.5])}, ["robot 2", "var_y", "negative"]),
    "not-psd": ({"cov_xy": np.array([0.0, 0.0, 0.0, 0.1])}, ["robot 2", "positive semi-definite"]),
    "time-backwards": ({"t": np.array([0.0, 1.0, 3.0, 2.0])}, ["robot 2", "backwards"]),
    "missing-column": ({"var_x": None}, ["missing", "var_x"]),
    "missing-robot": ({"robot": None}, ["missing", "robot"]),
    "short-column": ({"x": np.array([0.1, 0.2, 0.3])}, ["x"]),
    "text-column": ({"x": np.array(["a", "b", "c", "d"])}, ["x"]),
    "fractional-robot": ({"robot": np.array([0.0, 0.0, 2.5, 2.5])}, ["robot"]),
    "half-truth": ({"true_y": np.zeros(4)}, ["true_x", "true_y"]),
}


@pytest.mark.parametrize("case", sorted(NPZ_CASES))
def test_npz_bad_record(tmp_path, case):
    changes, fragments = NPZ_CASES[case]
    expect_error(npz_with(tmp_path, **changes), *fragments)


def test_npz_record_number_within_robot(tmp_path):
    path = npz_with(tmp_path, var_x=np.array([0.01, 0.01, 0.01, -1.0]))
    expect_error(path, "robot 2 record 1", "var_x")


def test_npz_empty_log(tmp_path):
    path = tmp_path / "empty.npz"
    np.savez(path, **{k: v[:0] for k, v in good_columns().items()})
    expect_error(path, "empty")


@pytest.mark.parametrize("meta", ["{oops", "[1]"], ids=["invalid", "not-an-object"])
def test_npz_bad_metadata(tmp_path, meta):
    path = tmp_path / "meta.npz"
    np.savez(path, metadata=np.array(meta), **good_columns())
    expect_error(path, "metadata")


def test_npz_without_metadata_is_fine(tmp_path):
    path = tmp_path / "nometa.npz"
    np.savez(path, **good_columns())
    log = read_log(path)
    assert log.metadata == {}
    np.testing.assert_array_equal(log.robot, [0, 0, 2, 2])


def test_npz_pickled_column_is_rejected(tmp_path):
    path = tmp_path / "obj.npz"
    cols = good_columns()
    cols["x"] = np.array([0.1, 0.2, 0.3, None], dtype=object)
    np.savez(path, **cols)
    expect_error(path)


@pytest.mark.parametrize(
    "content", [b"not a zip", b"PK\x03\x04" + b"\x00" * 30, b""], ids=["text", "broken-zip", "empty"])
def test_npz_corrupt_file(tmp_path, content):
    path = tmp_path / "corrupt.npz"
    path.write_bytes(content)
    expect_error(path, "NPZ")


def test_npz_truncated_file(tmp_path):
    good = npz_with(tmp_path, name="good.npz")
    data = good.read_bytes()
    path = tmp_path / "trunc.npz"
    path.write_bytes(data[: len(data) // 2])
    expect_error(path, "NPZ")


def _member_payload(data: bytes, member: str) -> tuple[int, int]:
    """(start, length) of `member`'s compressed bytes, from its local file header (zip spec 4.3.7)."""
    import struct
    import zipfile

    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        info = zf.getinfo(member)
    off = info.header_offset
    assert data[off:off + 4] == b"PK\x03\x04"
    name_len, extra_len = struct.unpack("<HH", data[off + 26:off + 30])
    return off + 30 + name_len + extra_len, info.compress_size


def test_npz_damaged_deflate_stream_is_a_log_format_error(tmp_path):
    """A bit-flipped compressed member (zlib.error inside numpy) is a clear LogFormatError."""
    rng = np.random.default_rng(0)
    k = 400
    cols = {"robot": np.repeat(np.arange(4), k // 4), "t": np.tile(np.arange(k // 4, dtype=float), 4),
            "x": rng.random(k), "y": rng.random(k), "var_x": np.full(k, 0.01), "cov_xy": np.zeros(k),
            "var_y": np.full(k, 0.02)}
    good = tmp_path / "good.npz"
    np.savez_compressed(good, metadata=np.array('{"seed": 1}'), **cols)
    data = good.read_bytes()
    start, size = _member_payload(data, "t.npy")  # a compressible member: a real deflate stream
    bad = bytearray(data)
    for i in range(start + size // 3, start + size // 3 + 16):
        bad[i] ^= 0xFF
    path = tmp_path / "damaged.npz"
    path.write_bytes(bytes(bad))
    expect_error(path, "NPZ")


def test_npz_corruption_never_passes_silently(tmp_path):
    """Random byte damage anywhere: either a LogFormatError or exactly the original log."""
    rng = np.random.default_rng(1)
    k = 60
    cols = {"robot": np.repeat(np.arange(3), 20), "t": np.tile(np.arange(20.0), 3), "x": rng.random(k),
            "y": rng.random(k), "var_x": np.full(k, 0.01), "cov_xy": np.zeros(k), "var_y": np.full(k, 0.01),
            "true_x": rng.random(k), "true_y": rng.random(k)}
    good = tmp_path / "good.npz"
    np.savez_compressed(good, metadata=np.array('{"a": 1}'), **cols)
    ref = read_log(good)
    data = good.read_bytes()
    path = tmp_path / "damaged.npz"
    for _ in range(600):
        bad = bytearray(data)
        for _ in range(int(rng.integers(1, 4))):
            bad[int(rng.integers(0, len(bad)))] = int(rng.integers(0, 256))
        path.write_bytes(bytes(bad))
        try:
            log = read_log(path)
        except LogFormatError as err:
            assert str(path) in str(err)
            continue
        for name in ("robot", "t", "mean", "cov", "true_pos"):
            np.testing.assert_array_equal(getattr(log, name), getattr(ref, name), err_msg=name)
        assert log.metadata == ref.metadata


def test_single_npy_array_named_npz(tmp_path):
    path = tmp_path / "array.npz"
    with open(path, "wb") as fh:
        np.save(fh, np.zeros(3))
    expect_error(path, "NPZ")


# --------------------------------------------------------------------------- files and types


def test_missing_file(tmp_path):
    expect_error(tmp_path / "nothing.csv", "no such")


def test_unknown_suffix(tmp_path):
    path = tmp_path / "log.json"
    path.write_text("{}")
    expect_error(path, ".json")


def test_log_format_error_is_a_swarmtopo_error():
    assert issubclass(LogFormatError, SwarmtopoError)


def test_from_columns_default_location_is_robot_and_record():
    cols = good_columns()
    cols["x"] = np.array([0.1, 0.2, np.inf, 0.4])
    with pytest.raises(LogFormatError, match=r"<mem>: robot 2 record 0: field x"):
        RobotLog.from_columns(cols, source="<mem>")


def test_robotlog_shape_checks():
    with pytest.raises(LogFormatError, match="mean"):
        RobotLog(np.array([0]), np.array([0.0]), np.zeros((1, 3)), np.zeros((1, 2, 2)))
    with pytest.raises(LogFormatError, match="true_pos"):
        RobotLog(np.array([0]), np.array([0.0]), np.zeros((1, 2)), np.zeros((1, 2, 2)), np.zeros((2, 2)))
