"""Robot logs: CSV and NPZ round trips, metadata, ordering and the optional true columns."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmtopo.logs import REQUIRED_COLUMNS, TRUE_COLUMNS, RobotLog, read_log, write_log

FORMATS = ["csv", "npz"]


def make_log(*, truth=True, metadata=None) -> RobotLog:
    """Three robots, sorted by robot then time, with awkward floats."""
    robot = np.array([0, 0, 0, 1, 1, 4])
    t = np.array([0.0, 0.1, 0.1, 0.0, 1e-300, 12345.678901234567])
    mean = np.array([[0.1, 0.2], [1 / 3, 2 / 3], [-0.0, 5e-324], [9.99e5, -9.99e5], [np.pi, np.e], [1.5, 2.1]])
    cov = np.zeros((6, 2, 2))
    cov[:, 0, 0] = [0.0, 1e-6, 0.01, 1.0, 2.5, 1 / 7]
    cov[:, 1, 1] = [0.0, 2e-6, 0.01, 4.0, 2.5, 1 / 9]
    cov[:, 0, 1] = cov[:, 1, 0] = [0.0, 1e-6, -0.01, 1.999, 0.0, 0.1]
    true_pos = mean + np.array([0.01, -0.02]) if truth else None
    return RobotLog(robot, t, mean, cov, true_pos, metadata if metadata is not None else {"seed": 3})


def bitwise_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype.itemsize == b.dtype.itemsize and a.tobytes() == b.tobytes()


def assert_logs_identical(got: RobotLog, want: RobotLog) -> None:
    assert got.robot.dtype == np.int64
    assert got.t.dtype == got.mean.dtype == got.cov.dtype == np.float64
    np.testing.assert_array_equal(got.robot, want.robot)
    for name in ("t", "mean", "cov"):
        assert bitwise_equal(getattr(got, name), np.asarray(getattr(want, name), dtype=np.float64)), name
    if want.true_pos is None:
        assert got.true_pos is None
    else:
        assert bitwise_equal(got.true_pos, want.true_pos)
    assert got.metadata == want.metadata


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("truth", [True, False])
def test_round_trip_is_bitwise(tmp_path, fmt, truth):
    log = make_log(truth=truth)
    path = write_log(log, tmp_path / f"log.{fmt}")
    assert Path(path) == tmp_path / f"log.{fmt}"
    back = read_log(path)
    assert_logs_identical(back, log)
    assert back.has_truth is truth
    assert len(back) == 6
    assert back.n_robots == 3
    # Negative zero and subnormals survive.
    assert np.signbit(back.mean[2, 0])
    assert back.mean[2, 1] == 5e-324


@pytest.mark.parametrize("fmt", FORMATS)
def test_metadata_round_trip(tmp_path, fmt):
    meta = {"domain": {"name": "arena", "width": 1.5, "obstacles": [{"rectangle": [0.3, 0.5, 0.6, 0.9]}]},
            "seed": 12345678901234, "version": "0.1.0", "note": "ünïcødé, \"quotes\", commas, and\nnewlines",
            "flags": [True, False, None], "ratio": 0.1 + 0.2}
    back = read_log(write_log(make_log(metadata=meta), tmp_path / f"m.{fmt}"))
    assert back.metadata == meta
    assert back.metadata["ratio"] == 0.1 + 0.2  # floats survive exactly


@pytest.mark.parametrize("fmt", FORMATS)
def test_numpy_and_path_metadata_is_written_as_plain_json(tmp_path, fmt):
    meta = {"seed": np.int64(7), "sigma": np.float64(0.25), "start": np.array([0.5, 1.5]), "out": Path("a/b")}
    back = read_log(write_log(make_log(metadata=meta), tmp_path / f"n.{fmt}"))
    assert back.metadata == {"seed": 7, "sigma": 0.25, "start": [0.5, 1.5], "out": "a/b"}


@pytest.mark.parametrize("fmt", FORMATS)
def test_empty_metadata(tmp_path, fmt):
    assert read_log(write_log(make_log(metadata={}), tmp_path / f"e.{fmt}")).metadata == {}


def test_csv_layout(tmp_path):
    path = write_log(make_log(truth=True), tmp_path / "log.csv")
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# swarmtopo ")
    assert json.loads(lines[0][len("# swarmtopo "):]) == {"seed": 3}
    assert lines[1] == ",".join(REQUIRED_COLUMNS + TRUE_COLUMNS)
    assert len(lines) == 2 + 6
    assert lines[2].split(",")[0] == "0"


def test_csv_without_truth_has_the_plain_header(tmp_path):
    path = write_log(make_log(truth=False), tmp_path / "log.csv")
    assert path.read_text(encoding="utf-8").splitlines()[1] == "robot,t,x,y,var_x,cov_xy,var_y"


def test_npz_layout(tmp_path):
    path = write_log(make_log(truth=True), tmp_path / "log.npz")
    with np.load(path, allow_pickle=False) as data:
        assert set(data.files) == {*REQUIRED_COLUMNS, *TRUE_COLUMNS, "metadata"}
        assert json.loads(str(data["metadata"])) == {"seed": 3}
        np.testing.assert_array_equal(data["var_y"], make_log().cov[:, 1, 1])


def test_hand_written_csv(tmp_path):
    # Any column order, extra columns ignored, comments and blank lines skipped, no metadata.
    path = tmp_path / "hand.csv"
    path.write_text(textwrap.dedent("""\
        # a log typed by hand
        t,robot,y,x,note,var_y,cov_xy,var_x

        0.5,2,1.0,0.25,a,0.04,0.01,0.09
        # a comment between records
        0.0,1,2.0,1.5,b,1e-4,0,1e-4
        1.5,2,1.5,0.75,c,0.04,-0.02,0.09
        """), encoding="utf-8")
    log = read_log(path)
    assert log.metadata == {}
    assert not log.has_truth
    np.testing.assert_array_equal(log.robot, [1, 2, 2])
    np.testing.assert_array_equal(log.t, [0.0, 0.5, 1.5])
    np.testing.assert_array_equal(log.mean, [[1.5, 2.0], [0.25, 1.0], [0.75, 1.5]])
    np.testing.assert_array_equal(log.cov[1], [[0.09, 0.01], [0.01, 0.04]])
    np.testing.assert_array_equal(log.cov[2], [[0.09, -0.02], [-0.02, 0.04]])


def test_records_are_sorted_by_robot_keeping_time_order(tmp_path):
    # Robots interleaved in the file; equal times keep their file order.
    path = tmp_path / "mixed.csv"
    rows = [(3, 0.0, 1.0), (1, 0.0, 2.0), (3, 1.0, 3.0), (1, 0.5, 4.0), (1, 0.5, 5.0), (0, 2.0, 6.0), (3, 1.0, 7.0)]
    path.write_text("robot,t,x,y,var_x,cov_xy,var_y\n" + "".join(f"{r},{t},{x},0,1,0,1\n" for r, t, x in rows))
    log = read_log(path)
    np.testing.assert_array_equal(log.robot, [0, 1, 1, 1, 3, 3, 3])
    np.testing.assert_array_equal(log.t, [2.0, 0.0, 0.5, 0.5, 0.0, 1.0, 1.0])
    np.testing.assert_array_equal(log.mean[:, 0], [6.0, 2.0, 4.0, 5.0, 1.0, 3.0, 7.0])
    # The same records through NPZ give the same order.
    cols = {"robot": np.array([r for r, _, _ in rows]), "t": np.array([t for _, t, _ in rows]),
            "x": np.array([x for _, _, x in rows]), "y": np.zeros(7), "var_x": np.ones(7), "cov_xy": np.zeros(7),
            "var_y": np.ones(7)}
    np.savez(tmp_path / "mixed.npz", **cols)
    assert_logs_identical(read_log(tmp_path / "mixed.npz"), log)


def test_from_columns_rebuilds_the_log():
    log = make_log()
    cols = log.columns()
    assert list(cols) == [*REQUIRED_COLUMNS, *TRUE_COLUMNS]
    rebuilt = RobotLog.from_columns(cols, metadata={"seed": 3})
    assert_logs_identical(rebuilt, log)


def test_cov_is_symmetric(tmp_path):
    log = read_log(write_log(make_log(), tmp_path / "s.csv"))
    np.testing.assert_array_equal(log.cov[:, 0, 1], log.cov[:, 1, 0])


@pytest.mark.parametrize("fmt", FORMATS)
def test_overwrite_replaces_content(tmp_path, fmt):
    path = tmp_path / f"o.{fmt}"
    write_log(make_log(metadata={"v": 1}), path)
    write_log(make_log(truth=False, metadata={"v": 2}), path)
    back = read_log(path)
    assert back.metadata == {"v": 2}
    assert not back.has_truth
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"o.{fmt}"]


def test_write_creates_parent_directories(tmp_path):
    path = tmp_path / "a" / "b" / "log.npz"
    write_log(make_log(), path)
    assert read_log(path).n_robots == 3


# --------------------------------------------------------------------------- property


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, width=64)  # the physical range of a log
variance = st.floats(0.0, 1e6, allow_nan=False)


@st.composite
def logs(draw):
    k = draw(st.integers(1, 25))
    robot = np.array(draw(st.lists(st.integers(0, 5), min_size=k, max_size=k)), dtype=np.int64)
    t = np.array(draw(st.lists(st.floats(0.0, 1e6), min_size=k, max_size=k)))
    # Times must not go backwards within a robot: sort each robot's times in place.
    for r in np.unique(robot):
        sel = robot == r
        t[sel] = np.sort(t[sel])
    x = np.array(draw(st.lists(finite, min_size=k, max_size=k)))
    y = np.array(draw(st.lists(finite, min_size=k, max_size=k)))
    vx = np.array(draw(st.lists(variance, min_size=k, max_size=k)))
    vy = np.array(draw(st.lists(variance, min_size=k, max_size=k)))
    rho = np.array(draw(st.lists(st.floats(-0.999, 0.999), min_size=k, max_size=k)))
    cxy = rho * np.sqrt(vx * vy)
    cols = {"robot": robot, "t": t, "x": x, "y": y, "var_x": vx, "cov_xy": cxy, "var_y": vy}
    if draw(st.booleans()):
        cols["true_x"] = np.array(draw(st.lists(finite, min_size=k, max_size=k)))
        cols["true_y"] = np.array(draw(st.lists(finite, min_size=k, max_size=k)))
    meta = draw(st.dictionaries(st.text(max_size=8), st.one_of(st.integers(-10**6, 10**6), st.text(max_size=10),
                                                               st.floats(allow_nan=False), st.booleans(), st.none()),
                                max_size=4))
    return cols, meta


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=logs(), fmt=st.sampled_from(FORMATS))
def test_random_logs_round_trip(tmp_path, case, fmt):
    cols, meta = case
    log = RobotLog.from_columns(cols, metadata=meta)
    # Independent expectation: stable sort by robot.
    order = np.argsort(cols["robot"], kind="stable")
    np.testing.assert_array_equal(log.robot, cols["robot"][order])
    assert bitwise_equal(log.t, cols["t"][order])
    assert bitwise_equal(log.mean[:, 0], cols["x"][order])
    assert bitwise_equal(log.cov[:, 0, 1], cols["cov_xy"][order])
    path = tmp_path / f"r.{fmt}"
    write_log(log, path)
    assert_logs_identical(read_log(path), log)
