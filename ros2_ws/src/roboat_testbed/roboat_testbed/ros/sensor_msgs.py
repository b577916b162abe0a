"""Simulated samples -> the sensor messages a driver would publish, for the EKF node's tests and
replays of :mod:`roboat_testbed.sensor_data` (ROS side of the testbed)."""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu

from roboat_runtime.contract import WORLD_FRAME
from roboat_runtime.ros.convert import full_cov, ns_to_stamp, set_pose, set_twist
from roboat_testbed.sensor_data import ImuSample, OdomSample


def imu_sample_msg(sample: ImuSample, frame: str) -> Imu:
    msg = Imu()
    msg.header.stamp = ns_to_stamp(sample.stamp_ns)
    msg.header.frame_id = frame
    msg.orientation_covariance[0] = -1.0
    msg.angular_velocity.z = float(sample.yaw_rate)
    msg.angular_velocity_covariance = [1e6, 0.0, 0.0, 0.0, 1e6, 0.0, 0.0, 0.0, float(sample.yaw_rate_var)]
    msg.linear_acceleration.x, msg.linear_acceleration.y = (float(v) for v in sample.accel)
    msg.linear_acceleration.z = 9.80665
    cov = np.diag([0.0, 0.0, 1e6])
    cov[0:2, 0:2] = sample.accel_cov
    msg.linear_acceleration_covariance = cov.reshape(-1).tolist()
    return msg


def odometry_sample_msg(sample: OdomSample, child_frame: str) -> Odometry:
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(sample.stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = child_frame
    set_pose(msg.pose.pose, sample.eta)
    msg.pose.covariance = full_cov(sample.pose_cov)
    set_twist(msg.twist.twist, sample.nu)
    msg.twist.covariance = full_cov(sample.twist_cov)
    return msg
