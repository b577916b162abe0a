"""Trajectory <-> trajectory_msgs/MultiDOFJointTrajectory (one joint, "structure").

Each point: ``transforms[0]`` = pose of the structure's centre of mass in map (z = 0, yaw
quaternion); ``velocities[0]`` = its body twist (u, v, r); ``time_from_start`` from header.stamp.
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from roboat_runtime.contract import WORLD_FRAME
from roboat_model.errors import ConfigError
from roboat_runtime.ros.convert import quaternion_to_yaw, to_sec, to_stamp, yaw_to_quaternion
from roboat_model.trajectory import Trajectory

JOINT = "structure"


def trajectory_to_msg(traj: Trajectory, start_time_s: float = 0.0, dt: float | None = 0.1) -> MultiDOFJointTrajectory:
    if dt:
        traj = traj.resampled(dt)
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = to_stamp(start_time_s)
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = [JOINT]
    for t, eta, nu in zip(traj.t, traj.eta, traj.nu):
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y = float(eta[0]), float(eta[1])
        tf.rotation = yaw_to_quaternion(float(eta[2]))
        tw = Twist()
        tw.linear.x, tw.linear.y, tw.angular.z = float(nu[0]), float(nu[1]), float(nu[2])
        point.transforms = [tf]
        point.velocities = [tw]
        ns = int(round(t * 1e9))
        point.time_from_start = Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        msg.points.append(point)
    return msg


def trajectory_from_msg(msg: MultiDOFJointTrajectory) -> tuple[Trajectory, float]:
    """(trajectory with t from start, start time [s]); ConfigError on malformed messages."""
    if len(msg.points) < 2:
        raise ConfigError("reference", f"needs at least 2 points, got {len(msg.points)}")
    rows = []
    for k, p in enumerate(msg.points):
        if len(p.transforms) < 1 or len(p.velocities) < 1:
            raise ConfigError(f"reference.points[{k}]", "needs one transform and one velocity")
        tf, tw = p.transforms[0], p.velocities[0]
        t = p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
        rows.append([t, tf.translation.x, tf.translation.y, quaternion_to_yaw(tf.rotation),
                     tw.linear.x, tw.linear.y, tw.angular.z])
    data = np.array(rows, dtype=float)
    return Trajectory(data[:, 0], data[:, 1:4], data[:, 4:7]), to_sec(msg.header.stamp)
