"""Messages <-> the EKF's arrays: sensor messages in, estimates out.

Covariances are ROS 6x6 row-major (x y z roll pitch yaw); the planar block (x, y, yaw) is what the
filter uses, unobserved axes carry 1e6 (docs/interfaces.md).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import AccelWithCovarianceStamped
from nav_msgs.msg import Odometry

from roboat_runtime.contract import WORLD_FRAME
from roboat_runtime.ros import wire
from roboat_runtime.ros.cdr import FixedLayout
from roboat_runtime.ros.convert import (
    NS_PER_S, ODOMETRY_POSE_FIELDS, ODOMETRY_TWIST_FIELDS, PLANAR_BLOCK, planar, planar_cov, planar_pose_values,
    planar_twist_values, planar_yaw, set_pose, set_twist,
)
from roboat_estimation.ekf_config import EkfConfig
from roboat_estimation.fusion import Estimate
from roboat_estimation.measurements import (
    InvalidMeasurement, Measurement, imu_measurement, odometry_measurement,
)

UNOBSERVED_VAR = 1e6  # the variance of z, roll and pitch, which the planar filter does not observe


def imu_from_wire(read: wire.Wire, config: EkfConfig) -> Measurement:
    """Gyro z and planar specific force of an Imu read by ``wire.IMU``; raises InvalidMeasurement."""
    stamp_ns, _frames, d = read
    gyro_cov = d[wire.IMU_ANGULAR_VELOCITY_COV]
    accel_cov = d[wire.IMU_LINEAR_ACCELERATION_COV].reshape(3, 3)
    if config.use_message_covariance and (gyro_cov[0] == -1.0 or accel_cov[0, 0] == -1.0):
        raise InvalidMeasurement("imu covariance: -1 marks the value as not provided")
    accel = d[wire.IMU_LINEAR_ACCELERATION]
    return imu_measurement(
        stamp_ns, d[wire.IMU_ANGULAR_VELOCITY][2], accel[0:2], float(gyro_cov[8]), accel_cov[0:2, 0:2], config,
    )


def odometry_from_wire(read: wire.Wire, config: EkfConfig) -> Measurement:
    """Planar pose in map and body twist of an Odometry read by ``wire.ODOMETRY``; raises
    InvalidMeasurement."""
    stamp_ns, _frames, d = read
    yaw = planar_yaw(d[wire.ODOMETRY_ORIENTATION])
    if yaw is None:
        raise InvalidMeasurement("odometry orientation: not a finite unit quaternion")
    position = d[wire.ODOMETRY_POSITION]
    return odometry_measurement(
        stamp_ns, np.array([position[0], position[1], yaw]), planar(d[wire.ODOMETRY_TWIST]),
        planar_cov(d[wire.ODOMETRY_POSE_COV]), planar_cov(d[wire.ODOMETRY_TWIST_COV]), config,
    )


class EstimateMessages:
    """One reusable ``ekf/odom`` and ``ekf/accel`` message per node: the frames and the unobserved
    axes' covariance are set once, each estimate refills the stamp, the values and the planar
    blocks. Publishing serialises a message at once, so refilling it afterwards is safe.
    ``odometry_data`` and ``acceleration_data`` give the same messages serialised, from a
    FixedLayout: what the node publishes (building and serialising the two messages was most of
    the EKF node's publishing cost, docs/performance.md)."""

    def __init__(self, child_frame: str) -> None:
        self.odom = Odometry()
        self.odom.header.frame_id = WORLD_FRAME
        self.odom.child_frame_id = child_frame
        self.accel = AccelWithCovarianceStamped()
        self.accel.header.frame_id = child_frame
        self._covariance = np.diag([UNOBSERVED_VAR] * 6)  # refilled in place, copied by the setters
        for owner in (self.odom.pose, self.odom.twist, self.accel.accel):
            owner.covariance = self._covariance.reshape(-1)
        self._odom_layout = FixedLayout(
            self.odom, ODOMETRY_POSE_FIELDS + ("pose.covariance",) + ODOMETRY_TWIST_FIELDS + ("twist.covariance",))
        self._accel_layout = FixedLayout(
            self.accel, ("accel.accel.linear.x", "accel.accel.linear.y", "accel.accel.angular.z", "accel.covariance"))

    def _full_cov(self, cov3: np.ndarray) -> np.ndarray:
        self._covariance[PLANAR_BLOCK] = cov3
        return self._covariance.reshape(-1)

    def odometry(self, est: Estimate) -> Odometry:
        msg = self.odom
        stamp = msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(est.stamp_ns, NS_PER_S)
        set_pose(msg.pose.pose, est.x[0:3])
        msg.pose.covariance = self._full_cov(est.P[0:3, 0:3])
        set_twist(msg.twist.twist, est.x[3:6])
        msg.twist.covariance = self._full_cov(est.P[3:6, 3:6])
        return msg

    def odometry_data(self, est: Estimate) -> bytes:
        """``odometry(est)`` serialised."""
        self._full_cov(est.P[0:3, 0:3])
        pose_cov = self._covariance.reshape(-1).copy()
        return self._odom_layout.serialize(
            est.stamp_ns, *planar_pose_values(est.x[0:3]), pose_cov, *planar_twist_values(est.x[3:6]),
            self._full_cov(est.P[3:6, 3:6]),
        )

    def acceleration_data(self, est: Estimate) -> bytes:
        """``acceleration(est)`` serialised."""
        rates = (float(v) for v in est.x[6:9])
        return self._accel_layout.serialize(est.stamp_ns, *rates, self._full_cov(est.P[6:9, 6:9]))

    def acceleration(self, est: Estimate) -> AccelWithCovarianceStamped:
        """u_dot, v_dot, r_dot: the rates of the body velocity components (not the specific force)."""
        msg = self.accel
        stamp = msg.header.stamp
        stamp.sec, stamp.nanosec = divmod(est.stamp_ns, NS_PER_S)
        accel = msg.accel.accel
        accel.linear.x, accel.linear.y, accel.angular.z = (float(v) for v in est.x[6:9])
        msg.accel.covariance = self._full_cov(est.P[6:9, 6:9])
        return msg


def odometry_msg(est: Estimate, child_frame: str) -> Odometry:
    """A new ``ekf/odom`` message (EstimateMessages refills one per node)."""
    return EstimateMessages(child_frame).odometry(est)


def accel_msg(est: Estimate, frame: str) -> AccelWithCovarianceStamped:
    """A new ``ekf/accel`` message: u_dot, v_dot, r_dot (EstimateMessages refills one per node)."""
    return EstimateMessages(frame).acceleration(est)
