"""Robot logs: the records ``(t, mean, covariance[, true position])`` of every robot.

Two formats carry the same columns:

- **CSV** with the header ``robot,t,x,y,var_x,cov_xy,var_y`` and optional ``true_x,true_y``
  (any column order; extra columns are ignored). Lines starting with ``#`` are comments; a
  first line ``# swarmtopo {json}`` carries the metadata.
- **NPZ** with one array per column plus ``metadata``, a JSON string (domain, parameters, seed,
  version).

:func:`read_log` also reads **ROS bags** (read only; see :func:`read_bag`): a ROS 1 ``.bag``
file, a ROS 2 bag folder (with ``metadata.yaml``), or a ROS 2 ``.db3``/``.mcap`` storage file,
whose topics of type ``geometry_msgs/msg/PoseWithCovarianceStamped`` or
``nav_msgs/msg/Odometry`` are the robots.

:func:`parse_csv` reads the bytes of a CSV log that is not a file (the server's uploads).

The reader validates everything and raises :class:`~swarmtopo.errors.LogFormatError` naming
the file, the line (CSV) or robot and record (NPZ), and the rule broken. Writers are atomic.

**Frames.** Robots that log in their own odometry frames are placed in the map frame by initial
poses (:func:`read_initial_poses`: CSV ``robot,x,y,theta``) or a bag's ``/tf_static``; a bag
whose robots end in several frames without transforms is an error naming them (see
:func:`resolve_frames`).

Private modules: ``_model`` (RobotLog and the validation every format shares), ``_csv``,
``_npz``, ``_rosbag`` (one per format), ``_frames`` (frames and transforms) and ``_files`` (the
choice of format by path).
"""

from ._csv import parse_csv
from ._files import read_log, write_log
from ._frames import MAP_FRAME, Pose2D, StaticTransform, place_robots, read_initial_poses, resolve_frames
from ._model import REQUIRED_COLUMNS, TRUE_COLUMNS, RobotLog
from ._rosbag import GROUND_TRUTH_TYPES, SUPPORTED_TYPES, is_bag_path, read_bag

__all__ = [
    "GROUND_TRUTH_TYPES",
    "MAP_FRAME",
    "Pose2D",
    "REQUIRED_COLUMNS",
    "SUPPORTED_TYPES",
    "TRUE_COLUMNS",
    "RobotLog",
    "StaticTransform",
    "is_bag_path",
    "parse_csv",
    "place_robots",
    "read_bag",
    "read_initial_poses",
    "read_log",
    "resolve_frames",
    "write_log",
]
