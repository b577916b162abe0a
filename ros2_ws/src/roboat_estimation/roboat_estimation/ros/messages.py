"""Messages <-> the EKF's arrays: sensor messages in, estimates out.

Covariances are ROS 6x6 row-major (x y z roll pitch yaw); the planar block (x, y, yaw) is what the
filter uses, unobserved axes carry 1e6 (docs/interfaces.md).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import AccelWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu

from roboat_runtime.contract import WORLD_FRAME
from roboat_runtime.ros.convert import (
    full_cov, ns_to_stamp, planar_cov, pose_to_eta, quaternion_is_planar_unit, set_pose, set_twist, stamp_to_ns,
    twist_to_nu,
)
from roboat_estimation.ekf_config import EkfConfig
from roboat_estimation.fusion import Estimate
from roboat_estimation.measurements import (
    InvalidMeasurement, Measurement, imu_measurement, odometry_measurement,
)


def imu_from_msg(msg: Imu, config: EkfConfig) -> Measurement:
    """Gyro z and planar specific force; raises InvalidMeasurement."""
    gyro_cov = msg.angular_velocity_covariance
    accel_cov = np.asarray(msg.linear_acceleration_covariance, dtype=float).reshape(3, 3)
    if config.use_message_covariance and (gyro_cov[0] == -1.0 or accel_cov[0, 0] == -1.0):
        raise InvalidMeasurement("imu covariance: -1 marks the value as not provided")
    return imu_measurement(
        stamp_to_ns(msg.header.stamp), msg.angular_velocity.z,
        np.array([msg.linear_acceleration.x, msg.linear_acceleration.y]),
        float(gyro_cov[8]), accel_cov[0:2, 0:2], config,
    )


def odometry_from_msg(msg: Odometry, config: EkfConfig) -> Measurement:
    """Planar pose in map and body twist; raises InvalidMeasurement."""
    q = msg.pose.pose.orientation
    if not np.all(np.isfinite([q.x, q.y, q.z, q.w])) or not quaternion_is_planar_unit(q):
        raise InvalidMeasurement("odometry orientation: not a finite unit quaternion")
    return odometry_measurement(
        stamp_to_ns(msg.header.stamp), pose_to_eta(msg.pose.pose), twist_to_nu(msg.twist.twist),
        planar_cov(msg.pose.covariance), planar_cov(msg.twist.covariance), config,
    )


def odometry_msg(est: Estimate, child_frame: str) -> Odometry:
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(est.stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = child_frame
    set_pose(msg.pose.pose, est.x[0:3])
    msg.pose.covariance = full_cov(est.P[0:3, 0:3])
    set_twist(msg.twist.twist, est.x[3:6])
    msg.twist.covariance = full_cov(est.P[3:6, 3:6])
    return msg


def accel_msg(est: Estimate, frame: str) -> AccelWithCovarianceStamped:
    """u_dot, v_dot, r_dot: the rates of the body velocity components (not the specific force)."""
    msg = AccelWithCovarianceStamped()
    msg.header.stamp = ns_to_stamp(est.stamp_ns)
    msg.header.frame_id = frame
    accel = msg.accel.accel
    accel.linear.x, accel.linear.y, accel.angular.z = (float(v) for v in est.x[6:9])
    msg.accel.covariance = full_cov(est.P[6:9, 6:9])
    return msg
