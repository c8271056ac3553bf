"""``read_log`` and ``write_log``: the format is chosen by the path (CSV, NPZ or a ROS bag)."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path

from .._gate import exists, open_regular
from .._io import json_default
from ..errors import LogFormatError, ParameterError
from ._csv import read_csv, write_csv
from ._frames import Pose2D, place_robots
from ._model import RobotLog
from ._npz import read_npz, write_npz
from ._rosbag import is_bag_path, read_bag

__all__ = ["read_log", "write_log"]


def read_log(path: str | Path, *, topics: Iterable[str] | str | None = None,
             initial_poses: Mapping[str, Pose2D] | None = None) -> RobotLog:
    """Read and validate a robot log: CSV, NPZ or a ROS bag (chosen by the path).

    - ``*.csv`` (or ``*.txt``) and ``*.npz``: the swarmtopo formats.
    - ``*.bag``: a ROS 1 bag; a folder holding ``metadata.yaml``: a ROS 2 bag (sqlite3 or mcap);
      ``*.db3`` / ``*.mcap``: a ROS 2 storage file, standing for its whole bag folder when
      ``metadata.yaml`` is beside it, read on its own otherwise. Each topic of type
      PoseWithCovarianceStamped or Odometry is one robot, numbered in natural topic order; see
      :func:`swarmtopo.logs.read_bag`.

    `topics` (ROS bags only) restricts the robots to these topics; ``None`` takes every topic of
    a supported type. `initial_poses` (:func:`swarmtopo.logs.read_initial_poses`) places each
    robot's own frame in the map frame (see :mod:`swarmtopo.logs._frames`).

    Raises
    ------
    LogFormatError
        For a missing or unreadable file, missing columns, NaN or inf, negative variances, a
        covariance that is not positive semi-definite, time going backwards within a robot, or
        an empty log; for a bag also a corrupt bag, no supported topic, or a requested topic that
        is missing or of the wrong type. The message names the file, the line, robot or topic and
        message, and the rule broken.
    ParameterError
        When `topics` is given for a CSV or NPZ log.
    """
    path = Path(path)
    if not exists(path):
        raise LogFormatError(f"{path}: no such log file")
    suffix = path.suffix.lower()
    if suffix in (".npz", ".csv", ".txt"):
        if topics is not None:
            raise ParameterError(f"{path}: topics apply only to ROS bags, not to a {suffix} log")
        log = read_npz(path) if suffix == ".npz" else read_csv(path)
        return log if not initial_poses else place_robots(log, initial_poses, source=str(path))
    if is_bag_path(path):
        if not path.is_dir():  # a bag file: no FIFO or device (a bag folder's files are the reader's)
            open_regular(path, limit=2**50, what="ROS bag", error=LogFormatError).close()
        return read_bag(path, topics=topics, initial_poses=initial_poses)
    raise LogFormatError(f"{path}: unknown log format {path.suffix!r}; expected .csv, .npz, a ROS 1 .bag, "
                         f"a ROS 2 bag folder (with metadata.yaml) or a ROS 2 .db3/.mcap file")


def write_log(log: RobotLog, path: str | Path) -> Path:
    """Write `log` atomically as CSV or NPZ (by suffix): a temporary file, then rename."""
    path = Path(path)
    suffix = path.suffix.lower()
    meta = json.dumps(log.metadata, sort_keys=True, default=json_default)
    if suffix == ".npz":
        return write_npz(log, path, meta)
    if suffix in (".csv", ".txt"):
        return write_csv(log, path, meta)
    raise LogFormatError(f"{path}: unknown log format {path.suffix!r}; expected .csv or .npz")
