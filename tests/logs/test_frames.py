"""Frames: initial poses and /tf_static place each robot's odometry frame in the map frame."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from swarmtopo.cli import main
from swarmtopo.errors import LogFormatError
from swarmtopo.logs import RobotLog, read_initial_poses, read_log, resolve_frames
from swarmtopo.logs._frames import transform_records, yaw_of_quaternion

_spec = importlib.util.spec_from_file_location("_ros_bags", Path(__file__).parents[1] / "export" / "_ros_bags.py")
ros = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ros)  # the bag writer shared with tests/export

POSES = {0: (0.3, 0.4, 0.7), 1: (1.6, 1.5, -2.0)}


@pytest.fixture
def log():
    """Two robots moving in the map frame of a 2 m square, with correlated covariances."""
    t = np.tile(np.arange(6.0), 2)
    robot = np.repeat([0, 1], 6)
    ang = np.linspace(0, 3, 12)
    mean = np.stack([1.0 + 0.5 * np.cos(ang), 1.0 + 0.5 * np.sin(ang)], axis=1)
    cov = np.array([[[1e-4 * (1 + i), 3e-5], [3e-5, 2e-4]] for i in range(12)])
    return RobotLog(robot, t, mean, cov)


def _poses_csv(path: Path, rows: list[str]) -> Path:
    path.write_text("robot,x,y,theta\n" + "\n".join(rows) + "\n")
    return path


def test_transform_is_a_rotation_then_a_translation():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(5, 2))
    a = rng.normal(size=(5, 2, 2))
    c = a @ a.transpose(0, 2, 1)
    x, y, th = 0.5, -1.0, 0.9
    got_m, got_c = transform_records(m, c, (x, y, th))
    for k in range(5):  # independent: complex multiplication for the mean, R C R^T written out
        z = complex(*m[k]) * complex(math.cos(th), math.sin(th)) + complex(x, y)
        assert got_m[k] == pytest.approx([z.real, z.imag])
        r = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        np.testing.assert_allclose(got_c[k], r @ c[k] @ r.T)
    assert yaw_of_quaternion(0.0, 0.0, math.sin(-1.0), math.cos(-1.0)) == pytest.approx(-2.0)


def test_read_initial_poses_and_its_errors(tmp_path):
    p = _poses_csv(tmp_path / "p.csv", ["# a comment", "0,1.5,2,0.25", '"/robot1",0,0,-1'])
    assert read_initial_poses(p) == {"0": (1.5, 2.0, 0.25), "/robot1": (0.0, 0.0, -1.0)}
    with pytest.raises(LogFormatError, match=r"line 2: expected numbers"):
        read_initial_poses(_poses_csv(tmp_path / "b.csv", ["0,1,x,0"]))
    with pytest.raises(LogFormatError, match=r"line 3: robot '0': expected a robot named once"):
        read_initial_poses(_poses_csv(tmp_path / "c.csv", ["0,1,1,0", "0,2,2,0"]))
    (tmp_path / "d.csv").write_text("name,x,y\n")
    with pytest.raises(LogFormatError, match="expected the header robot,x,y,theta"):
        read_initial_poses(tmp_path / "d.csv")
    with pytest.raises(LogFormatError, match="cannot read"):
        read_initial_poses(tmp_path / "missing.csv")


def test_several_frames_without_transforms_is_an_error_naming_them():
    frames = {"/a/odom": "a/odom", "/b/odom": "b/odom", "/c/pose": "map"}
    ids = {t: i for i, t in enumerate(frames)}
    with pytest.raises(LogFormatError, match=r"several frames.*'a/odom': /a/odom; frame 'b/odom': /b/odom; "
                                             r"frame 'map': /c/pose"):
        resolve_frames(frames, ids, source="x.bag")
    # one frame for all: nothing to do; the frame is the map frame
    assert resolve_frames({"/a": "odom", "/b": "odom"}, {"/a": 0, "/b": 1}) == ("odom", {})
    # static transforms are chained to their root
    from swarmtopo.logs import StaticTransform

    tf = {"a/odom": StaticTransform("world", "a/odom", (1.0, 0.0, math.pi / 2)),
          "world": StaticTransform("map", "world", (0.0, 1.0, 0.0))}
    root, moves = resolve_frames({"/a": "a/odom", "/b": "map"}, {"/a": 0, "/b": 1}, static=tf)
    assert root == "map" and moves["/a"] == pytest.approx((1.0, 1.0, math.pi / 2))


@pytest.mark.parametrize("how", ["initial poses", "tf_static"])
def test_bag_in_two_odometry_frames_is_placed_in_the_map_frame(tmp_path, log, how):
    bag = ros.odometry_bag(tmp_path / "run", log, POSES, tf_static=how == "tf_static")
    poses = None
    if how == "initial poses":  # by id for robot 0, by namespace for robot 1
        poses = read_initial_poses(_poses_csv(tmp_path / "p.csv", [f"0,{','.join(map(str, POSES[0]))}",
                                                                    f"/robot1,{','.join(map(str, POSES[1]))}"]))
    got = read_log(bag, initial_poses=poses)
    np.testing.assert_allclose(got.mean, log.mean, atol=1e-12)
    np.testing.assert_allclose(got.cov, log.cov, atol=1e-15)
    assert got.metadata["frames"] == {"/robot0/odom": "robot0/odom", "/robot1/odom": "robot1/odom"}
    assert got.metadata["map_frame"] == "map"
    assert got.metadata["frame_transforms"]["/robot1/odom"] == pytest.approx(list(POSES[1]))


def test_bag_in_two_frames_without_transforms_names_them(tmp_path, log):
    bag = ros.odometry_bag(tmp_path / "run", log, POSES)
    with pytest.raises(LogFormatError, match=r"several frames without transforms \(frame 'robot0/odom': "
                                             r"/robot0/odom; frame 'robot1/odom': /robot1/odom\)"):
        read_log(bag)
    assert main(["build", str(bag), "--domain", "square-1", "-o", str(tmp_path / "out")]) == 2


def test_a_bag_in_the_map_frame_needs_nothing(tmp_path, log):
    got = read_log(ros.odometry_bag(tmp_path / "run", log, {}))
    np.testing.assert_allclose(got.mean, log.mean, atol=1e-12)
    assert got.metadata["map_frame"] == "map" and "frame_transforms" not in got.metadata


def test_initial_poses_for_csv_logs_by_robot_id(tmp_path, log):
    from swarmtopo.logs import write_log

    moved = RobotLog(log.robot, log.t, log.mean.copy(), log.cov.copy())
    x, y, th = POSES[1]
    rows = log.robot == 1
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    moved.mean[rows] = (log.mean[rows] - [x, y]) @ rot
    moved.cov[rows] = rot.T @ log.cov[rows] @ rot
    path = write_log(moved, tmp_path / "log.csv")
    got = read_log(path, initial_poses={"1": POSES[1]})
    np.testing.assert_allclose(got.mean, log.mean, atol=1e-9)
    with pytest.raises(LogFormatError, match=r"robot\(s\) 7: expected robot ids of the log \(0, 1\)"):
        read_log(path, initial_poses={"7": (0.0, 0.0, 0.0)})


def test_robots_sharing_a_frame_name_are_placed_by_their_topic(tmp_path, log):
    """Every robot logs in a frame called 'odom' of its own: initial poses by namespace tell them apart."""
    topics = {"/robot0/odom": ros.ODOM, "/robot1/odom": ros.ODOM}
    msgs = []
    for k in range(len(log)):
        r = int(log.robot[k])
        x0, y0, th = POSES[r]
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        m = rot.T @ (log.mean[k] - [x0, y0])
        c = rot.T @ log.cov[k] @ rot
        msgs.append((f"/robot{r}/odom", ros.odom_msg(ros.T0 + int(log.t[k] * 1e9), "odom", *m, c[0, 0], c[0, 1],
                                                      c[1, 1])))
    bag = ros.write_bag(tmp_path / "shared", topics, msgs)
    assert read_log(bag).metadata["map_frame"] == "odom"  # one frame name: taken as one frame
    got = read_log(bag, initial_poses={"/robot0": POSES[0], "/robot1": POSES[1]})
    np.testing.assert_allclose(got.mean, log.mean, atol=1e-12)
    with pytest.raises(LogFormatError, match=r"frame 'map': /robot0/odom; frame 'odom': /robot1/odom"):
        read_log(bag, initial_poses={"/robot0": POSES[0]})  # the other robot is left in 'odom'
