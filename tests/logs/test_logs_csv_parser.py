"""The CSV reader's two paths give the old reader's values bit for bit, and errors keep their line."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _reference.csv_reader import read_csv as reference_read_csv
from swarmtopo.errors import LogFormatError
from swarmtopo.logs import read_log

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
