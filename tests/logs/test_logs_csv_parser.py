"""The CSV reader's two paths give the old reader's values bit for bit, and errors keep their line."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _reference.csv_reader import read_csv as reference_read_csv
from swarmtopo.errors import LogFormatError
from swarmtopo.logs import read_log
from swarmtopo.logs._csvfast import parse_block

HEADER = "robot,t,x,y,var_x,cov_xy,var_y"


def _same(a, b):
    for name in ("robot", "t", "mean", "cov"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and np.ascontiguousarray(x).tobytes() == np.ascontiguousarray(y).tobytes(), name
    assert (a.true_pos is None) == (b.true_pos is None)
    if a.true_pos is not None:
        assert a.true_pos.tobytes() == b.true_pos.tobytes()
    assert a.metadata == b.metadata


number = st.one_of(st.floats(-1e5, 1e5, allow_nan=False), st.integers(-10**5, 10**5))
fmt = st.sampled_from(["{:.17g}", "{!r}", "{:.3f}", "{:e}", " {} ", "{:.1E}"])


@st.composite
def csv_text(draw):
    k = draw(st.integers(1, 12))
    lines = [draw(st.sampled_from(["", "# swarmtopo {\"seed\": 1}\n", "# a comment\n"])), HEADER + ",true_x,true_y\n"]
    t = 0.0
    for i in range(k):
        r = draw(st.integers(0, 3))
        t += draw(st.floats(0, 10))
        v = draw(st.floats(0, 1.0))
        vals = [str(r), draw(fmt).format(t)] + [draw(fmt).format(float(draw(number)) % 2.0) for _ in range(2)]
        vals += [repr(v), "0", repr(v)] + [draw(fmt).format(float(draw(number))) for _ in range(2)]
        lines.append(",".join(vals) + draw(st.sampled_from(["\n", "\r\n", "\n\n"])))
        if draw(st.booleans()) and i == 0:
            lines.append(draw(st.sampled_from(["# between records\n", "   \n", '"1","2"\n'])))
    return "".join(lines)


@given(text=csv_text())
def test_both_paths_equal_the_old_reader(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("csv") / "log.csv"
    path.write_bytes(text.encode())
    try:
        want = reference_read_csv(path)
    except LogFormatError as err:
        with pytest.raises(LogFormatError) as info:
            read_log(path)
        assert str(info.value).split(":")[1] == str(err).split(":")[1]  # the same line number
        return
    _same(read_log(path), want)


def test_quoted_fields_and_header(tmp_path):
    path = tmp_path / "q.csv"
    path.write_text('"robot","t","x","y","var_x","cov_xy","var_y"\n"0","0","1.5","0.5","0","0","0"\n')
    log = read_log(path)
    assert log.mean.tolist() == [[1.5, 0.5]]


@pytest.mark.parametrize(("body", "where"), [
    ("0,0,1,1,0,0,0\n0,1,1,x,0,0,0\n", "line 3: field y"),
    ("0,0,1,1,0,0,0\n\n0,1,1,1,0,0\n", "line 4: expected 7 fields"),
    ("0,0,1,1,0,0,0\n# c\n0,1,nan,1,0,0,0\n", "line 4: field x"),
    ("0,0,1,1,0,0,0\n0,0.5,1,1,-1,0,0\n", "line 3: field var_x"),
])
def test_errors_name_the_line(tmp_path, body, where):
    path = tmp_path / "e.csv"
    path.write_text(HEADER + "\n" + body)
    with pytest.raises(LogFormatError, match=where):
        read_log(path)


def _reference_block(block: str, ncols: int, columns: list[int]):
    """Independent reading of a plain block: float() of each field, 0-based line of each record."""
    values, lines = [], []
    for lineno, line in enumerate(block.split("\n")):
        if line:
            fields = line.split(",")
            assert len(fields) == ncols
            values.append([float(fields[j]) for j in columns])
            lines.append(lineno)
    return np.array(values, dtype=np.float64).reshape(-1, len(columns)).T, np.array(lines, dtype=np.int64)


AWKWARD = ("\n\n0,0.1,nan,1e-3\n\n\n1,2.5,-0.0,12345678901234567890123\n3,4.25,7,8\n\n"
           "5,0.30000000000000004,1E+2,.5\n6,7,8,9\n\n\n\n")


@pytest.mark.parametrize("chunks", range(1, 40))
@pytest.mark.parametrize("tail", ["", "\n", "9,8,7,6"])
def test_parallel_chunks_equal_serial_and_reference(chunks, tail):
    block = AWKWARD + tail
    body = ("# swarmtopo {}\na,b,c,d\n" + block).encode()
    offset = body.index(b"a,b,c,d\n") + len("a,b,c,d\n")
    want_values, want_lines = _reference_block(block, 4, [2, 0, 3])
    serial = parse_block(body, 4, [2, 0, 3], offset=offset, chunks=1)
    got = parse_block(body, 4, [2, 0, 3], offset=offset, chunks=chunks)
    assert serial is not None and got is not None
    for values, lines in (serial, got):
        assert values.tobytes() == np.ascontiguousarray(want_values).tobytes()  # bit for bit, nan and -0.0 too
        assert lines.tolist() == want_lines.tolist()


@pytest.mark.parametrize("chunks", [1, 2, 3, 7])
def test_chunks_refuse_what_serial_refuses(chunks):
    good = "1,2\n\n3,4\n" * 5
    for bad in ("5,x\n", "# comment\n", "5,6,7\n", '"5",6\n', "5,6\r\n"):
        assert parse_block((good + bad + good).encode(), 2, [0, 1], chunks=chunks) is None, bad
    assert parse_block((good * 3).encode(), 2, [0, 1], max_rows=29, chunks=chunks) is None
    assert parse_block((good * 3).encode(), 2, [0, 1], max_rows=30, chunks=chunks)[0].shape == (2, 30)


@pytest.mark.parametrize("chunks", [None, 1, 2, 5])
@pytest.mark.parametrize(("block", "values", "lines"), [
    ("", [], []),
    ("\n\n", [], []),
    ("1.5,2", [[1.5], [2.0]], [0]),
    ("\n1.5,2\n", [[1.5], [2.0]], [1]),
])
def test_one_line_and_empty_blocks(chunks, block, values, lines):
    got = parse_block(block.encode(), 2, [0, 1], chunks=chunks)
    assert got is not None
    assert got[0].shape == (2, len(lines)) and got[0].tolist() == (values or [[], []])
    assert got[1].tolist() == lines


@given(rows=st.lists(st.tuples(st.floats(-1e6, 1e6, allow_nan=False), st.integers(0, 3)), max_size=30),
       chunks=st.integers(1, 12))
def test_chunked_lines_and_values_property(rows, chunks):
    block = "".join(f"{i},{x!r}\n" + "\n" * blanks for i, (x, blanks) in enumerate(rows))
    want_values, want_lines = _reference_block(block, 2, [1, 0])
    got = parse_block(block.encode(), 2, [1, 0], chunks=chunks)
    assert got is not None
    assert got[0].tobytes() == np.ascontiguousarray(want_values).tobytes()
    assert got[1].tolist() == want_lines.tolist()


def test_comment_and_blank_lines_keep_line_numbers_through_read_log(tmp_path):
    body = "0,0,1,1,0,0,0\n\n# c\n" * 3 + "0,1,1,x,0,0,0\n"
    path = tmp_path / "c.csv"
    path.write_text(HEADER + "\n" + body)
    with pytest.raises(LogFormatError, match="line 11: field y"):
        read_log(path)


digit_runs = st.integers(1, 24).flatmap(lambda k: st.text("0123456789", min_size=k, max_size=k))


@given(values=st.lists(st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.floats(allow_nan=False, allow_infinity=False).map("{:.17g}".format),
    st.tuples(digit_runs, digit_runs, st.integers(-30, 30)).map(lambda t: f"{t[0]}.{t[1]}e{t[2]}"),
    st.tuples(st.sampled_from(["", "-", "+"]), digit_runs, digit_runs).map(lambda t: f"{t[0]}{t[1]}.{t[2]}"),
    st.tuples(st.sampled_from(["0.", "0.0000000", "00000000"]), digit_runs).map("".join),
), min_size=1, max_size=40), chunks=st.integers(1, 4))
def test_decimal_parser_equals_float(values, chunks):
    """8-digit runs, 19/20 significant digits, leading zeros, exponents: bit for bit what float() gives."""
    block = "".join(f"{v}\n" for v in values).encode()
    got = parse_block(block, 1, [0], chunks=chunks)
    assert got is not None
    want = np.array([float(v) for v in values])
    assert got[0][0].tobytes() == want.tobytes()


@pytest.mark.parametrize("text", [
    "# swarmtopo {\"seed\": 2}\r\n" + HEADER + "\r\n0,0,1,1,0,0,0\r\n0,1,1,2,0,0,0\r\n",  # CR in the head
    HEADER + "\n0,0,1,1,0,0,0\r\n\r\n0,1,1,2,0,0,0\n",  # CR only after the header
    HEADER + "\r0,0,1,1,0,0,0\r0,1,1,2,0,0,0\r",  # old Mac line ends: one line without \n
    "\r\n\r\n" + HEADER + "\n0,0,1,1,0,0,0\n0,1,1,2,0,0,0\n",  # CR in blank lines before the header
])
def test_carriage_returns_read_as_universal_newlines(tmp_path, text):
    path = tmp_path / "cr.csv"
    path.write_bytes(text.encode())
    log = read_log(path)
    _same(log, reference_read_csv(path))
    assert log.mean.tolist() == [[1.0, 1.0], [1.0, 2.0]]


def test_carriage_return_errors_keep_their_line(tmp_path):
    path = tmp_path / "cr.csv"
    path.write_bytes((HEADER + "\r\n0,0,1,1,0,0,0\r\n\r\n0,1,1,x,0,0,0\r\n").encode())
    with pytest.raises(LogFormatError, match="line 4: field y"):
        read_log(path)
