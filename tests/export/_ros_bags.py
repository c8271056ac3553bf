"""Writing ROS 2 bags with rosbags for the frame and round-trip tests (helpers, not tests)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

ODOM = "nav_msgs/msg/Odometry"
POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
POSE = "geometry_msgs/msg/PoseStamped"
TF = "tf2_msgs/msg/TFMessage"
TS = get_typestore(Stores.ROS2_HUMBLE)
T0 = 1_700_000_000_000_000_000


def _stamp(ns: int):
    return TS.types["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _header(ns: int, frame: str):
    return TS.types["std_msgs/msg/Header"](stamp=_stamp(ns), frame_id=frame)


def _quat(yaw: float):
    return TS.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def odom_msg(ns: int, frame: str, x: float, y: float, var_x: float, cov_xy: float, var_y: float, msgtype: str = ODOM):
    T = TS.types
    cov = np.zeros(36)
    cov[0], cov[1], cov[6], cov[7] = var_x, cov_xy, cov_xy, var_y
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=_quat(0.0))
    if msgtype == POSE:
        return T[POSE](header=_header(ns, frame), pose=pose)
    pwc = T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov)
    if msgtype == POSE_COV:
        return T[POSE_COV](header=_header(ns, frame), pose=pwc)
    zero = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                                                        covariance=np.zeros(36))
    return T[ODOM](header=_header(ns, frame), child_frame_id="base_link", pose=pwc, twist=twist)


def tf_msg(ns: int, transforms: list[tuple[str, str, float, float, float]]):
    """A TFMessage of (parent, child, x, y, yaw) transforms."""
    T = TS.types
    items = [T["geometry_msgs/msg/TransformStamped"](
        header=_header(ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
                                                   rotation=_quat(yaw)))
        for parent, child, x, y, yaw in transforms]
    return T[TF](transforms=items)


def write_bag(path: Path, topics: dict[str, str], messages: list[tuple[str, object]]) -> Path:
    """A ROS 2 (sqlite3) bag at `path`; `messages` are ``(topic, msg)`` in recording order."""
    with Writer(path, version=9) as writer:
        conns = {t: writer.add_connection(t, m, typestore=TS) for t, m in topics.items()}
        for i, (topic, msg) in enumerate(messages):
            writer.write(conns[topic], T0 + i, TS.serialize_cdr(msg, topics[topic]))
    return path


def odometry_bag(path: Path, log, poses: dict[int, tuple[float, float, float]], *,
                 tf_static: bool = False, msgtype: str = ODOM) -> Path:
    """A bag of `log` (a RobotLog in the map frame) as each robot would log it in its own odometry frame.

    Robot r's records are moved into frame ``robot{r}/odom``, which sits at ``poses[r]`` in the map
    frame (the inverse of the transform swarmtopo applies); robots without a pose stay in ``map``.
    With `tf_static`, a ``/tf_static`` message carries the frames' poses.
    """
    topics = {f"/robot{r}/odom": msgtype for r in np.unique(log.robot)}
    if tf_static:
        topics["/tf_static"] = TF
    msgs: list[tuple[str, object]] = []
    if tf_static:
        msgs.append(("/tf_static", tf_msg(T0, [("map", f"robot{r}/odom", *p) for r, p in poses.items()])))
    for k in np.lexsort((log.robot, log.t)):
        r = int(log.robot[k])
        mean, cov = log.mean[k], log.cov[k]
        frame = "map"
        if r in poses:
            x0, y0, th = poses[r]
            rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            mean = rot.T @ (mean - np.array([x0, y0]))
            cov = rot.T @ cov @ rot
            frame = f"robot{r}/odom"
        ns = T0 + int(round(float(log.t[k]) * 1e9))
        msgs.append((f"/robot{r}/odom", odom_msg(ns, frame, float(mean[0]), float(mean[1]), float(cov[0, 0]),
                                                 float(cov[0, 1]), float(cov[1, 1]), msgtype)))
    return write_bag(path, topics, msgs)
