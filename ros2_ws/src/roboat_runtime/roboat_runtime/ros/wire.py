"""The wire forms of the contract's sensor and estimate messages, read from raw CDR bytes.

Each reader (``roboat_runtime.ros.cdr.StampedDoubles``) gives (stamp [ns], frames, doubles); the
slices below name where each quantity sits in the doubles, in the message definitions' order
(``roboat_runtime.ros.convert``'s ``planar``, ``planar_cov`` and ``planar_yaw`` read them).
The nodes subscribe these topics raw and read only what they use (docs/performance.md).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import AccelWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu

from roboat_runtime.ros.cdr import StampedDoubles
from roboat_runtime.ros.convert import ODOMETRY_POSE_FIELDS, ODOMETRY_TWIST_FIELDS

Wire = tuple[int, tuple[str, ...], np.ndarray]  # what a reader gives: stamp [ns], frames, doubles

# sensor_msgs/Imu: header.frame_id, then 37 doubles
IMU = StampedDoubles(Imu, ("header.frame_id",), (
    "orientation.x", "orientation.y", "orientation.z", "orientation.w", "orientation_covariance",
    "angular_velocity.x", "angular_velocity.y", "angular_velocity.z", "angular_velocity_covariance",
    "linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z", "linear_acceleration_covariance",
))
IMU_ANGULAR_VELOCITY = slice(13, 16)
IMU_ANGULAR_VELOCITY_COV = slice(16, 25)
IMU_LINEAR_ACCELERATION = slice(25, 28)
IMU_LINEAR_ACCELERATION_COV = slice(28, 37)

# nav_msgs/Odometry: header.frame_id, child_frame_id, then 85 doubles
ODOMETRY = StampedDoubles(Odometry, ("header.frame_id", "child_frame_id"), (
    *ODOMETRY_POSE_FIELDS, "pose.covariance", *ODOMETRY_TWIST_FIELDS, "twist.covariance",
))
ODOMETRY_POSITION = slice(0, 3)
ODOMETRY_ORIENTATION = slice(3, 7)
ODOMETRY_POSE_COV = slice(7, 43)
ODOMETRY_TWIST = slice(43, 49)  # linear x y z, angular x y z
ODOMETRY_TWIST_COV = slice(49, 85)

# geometry_msgs/AccelWithCovarianceStamped: header.frame_id, then 42 doubles
ACCEL = StampedDoubles(AccelWithCovarianceStamped, ("header.frame_id",), (
    "accel.accel.linear.x", "accel.accel.linear.y", "accel.accel.linear.z",
    "accel.accel.angular.x", "accel.accel.angular.y", "accel.accel.angular.z", "accel.covariance",
))
ACCEL_VALUES = slice(0, 6)
ACCEL_COV = slice(6, 42)
