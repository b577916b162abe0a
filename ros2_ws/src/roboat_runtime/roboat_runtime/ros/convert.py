"""Message <-> array conversions shared by the nodes (planar: x, y, yaw; SI units)."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, Quaternion, Twist, WrenchStamped
from sensor_msgs.msg import JointState

from roboat_runtime.contract import THRUSTER_NAMES
from roboat_runtime.ros.cdr import FixedLayout

# Indices of x, y, yaw in a ROS 6x6 (x y z roll pitch yaw) covariance.
PLANAR_IDX = (0, 1, 5)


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


class ControlMessages:
    """A controller's ``thrusters/command`` and ``wrench`` for its frame, serialised from fixed
    layouts (roboat_runtime.ros.cdr): the bytes of ``thrust_command_msg`` and ``wrench_msg``,
    without building and converting two messages every period (docs/performance.md)."""

    def __init__(self, frame: str) -> None:
        self._command = FixedLayout(thrust_command_msg(0, frame, [0.0] * len(THRUSTER_NAMES)), ("effort",))
        self._wrench = FixedLayout(wrench_msg(0, frame, [0.0, 0.0, 0.0]),
                                   ("wrench.force.x", "wrench.force.y", "wrench.torque.z"))

    def command_data(self, stamp_ns: int, thrusts_n: Iterable[float]) -> bytes:
        return self._command.serialize(stamp_ns, np.asarray(list(thrusts_n), dtype=float))

    def wrench_data(self, stamp_ns: int, wrench: Iterable[float]) -> bytes:
        return self._wrench.serialize(stamp_ns, *(float(v) for v in wrench))


def yaw_to_quaternion(psi: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(psi / 2.0), w=math.cos(psi / 2.0))


def quaternion_to_yaw(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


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


def planar_cov(cov6: Iterable[float]) -> np.ndarray:
    """3x3 (x, y, yaw) block of a ROS 6x6 row-major covariance."""
    full = np.asarray(cov6, dtype=float).reshape(6, 6)
    return full[np.ix_(PLANAR_IDX, PLANAR_IDX)]


def full_cov(cov3: np.ndarray, unobserved_var: float = 1e6) -> list[float]:
    """A ROS 6x6 covariance with the planar block ``cov3`` and z/roll/pitch unobserved."""
    full = np.diag([unobserved_var] * 6)
    full[np.ix_(PLANAR_IDX, PLANAR_IDX)] = cov3
    return full.reshape(-1).tolist()


def quaternion_is_planar_unit(q: Quaternion, tol: float = 1e-3) -> bool:
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    return abs(norm - 1.0) < tol


def all_finite(*values: float | Iterable[float]) -> bool:
    for value in values:
        arr = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(arr)):
            return False
    return True
