"""Robot logs from ROS bags (ROS 1 ``.bag`` files and ROS 2 sqlite3/mcap bags), read with ``rosbags``.

Each selected topic is one robot. A record is one message of type
``geometry_msgs/msg/PoseWithCovarianceStamped`` or ``nav_msgs/msg/Odometry``:

- time: ``header.stamp`` minus the earliest stamp of all selected messages, in seconds
  (the absolute start goes into ``metadata["t0_ns"]``, nanoseconds since the epoch);
- mean: ``pose.pose.position.x`` and ``.y``;
- covariance: from the row-major 6x6 ``pose.covariance`` ``c``: ``var_x = c[0]``,
  ``cov_xy = c[1]``, ``var_y = c[7]``.

Robot ids follow the topic names in natural order (0, 1, ...; numbers by value, so
``/robot2`` comes before ``/robot10``): topics named after robot ids keep those ids.
``metadata["topics"]`` maps topic -> id.
When every robot topic ``<ns>/<name>`` has a sibling ``<ns>/ground_truth`` topic
(PoseStamped, Odometry or PoseWithCovarianceStamped), ``true_pos`` is filled with the
ground-truth position whose ``header.stamp`` is nearest to each record's stamp.

**Frames.** Each robot message's ``header.frame_id`` is the frame of its pose. When the robots
log in different frames (their own odometry frames), each frame is placed in the map frame by an
initial pose (``initial_poses``, see :func:`swarmtopo.logs.read_initial_poses`) or by the bag's
``/tf_static`` transforms (``tf2_msgs/msg/TFMessage``); see :mod:`swarmtopo.logs._frames`. A bag
whose robots end in several frames is an error naming them. ``metadata["frames"]`` keeps each
topic's frame, ``metadata["map_frame"]`` the map frame and ``metadata["frame_transforms"]`` the
pose ``[x, y, theta]`` applied to each transformed topic.

``metadata["skipped_topics"]`` names the robot-like topics that were not read and why (no
messages; ``PoseStamped`` without covariance), for the build's warnings.

All failures are :class:`~swarmtopo.errors.LogFormatError` naming the bag, and where there is
one the topic and the 0-based message index within the topic (in bag order).
"""

from __future__ import annotations

import functools
import re
import warnings
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import LogFormatError, ParameterError
from ._frames import Pose2D, StaticTransform, resolve_frames, transform_records, yaw_of_quaternion
from ._model import RobotLog

__all__ = ["read_bag", "is_bag_path", "SUPPORTED_TYPES", "GROUND_TRUTH_TYPES"]

POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
SUPPORTED_TYPES = (POSE_COV, ODOMETRY)
GROUND_TRUTH_TYPES = (POSE_STAMPED, ODOMETRY, POSE_COV)
GROUND_TRUTH_NAME = "ground_truth"
TF_STATIC = "/tf_static"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
ROS2_STORAGE_SUFFIXES = (".db3", ".mcap")
_NS = 1_000_000_000


def is_bag_path(path: Path) -> bool:
    """Whether `path` names a ROS bag: a ``.bag`` file, a folder, a ``.db3``/``.mcap`` file or a
    bag's ``metadata.yaml``."""
    suffix = path.suffix.lower()
    return (suffix == ".bag" or suffix in ROS2_STORAGE_SUFFIXES or path.is_dir()
            or path.name == "metadata.yaml")


def _resolve(path: Path) -> tuple[Path, str]:
    """The path handed to rosbags and the format name ("rosbag1" or "rosbag2")."""
    if not path.exists():
        raise LogFormatError(f"{path}: no such ROS bag")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise LogFormatError(f"{path}: not a ROS 2 bag: expected a folder with metadata.yaml "
                                 f"(or a .bag, .db3 or .mcap file)")
        return path, "rosbag2"
    suffix = path.suffix.lower()
    if suffix == ".bag":
        return path, "rosbag1"
    if path.name == "metadata.yaml":
        return path.parent, "rosbag2"
    if suffix in ROS2_STORAGE_SUFFIXES:
        # A storage file of a bag folder stands for the whole bag (all its split files);
        # a lone storage file (no metadata.yaml beside it) is read on its own.
        parent = path.parent
        if (parent / "metadata.yaml").is_file():
            return parent, "rosbag2"
        return path, "rosbag2"
    raise LogFormatError(f"{path}: not a ROS bag: expected a .bag file, a ROS 2 bag folder with "
                         f"metadata.yaml, or a .db3/.mcap file")


@functools.lru_cache(maxsize=2)
def _default_typestore(fmt: str) -> Any:
    from rosbags.typesys import Stores, get_typestore  # rosbags is heavy and needed for bags only

    return get_typestore(Stores.ROS1_NOETIC if fmt == "rosbag1" else Stores.ROS2_HUMBLE)


@contextmanager
def _rosbags_errors(source: str, what: str) -> Iterator[None]:
    """Turn whatever rosbags (or its storage backends: sqlite, mcap, zstd) raises into a LogFormatError."""
    try:
        yield
    except (LogFormatError, ParameterError, KeyboardInterrupt):
        raise
    except Exception as err:  # rosbags raises many unrelated types for a damaged bag
        detail = " ".join(str(err).split()) or type(err).__name__  # one line, for the CLI
        raise LogFormatError(f"{source}: {what}: {detail}") from err


def _stamp_ns(msg: Any) -> int:
    stamp = msg.header.stamp
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def _normalise_topics(topics: Iterable[str] | str | None) -> list[str] | None:
    if topics is None:
        return None
    if isinstance(topics, str):
        topics = [topics]
    names: list[str] = []
    for name in topics:
        if not isinstance(name, str) or not name:
            raise ParameterError(f"topics: expected non-empty topic names, got {name!r}")
        if name not in names:
            names.append(name)
    if not names:
        raise ParameterError("topics: expected at least one topic name (or None for every supported topic)")
    return names


def _describe(found: dict[str, str]) -> str:
    if not found:
        return "it has no topics"
    return "found " + ", ".join(f"{t} ({m})" for t, m in sorted(found.items()))


def _ground_truth_topic(topic: str) -> str:
    return f"{topic.rsplit('/', 1)[0]}/{GROUND_TRUTH_NAME}"


def _is_ground_truth(topic: str) -> bool:
    return topic.rsplit("/", 1)[-1] == GROUND_TRUTH_NAME


def natural_key(name: str) -> tuple[tuple[int, int, str], ...]:
    """Sort key of a topic name in natural order: runs of digits compare by value.

    >>> sorted(["/robot10", "/robot2", "/robot1/odom", "/a"], key=natural_key)
    ['/a', '/robot1/odom', '/robot2', '/robot10']
    """
    return tuple((1, int(part), part) if part.isdigit() else (0, 0, part) for part in re.split(r"(\d+)", name))


def _select(source: str, found: dict[str, str], topics: list[str] | None) -> list[str]:
    expected = " or ".join(SUPPORTED_TYPES)
    if topics is None:
        chosen = sorted((t for t, m in found.items() if m in SUPPORTED_TYPES and not _is_ground_truth(t)),
                        key=natural_key)
        if not chosen:
            hint = ""
            if any(m == POSE_STAMPED for t, m in found.items() if not _is_ground_truth(t)):
                hint = f"; {POSE_STAMPED} carries no covariance"
            raise LogFormatError(f"{source}: no robot topic of a supported type: expected {expected}; "
                                 f"{_describe(found)}{hint}")
        return chosen
    for name in topics:
        if name not in found:
            raise LogFormatError(f"{source}: topic {name}: not in the bag; {_describe(found)}")
        msgtype = found[name]
        if msgtype == POSE_STAMPED:
            raise LogFormatError(f"{source}: topic {name}: type {POSE_STAMPED} carries no covariance; "
                                 f"expected {expected}")
        if msgtype not in SUPPORTED_TYPES:
            raise LogFormatError(f"{source}: topic {name}: unsupported type {msgtype}; expected {expected}")
    return sorted(topics, key=natural_key)


def read_bag(path: str | Path, *, topics: Iterable[str] | str | None = None,
             initial_poses: Mapping[str, Pose2D] | None = None) -> RobotLog:
    """Read and validate the robot log recorded in a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path
        A ROS 1 ``.bag`` file; a ROS 2 bag folder (with ``metadata.yaml``); or a ``.db3`` /
        ``.mcap`` file, which stands for its whole bag folder when ``metadata.yaml`` is beside
        it and is read on its own otherwise.
    topics
        Robot topics to read (each of type PoseWithCovarianceStamped or Odometry). ``None``:
        every topic of those types except ``.../ground_truth`` topics.
    initial_poses : mapping, optional
        ``{robot: (x, y, theta)}`` (robot id, topic, namespace or frame; see
        :func:`swarmtopo.logs.read_initial_poses`): the pose of each robot's frame in the map
        frame. They take precedence over the bag's ``/tf_static``.

    Returns
    -------
    RobotLog
        Robots numbered in natural topic order (:func:`natural_key`); ``metadata`` holds ``format``, ``bag``,
        ``topics`` (topic -> robot id), ``msgtypes``, ``t0_ns`` and, when used,
        ``ground_truth`` (robot topic -> ground-truth topic).

    Raises
    ------
    LogFormatError
        For a missing, unreadable or corrupt bag; a requested topic that is missing or of the
        wrong type; a bag with no supported topic; robots in several frames without transforms;
        or a record breaking a log rule (NaN or inf, negative variance, non-PSD covariance, time
        going backwards within a topic). Messages name the bag, the topic and the 0-based message
        index.
    """
    path = Path(path)
    source = str(path)
    wanted = _normalise_topics(topics)
    bag_path, fmt = _resolve(path)
    bag = _read(source, bag_path, fmt, wanted)
    robot_topics = _nonempty_topics(source, bag, wanted is not None)
    cols, where, ns_parts, t0_ns = _robot_columns(robot_topics, bag)
    metadata: dict[str, Any] = {
        "format": fmt,
        "bag": source,
        "topics": {t: i for i, t in enumerate(robot_topics)},
        "msgtypes": {t: bag.found[t] for t in robot_topics},
        "t0_ns": int(t0_ns),
    }
    _place_in_map(source, bag, robot_topics, cols, metadata, initial_poses)
    _attach_truth(source, bag, robot_topics, ns_parts, cols, metadata)

    def locate(i: int) -> str:
        topic, k = where[i]
        return f"topic {topic} message {k}"

    return RobotLog.from_columns(cols, metadata=metadata, source=source, locate=locate)


@dataclass
class _Bag:
    """What was read from a bag: topic types, the robot and ground-truth topics, their messages."""

    found: dict[str, str]
    robot_topics: list[str]
    truth_topics: dict[str, str]
    stamps: dict[str, list[int]] = field(default_factory=dict)
    values: dict[str, list[tuple[float, ...]]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    frames: dict[str, set[str]] = field(default_factory=dict)
    static: dict[str, StaticTransform] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)


def _read(source: str, bag_path: Path, fmt: str, wanted: list[str] | None) -> _Bag:
    """Open the bag, choose the topics and read their messages (the reader is always closed)."""
    try:
        from rosbags.highlevel import AnyReader  # rosbags is heavy, needed for bags only, and optional ([ros])
    except ModuleNotFoundError as err:
        raise LogFormatError(f"{source}: reading a ROS bag needs the rosbags package, which is not installed: "
                             f"pip install 'swarmtopo[ros]'") from err

    with _rosbags_errors(source, "cannot read ROS bag"):
        reader = AnyReader([bag_path], default_typestore=_default_typestore(fmt))
        reader.open()
    try:
        with _rosbags_errors(source, "cannot read ROS bag"):
            conns_by_topic: dict[str, list[Any]] = {}
            for conn in reader.connections:
                conns_by_topic.setdefault(conn.topic, []).append(conn)
        found: dict[str, str] = {}
        for topic, conns in conns_by_topic.items():
            types = sorted({c.msgtype for c in conns})
            found[topic] = types[0] if len(types) == 1 else "mixed types " + "/".join(types)
        robot_topics = _select(source, found, wanted)
        truth_topics = {t: _ground_truth_topic(t) for t in robot_topics}
        truth_topics = {t: g for t, g in truth_topics.items()
                        if g in found and found[g] in GROUND_TRUTH_TYPES and g not in robot_topics}
        bag = _Bag(found, robot_topics, truth_topics)
        if wanted is None:  # robot-like topics that were not read (with --topics, the choice is the user's)
            bag.skipped = {t: f"type {POSE_STAMPED} carries no covariance" for t, m in found.items()
                           if m == POSE_STAMPED and not _is_ground_truth(t)}
        _read_messages(source, reader, conns_by_topic, bag)
    finally:
        with _rosbags_errors(source, "cannot close ROS bag"):
            reader.close()
    return bag


def _read_messages(source: str, reader: Any, conns_by_topic: dict[str, list[Any]], bag: _Bag) -> None:
    """Fill `bag` with the stamps and values of every robot and ground-truth message, in bag order."""
    read_topics = set(bag.robot_topics) | set(bag.truth_topics.values())
    bag.stamps = {t: [] for t in read_topics}
    bag.values = {t: [] for t in read_topics}
    bag.counts = dict.fromkeys(read_topics, 0)
    bag.frames = {t: set() for t in bag.robot_topics}
    tf_conns = [c for c in conns_by_topic.get(TF_STATIC, []) if c.msgtype == TF_MESSAGE]
    connections = [c for t in read_topics for c in conns_by_topic[t]] + tf_conns
    robot_set = set(bag.robot_topics)
    with _rosbags_errors(source, "cannot read ROS bag"):
        for conn, _, raw in reader.messages(connections=connections):
            topic = conn.topic
            if topic == TF_STATIC:
                with _rosbags_errors(source, f"topic {TF_STATIC}: cannot decode {conn.msgtype}"):
                    _read_static(reader.deserialize(raw, conn.msgtype), bag)
                continue
            index = bag.counts[topic]
            bag.counts[topic] = index + 1
            with _rosbags_errors(source, f"topic {topic} message {index}: cannot decode {conn.msgtype}"):
                msg: Any = reader.deserialize(raw, conn.msgtype)
                bag.stamps[topic].append(_stamp_ns(msg))
                if topic in robot_set:
                    pos = msg.pose.pose.position
                    c = msg.pose.covariance
                    bag.values[topic].append((float(pos.x), float(pos.y), float(c[0]), float(c[1]), float(c[7])))
                    bag.frames[topic].add(_frame_name(msg.header.frame_id))
                else:
                    pos = (msg.pose if conn.msgtype == POSE_STAMPED else msg.pose.pose).position
                    bag.values[topic].append((float(pos.x), float(pos.y)))


def _frame_name(frame_id: Any) -> str:
    """A tf frame name: without the leading ``/`` of ROS 1 names."""
    return str(frame_id).lstrip("/")


def _read_static(msg: Any, bag: _Bag) -> None:
    """Add the transforms of one ``/tf_static`` message (child -> parent, x, y, yaw)."""
    for tr in msg.transforms:
        t, q = tr.transform.translation, tr.transform.rotation
        child = _frame_name(tr.child_frame_id)
        bag.static[child] = StaticTransform(_frame_name(tr.header.frame_id), child,
                                            (float(t.x), float(t.y), yaw_of_quaternion(q.x, q.y, q.z, q.w)))


def _place_in_map(source: str, bag: _Bag, robot_topics: list[str], cols: dict[str, np.ndarray],
                  metadata: dict[str, Any], initial_poses: Mapping[str, Pose2D] | None) -> None:
    """Transform each robot's records into the map frame (in place) and record the frames in `metadata`."""
    for topic in robot_topics:
        if len(bag.frames[topic]) > 1:
            raise LogFormatError(f"{source}: topic {topic}: poses in several frames "
                                 f"({', '.join(map(repr, sorted(bag.frames[topic])))}); expected one frame per robot")
    frames = {t: next(iter(bag.frames[t])) for t in robot_topics}
    ids = {t: i for i, t in enumerate(robot_topics)}
    map_frame, moves = resolve_frames(frames, ids, initial_poses=initial_poses, static=bag.static, source=source)
    for topic, pose in moves.items():
        rows = cols["robot"] == ids[topic]
        mean = np.stack([cols["x"][rows], cols["y"][rows]], axis=1)
        cov = np.empty((int(rows.sum()), 2, 2))
        cov[:, 0, 0], cov[:, 1, 1] = cols["var_x"][rows], cols["var_y"][rows]
        cov[:, 0, 1] = cov[:, 1, 0] = cols["cov_xy"][rows]
        mean, cov = transform_records(mean, cov, pose)
        cols["x"][rows], cols["y"][rows] = mean[:, 0], mean[:, 1]
        cols["var_x"][rows], cols["cov_xy"][rows], cols["var_y"][rows] = cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]
    metadata["frames"] = frames
    metadata["map_frame"] = map_frame
    if moves:
        metadata["frame_transforms"] = {t: list(p) for t, p in moves.items()}
    skipped = dict(bag.skipped)
    skipped.update({t: "no messages" for t in bag.robot_topics if not bag.counts.get(t)})
    if skipped:
        metadata["skipped_topics"] = skipped


def _nonempty_topics(source: str, bag: _Bag, requested: bool) -> list[str]:
    """The robot topics with messages; a requested empty topic, or no message at all, is an error."""
    robot_topics, counts = bag.robot_topics, bag.counts
    if requested:
        for topic in robot_topics:
            if not counts[topic]:
                raise LogFormatError(f"{source}: topic {topic}: has no messages; expected at least one")
    if not any(counts[t] for t in robot_topics):
        raise LogFormatError(f"{source}: empty log: robot topic(s) {', '.join(robot_topics)} have no messages")
    return [t for t in robot_topics if counts[t]]


def _robot_columns(robot_topics: list[str], bag: _Bag) -> tuple[dict[str, np.ndarray], list[tuple[str, int]],
                                                                list[np.ndarray], int]:
    """The log columns (time from the earliest stamp), each record's (topic, index), stamps per topic, t0."""
    t0_ns = min(min(bag.stamps[t]) for t in robot_topics)
    where: list[tuple[str, int]] = []
    ns_parts, val_parts, robot_parts = [], [], []
    for robot_id, topic in enumerate(robot_topics):
        n = bag.counts[topic]
        where.extend((topic, k) for k in range(n))
        ns_parts.append(np.array(bag.stamps[topic], dtype=np.int64))
        val_parts.append(np.array(bag.values[topic], dtype=np.float64).reshape(n, 5))
        robot_parts.append(np.full(n, robot_id, dtype=np.int64))
    ns = np.concatenate(ns_parts)
    vals = np.concatenate(val_parts)
    cols: dict[str, np.ndarray] = {
        "robot": np.concatenate(robot_parts),
        "t": (ns - t0_ns) / 1e9,
        "x": vals[:, 0], "y": vals[:, 1], "var_x": vals[:, 2], "cov_xy": vals[:, 3], "var_y": vals[:, 4],
    }
    return cols, where, ns_parts, t0_ns


def _attach_truth(source: str, bag: _Bag, robot_topics: list[str], ns_parts: list[np.ndarray],
                  cols: dict[str, np.ndarray], metadata: dict[str, Any]) -> None:
    """Add ``true_x``/``true_y`` when every robot has ground truth; warn when only some have."""
    truth_topics, counts = bag.truth_topics, bag.counts
    used_truth = {t: truth_topics[t] for t in robot_topics if t in truth_topics and counts[truth_topics[t]]}
    if used_truth and len(used_truth) == len(robot_topics):
        true_xy = [_nearest(source, used_truth[t], bag.stamps[used_truth[t]], bag.values[used_truth[t]], part)
                   for t, part in zip(robot_topics, ns_parts)]
        true_xy_all = np.concatenate(true_xy)
        cols["true_x"], cols["true_y"] = true_xy_all[:, 0], true_xy_all[:, 1]
        metadata["ground_truth"] = used_truth
    elif used_truth:
        missing = [t for t in robot_topics if t not in used_truth]
        # stacklevel 3: the frame that called read_bag, as before read_bag was split into phases
        warnings.warn(f"{source}: ground truth ignored: no {GROUND_TRUTH_NAME} topic for "
                      f"{', '.join(missing)} (true positions need one for every robot)", stacklevel=3)


def _nearest(source: str, topic: str, stamps: list[int], values: list[tuple[float, ...]],
             query: np.ndarray) -> np.ndarray:
    """Ground-truth positions at the stamps nearest to `query` (ties: the earlier stamp)."""
    xy = np.array(values, dtype=np.float64).reshape(-1, 2)
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise LogFormatError(f"{source}: topic {topic} message {k}: ground-truth position {tuple(xy[k])}: "
                             f"expected finite numbers")
    s = np.array(stamps, dtype=np.int64)
    order = np.argsort(s, kind="stable")
    s, xy = s[order], xy[order]
    right = np.clip(np.searchsorted(s, query, side="left"), 0, len(s) - 1)
    left = np.clip(right - 1, 0, len(s) - 1)
    take = np.where(np.abs(query - s[left]) <= np.abs(s[right] - query), left, right)
    return xy[take]
