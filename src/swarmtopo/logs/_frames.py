"""Coordinate frames of robot logs: each robot's poses placed in one map frame.

Robots often log in their own odometry frames (``robot0/odom``, ``robot1/odom``: each starts at
its own origin). To build one map, every robot's frame must be placed in the *map frame*, by

- an **initial pose** ``(x, y, theta)``: the pose in the map frame (metres, radians) of the
  robot's frame origin, i.e. where the robot started when its odometry starts at zero; read from
  a CSV file ``robot,x,y,theta`` (:func:`read_initial_poses`), where ``robot`` is the robot id,
  its topic, its topic namespace or its frame id; or
- a **static transform** (a bag's ``/tf_static``): parent frame, child frame, translation and
  yaw; chains are followed to their root, which is then the map frame.

A position ``p`` in a robot frame placed at ``(x, y, theta)`` is ``R(theta) p + (x, y)`` in the
map frame and its covariance ``R Sigma R^T``. Robots that need no transform must already log in
the map frame. A log whose robots end in more than one frame is an error naming them
(:func:`resolve_frames`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LogFormatError
from ._model import RobotLog

__all__ = ["MAP_FRAME", "Pose2D", "StaticTransform", "place_robots", "read_initial_poses", "resolve_frames", "transform_records",
           "yaw_of_quaternion"]

#: The name of the map frame that initial poses are given in.
MAP_FRAME = "map"
#: ``(x, y, theta)``: metres, metres, radians.
Pose2D = tuple[float, float, float]
INITIAL_POSE_COLUMNS = ("robot", "x", "y", "theta")


@dataclass(frozen=True)
class StaticTransform:
    """A static transform: ``child`` frame placed in ``parent`` at ``pose`` ``(x, y, yaw)``."""

    parent: str
    child: str
    pose: Pose2D


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z of a unit quaternion, radians.

    Examples
    --------
    >>> round(yaw_of_quaternion(0.0, 0.0, math.sin(0.25), math.cos(0.25)), 12)
    0.5
    """
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _compose(outer: Pose2D, inner: Pose2D) -> Pose2D:
    """The pose of `inner` (given in a frame placed at `outer`) in `outer`'s parent frame."""
    x, y, t = outer
    c, s = math.cos(t), math.sin(t)
    return (x + c * inner[0] - s * inner[1], y + s * inner[0] + c * inner[1], t + inner[2])


def transform_records(mean: np.ndarray, cov: np.ndarray, pose: Pose2D) -> tuple[np.ndarray, np.ndarray]:
    """Means ``(K, 2)`` and covariances ``(K, 2, 2)`` of a frame placed at `pose`, in the parent frame.

    Examples
    --------
    >>> m, c = transform_records(np.array([[1.0, 0.0]]), np.array([[[4.0, 0.0], [0.0, 1.0]]]),
    ...                          (1.0, 2.0, math.pi / 2))
    >>> np.round(m, 12).tolist(), np.round(c, 12).tolist()
    ([[1.0, 3.0]], [[[1.0, 0.0], [0.0, 4.0]]])
    """
    x, y, t = pose
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    new_mean = np.asarray(mean, dtype=np.float64) @ rot.T + np.array([x, y])
    new_cov = rot @ np.asarray(cov, dtype=np.float64) @ rot.T
    return new_mean, new_cov


def read_initial_poses(path: str | Path) -> dict[str, Pose2D]:
    """Read a CSV file ``robot,x,y,theta`` (map frame: metres, metres, radians), one robot a line.

    ``robot`` is a robot id, a topic, a topic namespace or a frame id (matched in that order by
    :func:`resolve_frames`). Lines starting with ``#`` and blank lines are skipped.

    Raises
    ------
    LogFormatError
        Naming the file and line: a missing file, a wrong header, a non-finite number, a robot
        given twice.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise LogFormatError(f"{p}: cannot read initial poses: {err}") from err
    rows = [(i + 1, r) for i, r in enumerate(csv.reader(text.splitlines()))
            if r and not r[0].lstrip().startswith("#") and any(c.strip() for c in r)]
    if not rows or [c.strip() for c in rows[0][1]] != list(INITIAL_POSE_COLUMNS):
        got = ",".join(rows[0][1]) if rows else "an empty file"
        raise LogFormatError(f"{p}: expected the header {','.join(INITIAL_POSE_COLUMNS)}, got {got}")
    poses: dict[str, Pose2D] = {}
    for line, row in rows[1:]:
        if len(row) != 4:
            raise LogFormatError(f"{p}: line {line}: expected 4 fields robot,x,y,theta, got {len(row)}")
        robot = row[0].strip()
        try:
            x, y, theta = (float(v) for v in row[1:])
        except ValueError as err:
            raise LogFormatError(f"{p}: line {line}: expected numbers x,y,theta, got {','.join(row[1:])}") from err
        if not all(math.isfinite(v) for v in (x, y, theta)):
            raise LogFormatError(f"{p}: line {line}: expected finite numbers x,y,theta, got {x},{y},{theta}")
        if not robot or robot in poses:
            raise LogFormatError(f"{p}: line {line}: robot {robot!r}: expected a robot named once")
        poses[robot] = (x, y, theta)
    return poses


def _namespace(topic: str) -> str:
    return topic.rsplit("/", 1)[0] or topic


def _initial_pose(topic: str, robot_id: int, frame: str, poses: Mapping[str, Pose2D]) -> Pose2D | None:
    for key in (str(robot_id), topic, _namespace(topic), _namespace(topic).lstrip("/"), frame):
        if key in poses:
            return poses[key]
    return None


def _chain(frame: str, tf: Mapping[str, StaticTransform]) -> tuple[str, Pose2D]:
    """The root of `frame` in the static transform tree and the pose of `frame` in it."""
    pose: Pose2D = (0.0, 0.0, 0.0)
    seen = {frame}
    while frame in tf:
        step = tf[frame]
        pose = _compose(step.pose, pose)
        frame = step.parent
        if frame in seen:
            raise LogFormatError(f"/tf_static: the transforms form a loop through frame {frame!r}")
        seen.add(frame)
    return frame, pose


def resolve_frames(frames: Mapping[str, str], robot_ids: Mapping[str, int], *,
                   initial_poses: Mapping[str, Pose2D] | None = None,
                   static: Mapping[str, StaticTransform] | None = None,
                   source: str = "<log>") -> tuple[str, dict[str, Pose2D]]:
    """The map frame and the transform of every robot whose frame is not the map frame.

    Parameters
    ----------
    frames : mapping of str to str
        Robot topic (or name) -> the frame its poses are in (``header.frame_id``).
    robot_ids : mapping of str to int
        Robot topic -> robot id (for matching initial poses by id).
    initial_poses : mapping, optional
        From :func:`read_initial_poses`; they win over static transforms.
    static : mapping, optional
        Child frame -> :class:`StaticTransform` (a bag's ``/tf_static``).
    source : str
        The log, for messages.

    Returns
    -------
    (str, dict)
        The map frame (``"map"`` when initial poses are used, else the root of the static
        transforms, else the one frame every robot logs in) and ``{topic: (x, y, theta)}`` for the
        robots to transform.

    Raises
    ------
    LogFormatError
        When the robots end in more than one frame: the message names each frame and its topics.

    Examples
    --------
    >>> resolve_frames({"/a/odom": "a/odom", "/b/odom": "b/odom"}, {"/a/odom": 0, "/b/odom": 1},
    ...                initial_poses={"0": (1.0, 0.0, 0.0), "/b": (0.0, 2.0, 0.0)})
    ('map', {'/a/odom': (1.0, 0.0, 0.0), '/b/odom': (0.0, 2.0, 0.0)})
    """
    poses = dict(initial_poses or {})
    tf = dict(static or {})
    roots: dict[str, list[str]] = {}
    moves: dict[str, Pose2D] = {}
    for topic, frame in frames.items():
        pose = _initial_pose(topic, robot_ids.get(topic, -1), frame, poses)
        if pose is not None:
            root = MAP_FRAME
        else:
            root, pose = _chain(frame, tf)
            pose = None if root == frame else pose
        roots.setdefault(root, []).append(topic)
        if pose is not None:
            moves[topic] = pose
    if len(roots) > 1:
        named = "; ".join(f"frame {f!r}: {', '.join(sorted(t))}" for f, t in sorted(roots.items()))
        raise LogFormatError(f"{source}: the robots' poses are in several frames without transforms ({named}); "
                             "expected one map frame: give --initial-poses FILE (robot,x,y,theta) or a "
                             "/tf_static transform for each robot frame")
    return next(iter(roots), MAP_FRAME), moves


def place_robots(log: RobotLog, initial_poses: Mapping[str, Pose2D], *, source: str = "<log>") -> RobotLog:
    """A CSV or NPZ log with each listed robot's records moved from its own frame into the map frame.

    `initial_poses` is keyed by robot id (``"0"``, ``"1"``, ...); robots not listed are taken to
    log in the map frame already. ``metadata["frame_transforms"]`` records what was applied.

    Raises
    ------
    LogFormatError
        When a key is not a robot id of the log.

    Examples
    --------
    >>> log = RobotLog(np.array([0, 1]), np.zeros(2), np.array([[1.0, 0.0], [1.0, 0.0]]), np.zeros((2, 2, 2)))
    >>> place_robots(log, {"1": (0.0, 0.0, math.pi)}).mean.round(12).tolist()
    [[1.0, 0.0], [-1.0, 0.0]]
    """
    ids = {str(int(r)) for r in np.unique(log.robot)}
    unknown = sorted(set(initial_poses) - ids)
    if unknown:
        raise LogFormatError(f"{source}: initial poses for robot(s) {', '.join(unknown)}: expected robot ids of "
                             f"the log ({', '.join(sorted(ids, key=int))})")
    mean, cov = log.mean.copy(), log.cov.copy()
    for key, pose in initial_poses.items():
        rows = log.robot == int(key)
        mean[rows], cov[rows] = transform_records(log.mean[rows], log.cov[rows], pose)
    metadata = {**log.metadata, "frame_transforms": {k: list(v) for k, v in initial_poses.items()}}
    return RobotLog(log.robot, log.t, mean, cov, log.true_pos, metadata)
