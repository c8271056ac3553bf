"""Robot logs from ROS bags: real ROS 1 and ROS 2 (sqlite3, mcap) bags written with rosbags."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

from swarmtopo.cli import main
from swarmtopo.errors import LogFormatError, ParameterError
from swarmtopo.logs import read_log, write_log

POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
ODOM = "nav_msgs/msg/Odometry"
POSE = "geometry_msgs/msg/PoseStamped"
STRING = "std_msgs/msg/String"

T0 = 1_700_000_000_123_456_789  # ns since the epoch
FORMATS = ["ros1", "sqlite3", "mcap"]
TS = {"ros1": get_typestore(Stores.ROS1_NOETIC), "ros2": get_typestore(Stores.ROS2_HUMBLE)}


# --------------------------------------------------------------------------- writing bags


def cov36(var_x: float, cov_xy: float, var_y: float) -> np.ndarray:
    """A 6x6 row-major covariance with distinctive junk outside the (x, y) block."""
    c = np.arange(100.0, 136.0)
    c[0], c[1], c[6], c[7] = var_x, cov_xy, cov_xy, var_y
    return c


def make_msg(ts, msgtype: str, stamp_ns: int, x: float, y: float, cov: np.ndarray | None = None):
    T = ts.types
    header_kw = {"seq": 0} if "seq" in T["std_msgs/msg/Header"].__dataclass_fields__ else {}
    if msgtype == STRING:
        return T[STRING](data="hello")
    header = T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
        frame_id="map", **header_kw)
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.5),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))
    if msgtype == POSE:
        return T[POSE](header=header, pose=pose)
    pwc = T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov if cov is not None else cov36(0.01, 0, 0.01))
    if msgtype == POSE_COV:
        return T[POSE_COV](header=header, pose=pwc)
    twist = T["geometry_msgs/msg/TwistWithCovariance"](
        twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0),
                                           angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
        covariance=np.zeros(36))
    return T[ODOM](header=header, child_frame_id="base_link", pose=pwc, twist=twist)


def write_bag(tmp_path: Path, fmt: str, topics: dict[str, str], messages: list[tuple], name: str = "run") -> Path:
    """Write a bag; `messages` are ``(topic, stamp_ns, x, y, cov36)`` in recording order.

    The bag's record time of message i is T0 + i ms, so it differs from the header stamps.
    """
    if fmt == "ros1":
        ts, path = TS["ros1"], tmp_path / f"{name}.bag"
        writer = Writer1(path)
    else:
        ts, path = TS["ros2"], tmp_path / name
        plugin = StoragePlugin.SQLITE3 if fmt == "sqlite3" else StoragePlugin.MCAP
        writer = Writer2(path, version=9, storage_plugin=plugin)
    with writer:
        conns = {t: writer.add_connection(t, m, typestore=ts) for t, m in topics.items()}
        for i, (topic, stamp, x, y, cov) in enumerate(messages):
            msg = make_msg(ts, topics[topic], stamp, x, y, cov)
            data = ts.serialize_ros1(msg, topics[topic]) if fmt == "ros1" else ts.serialize_cdr(msg, topics[topic])
            writer.write(conns[topic], T0 + i * 1_000_000, data)
    return path


# Three robots; topic names chosen so that the sorted order differs from the recording order.
ROBOT_TOPICS = {"/robot_b/odom": ODOM, "/robot_a/pose": POSE_COV, "/robot_c/pose": POSE_COV}
RECORDS = [
    # topic, stamp ns, x, y, (var_x, cov_xy, var_y)
    ("/robot_b/odom", T0 + 5, 1.0, 2.0, (0.01, 0.0, 0.02)),
    ("/robot_a/pose", T0 + 250_000_000, 1 / 3, -2 / 3, (1e-6, 5e-7, 2e-6)),
    ("/robot_c/pose", T0 + 3, np.pi, np.e, (4.0, -1.999, 1.0)),
    ("/robot_b/odom", T0 + 1_000_000_005, 1.5, 2.25, (0.02, 0.001, 0.03)),
    ("/robot_a/pose", T0 + 750_000_001, -0.0, 5e-324, (0.0, 0.0, 0.0)),
    ("/robot_b/odom", T0 + 1_000_000_005, 1.75, 2.5, (1 / 7, 0.1, 1 / 9)),  # same stamp: allowed
    ("/robot_c/pose", T0 + 86_400_000_000_007, 9.99e5, -9.99e5, (2.5, 0.0, 2.5)),
]
EXPECTED_IDS = {"/robot_a/pose": 0, "/robot_b/odom": 1, "/robot_c/pose": 2}


def records(rows=RECORDS):
    return [(t, s, x, y, cov36(*c)) for t, s, x, y, c in rows]


def expected(rows=RECORDS, ids=EXPECTED_IDS):
    """(robot, t, mean, cov) in log order: by robot id, then recording order."""
    rows = [r for r in rows if r[0] in ids]
    t0 = min(r[1] for r in rows)
    rows = sorted(rows, key=lambda r: ids[r[0]])  # stable: keeps recording order within a topic
    robot = np.array([ids[r[0]] for r in rows])
    t = np.array([(r[1] - t0) / 1e9 for r in rows])
    mean = np.array([[r[2], r[3]] for r in rows])
    cov = np.array([[[r[4][0], r[4][1]], [r[4][1], r[4][2]]] for r in rows])
    return robot, t, mean, cov, t0


def bitwise(a, b) -> bool:
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def expect_error(path, *fragments, topics=None, exc=LogFormatError):
    with pytest.raises(exc) as info:
        read_log(path, topics=topics)
    msg = str(info.value)
    assert str(path) in msg, msg
    rest = msg.replace(str(path), "<bag>")
    for fragment in fragments:
        assert fragment in rest, f"{fragment!r} not in {rest!r}"
    return rest


@pytest.fixture(params=FORMATS)
def fmt(request) -> str:
    return request.param


# --------------------------------------------------------------------------- round trips


def test_round_trip_is_exact(tmp_path, fmt):
    path = write_bag(tmp_path, fmt, ROBOT_TOPICS, records())
    log = read_log(path)
    robot, t, mean, cov, t0 = expected()
    assert log.robot.dtype == np.int64
    np.testing.assert_array_equal(log.robot, robot)
    assert bitwise(log.t, t)
    assert bitwise(log.mean, mean)
    assert bitwise(log.cov, cov)
    assert log.true_pos is None
    assert log.n_robots == 3
    assert log.metadata["topics"] == EXPECTED_IDS
    assert list(log.metadata["topics"]) == sorted(EXPECTED_IDS)
    assert log.metadata["msgtypes"] == {t: ROBOT_TOPICS[t] for t in EXPECTED_IDS}
    assert log.metadata["t0_ns"] == t0 == T0 + 3
    assert log.metadata["format"] == ("rosbag1" if fmt == "ros1" else "rosbag2")
    assert log.metadata["bag"] == str(path)
    assert log.t[0] == 249_999_997 / 1e9 and log.t[-1] == 86_400_000_000_004 / 1e9  # integer ns, then seconds


def test_bag_log_survives_write_log(tmp_path):
    log = read_log(write_bag(tmp_path, "mcap", ROBOT_TOPICS, records()))
    back = read_log(write_log(log, tmp_path / "copy.npz"))
    assert bitwise(back.mean, log.mean) and bitwise(back.t, log.t)
    assert back.metadata == log.metadata


@pytest.mark.parametrize("fmt2", ["sqlite3", "mcap"])
def test_storage_file_stands_for_its_folder_or_alone(tmp_path, fmt2):
    folder = write_bag(tmp_path, fmt2, ROBOT_TOPICS, records())
    storage = next(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap"))
    via_file = read_log(storage)
    assert via_file.metadata["bag"] == str(storage)
    assert bitwise(via_file.mean, read_log(folder).mean)
    lone = tmp_path / f"lone{storage.suffix}"
    shutil.copy(storage, lone)
    alone = read_log(lone)
    assert bitwise(alone.cov, expected()[3])
    assert alone.metadata["topics"] == EXPECTED_IDS


def test_explicit_topics_restrict_and_renumber(tmp_path, fmt):
    path = write_bag(tmp_path, fmt, ROBOT_TOPICS, records())
    ids = {"/robot_a/pose": 0, "/robot_c/pose": 1}
    log = read_log(path, topics=["/robot_c/pose", "/robot_a/pose", "/robot_c/pose"])
    robot, t, mean, cov, t0 = expected(ids=ids)
    np.testing.assert_array_equal(log.robot, robot)
    assert bitwise(log.t, t) and bitwise(log.mean, mean) and bitwise(log.cov, cov)
    assert log.metadata["topics"] == ids and log.metadata["t0_ns"] == t0
    one = read_log(path, topics="/robot_b/odom")
    assert one.metadata["topics"] == {"/robot_b/odom": 0}
    assert one.metadata["t0_ns"] == T0 + 5 and one.t[0] == 0.0


def test_other_topics_are_ignored_and_empty_topics_dropped(tmp_path):
    topics = {**ROBOT_TOPICS, "/chatter": STRING, "/robot_d/pose": POSE, "/robot_e/pose": POSE_COV}
    rows = records() + [("/chatter", T0, 0, 0, None), ("/robot_d/pose", T0 - 10**9, 0.0, 0.0, None)]
    log = read_log(write_bag(tmp_path, "ros1", topics, rows))
    assert log.metadata["topics"] == EXPECTED_IDS  # /robot_e/pose has no messages
    assert log.metadata["t0_ns"] == T0 + 3  # the PoseStamped stamp does not count


# --------------------------------------------------------------------------- ground truth


def test_ground_truth_by_nearest_stamp(tmp_path, fmt):
    topics = {"/r0/pose": POSE_COV, "/r0/ground_truth": POSE, "/r1/odom": ODOM, "/r1/ground_truth": ODOM}
    ms = 1_000_000
    rows = [
        ("/r0/ground_truth", T0 + 0 * ms, 10.0, 20.0, None),
        ("/r0/ground_truth", T0 + 100 * ms, 11.0, 21.0, None),
        ("/r0/pose", T0 + 10 * ms, 0.0, 0.0, cov36(1, 0, 1)),   # nearest 0 ms
        ("/r0/pose", T0 + 50 * ms, 0.0, 0.0, cov36(1, 0, 1)),   # tie: the earlier
        ("/r0/pose", T0 + 90 * ms, 0.0, 0.0, cov36(1, 0, 1)),   # nearest 100 ms
        ("/r1/ground_truth", T0 + 300 * ms, 5.0, 6.0, cov36(1, 0, 1)),
        ("/r1/odom", T0 + 20 * ms, 1.0, 1.0, cov36(1, 0, 1)),   # before every truth stamp
        ("/r1/odom", T0 + 900 * ms, 1.0, 1.0, cov36(1, 0, 1)),  # after
        ("/r1/ground_truth", T0 + 200 * ms, 7.0, 8.0, cov36(1, 0, 1)),  # truth out of order
    ]
    log = read_log(write_bag(tmp_path, fmt, topics, rows))
    assert log.metadata["topics"] == {"/r0/pose": 0, "/r1/odom": 1}
    assert log.metadata["ground_truth"] == {"/r0/pose": "/r0/ground_truth", "/r1/odom": "/r1/ground_truth"}
    assert log.metadata["t0_ns"] == T0 + 10 * ms
    np.testing.assert_array_equal(log.true_pos, [[10, 20], [10, 20], [11, 21], [7, 8], [5, 6]])


def test_partial_ground_truth_is_ignored_with_a_warning(tmp_path):
    topics = {"/r0/pose": POSE_COV, "/r0/ground_truth": POSE, "/r1/pose": POSE_COV}
    rows = [("/r0/pose", T0, 0.0, 0.0, None), ("/r0/ground_truth", T0, 1.0, 1.0, None), ("/r1/pose", T0, 0.0, 0.0, None)]
    path = write_bag(tmp_path, "mcap", topics, rows)
    with pytest.warns(UserWarning, match="/r1/pose"):
        log = read_log(path)
    assert log.true_pos is None and "ground_truth" not in log.metadata


def test_nan_ground_truth_names_its_topic(tmp_path):
    topics = {"/r0/pose": POSE_COV, "/r0/ground_truth": POSE}
    rows = [("/r0/pose", T0, 0.0, 0.0, None), ("/r0/ground_truth", T0, 1.0, 1.0, None),
            ("/r0/ground_truth", T0 + 1, np.nan, 1.0, None)]
    expect_error(write_bag(tmp_path, "ros1", topics, rows), "topic /r0/ground_truth message 1", "finite")


# --------------------------------------------------------------------------- invalid records


def bad_rows(k: int, topic="/robot_b/odom", **change):
    """RECORDS with message `k` of `topic` changed (x, y, var_x, cov_xy, var_y, stamp)."""
    rows, seen = [], 0
    for t, s, x, y, c in RECORDS:
        if t == topic:
            if seen == k:
                vx, cxy, vy = c
                s, x, y = change.get("stamp", s), change.get("x", x), change.get("y", y)
                c = (change.get("var_x", vx), change.get("cov_xy", cxy), change.get("var_y", vy))
            seen += 1
        rows.append((t, s, x, y, cov36(*c)))
    return rows


BAD = {
    "nan-cov": (2, {"cov_xy": np.nan}, ["topic /robot_b/odom message 2", "cov_xy", "finite"]),
    "inf-var": (0, {"var_y": np.inf}, ["topic /robot_b/odom message 0", "var_y", "finite"]),
    "nan-x": (1, {"x": np.nan}, ["topic /robot_b/odom message 1", "field x", "finite"]),
    "negative-var": (1, {"var_x": -1e-3}, ["topic /robot_b/odom message 1", "var_x", "negative"]),
    "not-psd": (2, {"cov_xy": 0.5}, ["topic /robot_b/odom message 2", "positive semi-definite"]),
    "time-backwards": (1, {"stamp": T0 + 4}, ["topic /robot_b/odom message 1", "backwards",
                                             "topic /robot_b/odom message 0"]),
}


@pytest.mark.parametrize("case", BAD)
def test_invalid_record_names_topic_and_message(tmp_path, fmt, case):
    k, change, fragments = BAD[case]
    expect_error(write_bag(tmp_path, fmt, ROBOT_TOPICS, bad_rows(k, **change)), *fragments)


# --------------------------------------------------------------------------- topics


def test_no_supported_topic_lists_what_was_found(tmp_path, fmt):
    path = write_bag(tmp_path, fmt, {"/chatter": STRING, "/r0/pose": POSE},
                     [("/chatter", T0, 0, 0, None), ("/r0/pose", T0, 0.0, 0.0, None)])
    expect_error(path, "no robot topic", POSE_COV, ODOM, f"/chatter ({STRING})", f"/r0/pose ({POSE})",
                 "carries no covariance")


def test_bag_without_topics(tmp_path):
    expect_error(write_bag(tmp_path, "sqlite3", {}, []), "no robot topic", "no topics")


def test_topics_without_messages_are_an_empty_log(tmp_path):
    expect_error(write_bag(tmp_path, "ros1", {"/r0/pose": POSE_COV}, []), "empty log", "/r0/pose")
    expect_error(tmp_path / "run.bag", "/r0/pose", "no messages", topics=["/r0/pose"])


@pytest.mark.parametrize("topic, fragments", [
    ("/robot_z/pose", ["topic /robot_z/pose", "not in the bag", "/robot_a/pose"]),
    ("/chatter", ["topic /chatter", STRING, POSE_COV]),
    ("/r0/truth", ["topic /r0/truth", "carries no covariance"]),
])
def test_requested_topic_missing_or_of_wrong_type(tmp_path, fmt, topic, fragments):
    topics = {**ROBOT_TOPICS, "/chatter": STRING, "/r0/truth": POSE}
    path = write_bag(tmp_path, fmt, topics, records() + [("/chatter", T0, 0, 0, None)])
    expect_error(path, *fragments, topics=["/robot_a/pose", topic])


def test_bad_topics_argument(tmp_path):
    path = write_bag(tmp_path, "ros1", ROBOT_TOPICS, records())
    with pytest.raises(ParameterError, match="at least one"):
        read_log(path, topics=[])
    csv = write_log(read_log(path), tmp_path / "log.csv")
    expect_error(csv, "only to ROS bags", topics=["/robot_a/pose"], exc=ParameterError)


# --------------------------------------------------------------------------- unreadable bags


def test_missing_bag(tmp_path):
    expect_error(tmp_path / "nothing.bag", "no such")
    expect_error(tmp_path / "nothing" / "run_0.mcap", "no such")


def test_folder_without_metadata(tmp_path):
    (tmp_path / "folder").mkdir()
    expect_error(tmp_path / "folder", "metadata.yaml")


def corrupt_cases(tmp_path: Path) -> list[Path]:
    paths = []
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"not a bag at all\n" * 20)
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    good1 = write_bag(tmp_path, "ros1", ROBOT_TOPICS, records(), name="good")
    truncated = tmp_path / "truncated.bag"
    truncated.write_bytes(good1.read_bytes()[: good1.stat().st_size // 2])
    paths += [garbage, empty, truncated]
    yaml_dir = tmp_path / "bad_yaml"
    yaml_dir.mkdir()
    (yaml_dir / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    paths.append(yaml_dir)
    for fmt2, suffix in (("sqlite3", ".db3"), ("mcap", ".mcap")):
        folder = write_bag(tmp_path, fmt2, ROBOT_TOPICS, records(), name=f"cut_{fmt2}")
        storage = next(folder.glob(f"*{suffix}"))
        storage.write_bytes(storage.read_bytes()[:-40])
        paths.append(folder)
        folder = write_bag(tmp_path, fmt2, ROBOT_TOPICS, records(), name=f"junk_{fmt2}")
        storage = next(folder.glob(f"*{suffix}"))
        storage.write_bytes(b"\x00junk" * 200)
        paths.append(folder)
    lone = tmp_path / "lone.mcap"
    lone.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)
    paths.append(lone)
    return paths


def test_corrupt_bags_raise_log_format_error(tmp_path):
    for path in corrupt_cases(tmp_path):
        rest = expect_error(path, "cannot read ROS bag")
        assert "Traceback" not in rest


# --------------------------------------------------------------------------- command line


def test_cli_reads_bags_with_topics(tmp_path, capsys):
    path = write_bag(tmp_path, "mcap", ROBOT_TOPICS, records(RECORDS[:6]))
    out = tmp_path / "log.png"
    assert main(["plot-log", str(path), "--topics", "/robot_a/pose", "/robot_b/odom", "-o", str(out)]) == 0
    assert out.stat().st_size > 0
    assert main(["plot-log", str(path), "--topics", "/nope", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "topic /nope" in err[0] and str(path) in err[0]
    assert main(["build", "--occupancy", "x.yaml", "--topics", "/a", "-o", str(tmp_path / "o")]) == 2


def test_humble_sqlite3_bag_without_message_definitions(tmp_path):
    # ROS 2 Humble writes sqlite3 schema 3: no message_definitions table; the Humble typestore decodes it.
    import sqlite3

    folder = write_bag(tmp_path, "sqlite3", ROBOT_TOPICS, records())
    db = sqlite3.connect(next(folder.glob("*.db3")))
    db.execute("DROP TABLE message_definitions")
    db.execute("ALTER TABLE topics DROP COLUMN type_description_hash")
    db.execute("UPDATE schema SET schema_version = 3")
    db.commit()
    db.close()
    log = read_log(folder / "metadata.yaml")
    assert bitwise(log.mean, expected()[2]) and log.metadata["topics"] == EXPECTED_IDS


def test_corrupt_bag_error_is_one_line(tmp_path):
    folder = tmp_path / "bad_yaml"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    assert "\n" not in expect_error(folder, "cannot read ROS bag", "metadata.yaml")


def test_missing_rosbags_is_one_line_naming_the_extra(tmp_path, monkeypatch, capsys):
    path = write_bag(tmp_path, "mcap", ROBOT_TOPICS, records())
    # an import of a module mapped to None raises ModuleNotFoundError: rosbags as if not installed
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)
    with pytest.raises(LogFormatError, match=r"swarmtopo\[ros\]"):
        read_log(path)
    assert main(["build", str(path), "--domain", "square-3", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'swarmtopo[ros]'" in err[0] and "Traceback" not in err[0], err
