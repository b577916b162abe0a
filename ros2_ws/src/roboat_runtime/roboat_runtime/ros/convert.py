"""Message <-> array conversions shared by the nodes (planar: x, y, yaw; SI units)."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, Quaternion, Twist, WrenchStamped
from sensor_msgs.msg import JointState

from roboat_runtime.contract import THRUSTER_NAMES

# Indices of x, y, yaw in a ROS 6x6 (x y z roll pitch yaw) covariance.
PLANAR_IDX = (0, 1, 5)
PLANAR_BLOCK = np.ix_(PLANAR_IDX, PLANAR_IDX)  # the (x, y, yaw) block of a 6x6 covariance
_PLANAR_6 = np.array(PLANAR_IDX)


NS_PER_S = 1_000_000_000


def to_sec(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_to_ns(stamp: Time) -> int:
    """Integer nanoseconds: lockstep period boundaries compare exactly."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(t_ns: int) -> Time:
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def to_stamp(t_sec: float) -> Time:
    return ns_to_stamp(int(round(t_sec * 1e9)))


def thrust_command_msg(stamp_ns: int, frame: str, thrusts_n: Iterable[float]) -> JointState:
    """The contract's thrusters/command: names left, right, anterior, rear; effort [N]."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame
    msg.name = list(THRUSTER_NAMES)
    msg.effort = [float(f) for f in thrusts_n]
    return msg


def wrench_msg(stamp_ns: int, frame: str, wrench: Iterable[float]) -> WrenchStamped:
    """[X, Y, N] in the body frame as the contract's wrench topic."""
    x, y, n = (float(v) for v in wrench)
    msg = WrenchStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.torque.z = x, y, n
    return msg


def yaw_to_quaternion(psi: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(psi / 2.0), w=math.cos(psi / 2.0))


def _yaw(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_to_yaw(q: Quaternion) -> float:
    return _yaw(q.x, q.y, q.z, q.w)


def planar_yaw(quaternion: Iterable[float], tol: float = 1e-3) -> float | None:
    """The yaw of a finite unit quaternion given as [x, y, z, w]; None if it is not one."""
    x, y, z, w = (float(v) for v in quaternion)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or abs(norm - 1.0) >= tol:
        return None
    return _yaw(x, y, z, w)


def pose_to_eta(pose: Pose) -> np.ndarray:
    return np.array([pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)])


def set_pose(pose: Pose, eta: Iterable[float]) -> Pose:
    x, y, psi = (float(v) for v in eta)
    pose.position.x, pose.position.y, pose.position.z = x, y, 0.0
    pose.orientation = yaw_to_quaternion(psi)
    return pose


# The doubles of an Odometry's pose.pose and twist.twist, in the order planar_pose_values and
# planar_twist_values give them (a FixedLayout of an Odometry patches these; roboat_runtime.ros.cdr).
ODOMETRY_POSE_FIELDS = tuple(f"pose.pose.{part}" for part in (
    "position.x", "position.y", "position.z", "orientation.x", "orientation.y", "orientation.z", "orientation.w"))
ODOMETRY_TWIST_FIELDS = tuple(f"twist.twist.{part}" for part in (
    "linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z"))


def planar_pose_values(eta: Iterable[float]) -> tuple[float, ...]:
    """What set_pose writes into a Pose, as ODOMETRY_POSE_FIELDS' values."""
    x, y, psi = (float(v) for v in eta)
    return x, y, 0.0, 0.0, 0.0, math.sin(psi / 2.0), math.cos(psi / 2.0)


def planar_twist_values(nu: Iterable[float]) -> tuple[float, ...]:
    """What set_twist writes into a Twist, as ODOMETRY_TWIST_FIELDS' values."""
    u, v, r = (float(x) for x in nu)
    return u, v, 0.0, 0.0, 0.0, r


def twist_to_nu(twist: Twist) -> np.ndarray:
    return np.array([twist.linear.x, twist.linear.y, twist.angular.z])


def set_twist(twist: Twist, nu: Iterable[float]) -> Twist:
    u, v, r = (float(x) for x in nu)
    twist.linear.x, twist.linear.y, twist.linear.z = u, v, 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, r
    return twist


def planar(six: np.ndarray) -> np.ndarray:
    """[x, y, yaw-axis] of a (linear xyz, angular xyz) 6-vector, e.g. a twist as [u, v, r]."""
    return np.asarray(six)[_PLANAR_6]


def planar_cov(cov6: Iterable[float]) -> np.ndarray:
    """3x3 (x, y, yaw) block of a ROS 6x6 row-major covariance."""
    return np.asarray(cov6, dtype=float).reshape(6, 6)[PLANAR_BLOCK]
