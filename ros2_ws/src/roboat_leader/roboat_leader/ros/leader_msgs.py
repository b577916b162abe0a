"""LeaderCommand -> messages, and ekf/odom -> arrays (planar, SI units)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState

from roboat_leader.leader_core import LeaderCommand
from roboat_runtime.contract import WORLD_FRAME
from roboat_runtime.ros.convert import (
    ns_to_stamp, pose_to_eta, quaternion_is_planar_unit, set_pose, thrust_command_msg, twist_to_nu, wrench_msg,
)


def odometry_planar(msg: Odometry) -> tuple[np.ndarray, np.ndarray, str]:
    """(eta, nu, problem): eta = [x, y, psi] in map, nu = [u, v, r] in the body frame; problem is
    "" for a usable estimate, else why it is not (the arrays are then NaN)."""
    nan = np.full(3, np.nan)
    if msg.header.frame_id not in (WORLD_FRAME, ""):
        return nan, nan, f"frame_id {msg.header.frame_id!r} is not {WORLD_FRAME!r}"
    if not quaternion_is_planar_unit(msg.pose.pose.orientation):
        return nan, nan, "orientation is not a unit quaternion"
    eta, nu = pose_to_eta(msg.pose.pose), twist_to_nu(msg.twist.twist)
    if not (np.all(np.isfinite(eta)) and np.all(np.isfinite(nu))):
        return nan, nan, "non-finite pose or twist"
    return eta, nu, ""


def thrust_command(cmd: LeaderCommand, frame: str) -> JointState:
    return thrust_command_msg(cmd.stamp_ns, frame, cmd.thrusts_n)


def wrench(cmd: LeaderCommand, frame: str) -> WrenchStamped:
    return wrench_msg(cmd.stamp_ns, frame, cmd.wrench)


def predicted_path(cmd: LeaderCommand, period_ns: int) -> Path:
    """The plan's centre-of-mass poses, stamped t_k + j T (empty on hold)."""
    msg = Path()
    msg.header.stamp = ns_to_stamp(cmd.stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    poses = []
    for j, eta in enumerate(cmd.path):
        pose = PoseStamped()
        pose.header.stamp = ns_to_stamp(cmd.stamp_ns + j * period_ns)
        pose.header.frame_id = WORLD_FRAME
        set_pose(pose.pose, eta)
        poses.append(pose)
    msg.poses = poses
    return msg
