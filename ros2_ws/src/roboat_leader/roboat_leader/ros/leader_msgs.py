"""LeaderCommand -> the predicted path, and ekf/odom -> arrays (planar, SI units); the command and
the wrench are serialised by roboat_runtime.ros.control_messages.ControlMessages."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from roboat_leader.leader_core import LeaderCommand
from roboat_runtime.contract import WORLD_FRAME
from roboat_runtime.ros import wire
from roboat_runtime.ros.cdr import MalformedMessage
from roboat_runtime.ros.convert import ns_to_stamp, planar, planar_yaw, set_pose


def odometry_planar(data: bytes) -> tuple[int | None, np.ndarray, np.ndarray, str]:
    """(stamp [ns], eta, nu, problem) of ekf/odom's bytes: eta = [x, y, psi] in map, nu = [u, v, r]
    in the body frame; problem is "" for a usable estimate, else why it is not (the arrays are
    then NaN; the stamp is None for bytes that are not an Odometry)."""
    nan = np.full(3, np.nan)
    try:
        stamp_ns, (frame, _child), d = wire.ODOMETRY.read(data)
    except MalformedMessage as err:
        return None, nan, nan, str(err)
    if frame not in (WORLD_FRAME, ""):
        return stamp_ns, nan, nan, f"frame_id {frame!r} is not {WORLD_FRAME!r}"
    yaw = planar_yaw(d[wire.ODOMETRY_ORIENTATION])
    if yaw is None:
        return stamp_ns, nan, nan, "orientation is not a unit quaternion"
    position = d[wire.ODOMETRY_POSITION]
    eta, nu = np.array([position[0], position[1], yaw]), planar(d[wire.ODOMETRY_TWIST])
    if not (np.all(np.isfinite(eta)) and np.all(np.isfinite(nu))):
        return stamp_ns, nan, nan, "non-finite pose or twist"
    return stamp_ns, eta, nu, ""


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
