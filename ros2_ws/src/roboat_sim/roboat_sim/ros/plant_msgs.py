"""Plant core outputs -> contract messages.

Sensor messages are built once per robot (frames, covariances, constant fields) and only their
stamp and measured values change per sample: publishing serialises the message at once, so reusing
it is safe, and it keeps the 65-robot plant's per-sample cost to a few field writes.
"""

from __future__ import annotations

from geometry_msgs.msg import AccelStamped, Pose, PoseArray, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from roboat_runtime.contract import STRUCTURE_FRAME, THRUSTER_NAMES, WORLD_FRAME, base_frame
from roboat_model.layout import robot_namespace
from roboat_runtime.ros.cdr import FixedLayout
from roboat_runtime.ros.convert import (
    ODOMETRY_POSE_FIELDS, ODOMETRY_TWIST_FIELDS, ns_to_stamp, planar_pose_values, planar_twist_values, set_pose,
    set_twist,
)

from roboat_sim import noise as noise_cov
from roboat_sim.noise import NoiseSpec
from roboat_sim.plant_core import AppliedThrust, Truth
from roboat_sim.sensor_models import ImuSample, OdomSample

STANDARD_GRAVITY = 9.80665  # [m/s^2] the accelerometer's z reads +g at rest (REP-145)


IMU_FIELDS = ("angular_velocity.z", "linear_acceleration.x", "linear_acceleration.y")
ODOM_FIELDS = ODOMETRY_POSE_FIELDS + ODOMETRY_TWIST_FIELDS


class SensorMessages:
    """One reusable Imu and Odometry message per robot: robots 1..N, or the ``robots`` listed
    (index i of the messages is the i-th robot served, row i of the samples). ``imu_data`` and
    ``odom_data`` give the same messages serialised, from a FixedLayout per robot: what the plant
    publishes (rclpy's conversion and serialisation were most of its publish cost)."""

    def __init__(self, robots: int | tuple[int, ...], spec: NoiseSpec) -> None:
        served = range(1, robots + 1) if isinstance(robots, int) else robots
        self.imu = [self._imu_template(k, spec) for k in served]
        self.odom = [self._odom_template(k, spec) for k in served]
        self._imu_layouts = [FixedLayout(msg, IMU_FIELDS) for msg in self.imu]
        self._odom_layouts = [FixedLayout(msg, ODOM_FIELDS) for msg in self.odom]

    @staticmethod
    def _imu_template(k: int, spec: NoiseSpec) -> Imu:
        msg = Imu()
        msg.header.frame_id = base_frame(k)
        msg.orientation_covariance = [-1.0] + [0.0] * 8  # no orientation (REP-145)
        msg.angular_velocity_covariance = noise_cov.imu_angular_velocity_covariance(spec)
        msg.linear_acceleration_covariance = noise_cov.imu_linear_acceleration_covariance(spec)
        msg.linear_acceleration.z = STANDARD_GRAVITY
        return msg

    @staticmethod
    def _odom_template(k: int, spec: NoiseSpec) -> Odometry:
        msg = Odometry()
        msg.header.frame_id = WORLD_FRAME
        msg.child_frame_id = base_frame(k)
        msg.pose.covariance = noise_cov.odom_pose_covariance(spec)
        msg.twist.covariance = noise_cov.odom_twist_covariance(spec)
        return msg

    def imu_msg(self, i: int, sample: ImuSample) -> Imu:
        msg = self.imu[i]
        msg.header.stamp = ns_to_stamp(sample.t_ns)
        msg.angular_velocity.z = float(sample.yaw_rate[i])
        msg.linear_acceleration.x = float(sample.specific_force[i, 0])
        msg.linear_acceleration.y = float(sample.specific_force[i, 1])
        return msg

    def odom_msg(self, i: int, sample: OdomSample) -> Odometry:
        msg = self.odom[i]
        msg.header.stamp = ns_to_stamp(sample.t_ns)
        set_pose(msg.pose.pose, sample.pose[i])
        set_twist(msg.twist.twist, sample.twist[i])
        return msg

    def imu_data(self, i: int, sample: ImuSample) -> bytes:
        """``imu_msg(i, sample)`` serialised."""
        return self._imu_layouts[i].serialize(
            sample.t_ns, float(sample.yaw_rate[i]), float(sample.specific_force[i, 0]),
            float(sample.specific_force[i, 1]),
        )

    def odom_data(self, i: int, sample: OdomSample) -> bytes:
        """``odom_msg(i, sample)`` serialised."""
        return self._odom_layouts[i].serialize(
            sample.t_ns, *planar_pose_values(sample.pose[i]), *planar_twist_values(sample.twist[i]))


def structure_odom(truth: Truth) -> Odometry:
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(truth.t_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = STRUCTURE_FRAME
    set_pose(msg.pose.pose, truth.eta)
    set_twist(msg.twist.twist, truth.nu)
    return msg


def structure_accel(truth: Truth) -> AccelStamped:
    msg = AccelStamped()
    msg.header.stamp = ns_to_stamp(truth.t_ns)
    msg.header.frame_id = STRUCTURE_FRAME
    msg.accel.linear.x, msg.accel.linear.y = float(truth.nu_dot[0]), float(truth.nu_dot[1])
    msg.accel.angular.z = float(truth.nu_dot[2])
    return msg


def module_poses(truth: Truth) -> PoseArray:
    msg = PoseArray()
    msg.header.stamp = ns_to_stamp(truth.t_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.poses = [set_pose(Pose(), row) for row in truth.module_poses]
    return msg


def applied_thrust_names(robots: int) -> list[str]:
    return [f"{robot_namespace(k)}/{name}" for k in range(1, robots + 1) for name in THRUSTER_NAMES]


def applied_thrust(applied: AppliedThrust, names: list[str]) -> JointState:
    msg = JointState()
    msg.header.stamp = ns_to_stamp(applied.t_ns)
    msg.name = names
    msg.effort = applied.efforts.reshape(-1).tolist()
    return msg


def environment_wrench(t_ns: int, tau) -> WrenchStamped:
    """Fossen's tau_env [X, Y, N] in the structure's body axes."""
    msg = WrenchStamped()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = STRUCTURE_FRAME
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.torque.z = (float(v) for v in tau)
    return msg


def map_vector(t_ns: int, xy) -> Vector3Stamped:
    """A horizontal velocity [v_x, v_y] in map (the current, the wind)."""
    msg = Vector3Stamped()
    msg.header.stamp = ns_to_stamp(t_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.vector.x, msg.vector.y = float(xy[0]), float(xy[1])
    return msg


def clock(t_ns: int) -> Clock:
    return Clock(clock=ns_to_stamp(t_ns))
