"""Messages serialised once and patched per sample (roboat_runtime.ros.cdr): the bytes the plant,
the EKF and the controllers publish read, with rclpy and with an independent reader, as the same
filled message."""

import functools
import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from geometry_msgs.msg import AccelWithCovarianceStamped, WrenchStamped
from sensor_msgs.msg import Imu, JointState

from roboat_estimation.fusion import Estimate
from roboat_estimation.ros.messages import EstimateMessages, accel_msg, odometry_msg
from roboat_runtime.ros.cdr import FixedLayout
from roboat_runtime.ros.convert import set_pose, set_twist
from roboat_sim.noise import NOISE_PRESETS
from roboat_sim.ros.plant_msgs import SensorMessages
from roboat_sim.sensor_models import ImuSample, OdomSample


@functools.cache
def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _strict_read(data: bytes, msg_type: str):
    """rosbags' reader, independent of rclpy, refuses bytes past the message's end (which
    rclpy's serialize_message returns for some types). Messages are compared as messages, not
    as bytes: serialize_message leaves the CDR padding bytes uninitialised."""
    return _typestore().deserialize_cdr(data, msg_type)


def _stamps(rng, n):
    # 0, a second boundary, odd nanoseconds and the int32 seconds' range
    return [0, 1_000_000_000, 999_999_999, 2**31 * 1_000_000_000 - 1] + [int(v) for v in rng.integers(0, 2**52, n)]


def test_patched_bytes_are_the_filled_message_for_any_values():
    rng = np.random.default_rng(3)
    template = Odometry()
    template.header.frame_id, template.child_frame_id = "map", "r17/base_link"
    template.twist.covariance = list(rng.normal(size=36))
    fields = ("pose.pose.position.x", "pose.pose.orientation.w", "pose.covariance", "twist.twist.angular.z")
    layout = FixedLayout(template, fields)
    for stamp in _stamps(rng, 200):
        x, w, r = (float(v) for v in rng.normal(size=3) * 10.0 ** rng.integers(-300, 300, 3))
        cov = rng.normal(size=36)
        msg = Odometry()
        msg.header.frame_id, msg.child_frame_id = "map", "r17/base_link"
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.pose.pose.position.x, msg.pose.pose.orientation.w, msg.pose.covariance = x, w, cov
        msg.twist.covariance, msg.twist.twist.angular.z = template.twist.covariance, r
        data = layout.serialize(stamp, x, w, cov, r)
        assert deserialize_message(data, Odometry) == msg and len(data) == len(serialize_message(msg))
        assert _strict_read(data, "nav_msgs/msg/Odometry").pose.pose.position.x == x
    for special in (math.inf, -math.inf, 0.0, -0.0):
        data = layout.serialize(5, special, 1.0, np.zeros(36), 0.0)
        assert math.copysign(1, deserialize_message(data, Odometry).pose.pose.position.x) == math.copysign(1, special)
    with pytest.raises(ValueError):
        layout.serialize(5, 1.0, 1.0, np.zeros(35), 0.0)


def test_a_field_must_exist_and_an_arrays_length_is_checked():
    msg = JointState()
    msg.name, msg.effort = ["left", "right"], [1.0, 2.0]
    with pytest.raises(AttributeError):
        FixedLayout(msg, ("no_such_field",))
    layout = FixedLayout(msg, ("effort",))
    filled = JointState()
    filled.name, filled.effort = ["left", "right"], [3.0, 4.0]
    filled.header.stamp.nanosec = 7
    assert deserialize_message(layout.serialize(7, [3.0, 4.0]), JointState) == filled
    assert _strict_read(layout.serialize(7, [3.0, 4.0]), "sensor_msgs/msg/JointState").effort.tolist() == [3.0, 4.0]
    with pytest.raises(ValueError):
        layout.serialize(7, [3.0, 4.0, 5.0])  # a longer sequence changes the layout


def test_the_plants_sensor_bytes_are_its_sensor_messages_serialised():
    rng = np.random.default_rng(5)
    messages = SensorMessages(4, NOISE_PRESETS["paper"])
    for stamp in _stamps(rng, 50):
        imu = ImuSample(stamp, rng.normal(size=4), rng.normal(size=(4, 2)))
        odom = OdomSample(stamp, rng.normal(size=(4, 3)) * 50, rng.normal(size=(4, 3)))
        for i in range(4):
            assert deserialize_message(messages.imu_data(i, imu), Imu) == messages.imu_msg(i, imu)
            assert deserialize_message(messages.odom_data(i, odom), Odometry) == messages.odom_msg(i, odom)
        _strict_read(messages.imu_data(3, imu), "sensor_msgs/msg/Imu")
        _strict_read(messages.odom_data(3, odom), "nav_msgs/msg/Odometry")
    assert deserialize_message(messages.imu_data(2, imu), Imu).header.frame_id == "r3/base_link"


def test_the_ekfs_estimate_bytes_are_its_estimate_messages_serialised():
    rng = np.random.default_rng(7)
    messages = EstimateMessages("r5/base_link")
    for stamp in _stamps(rng, 100):
        a = rng.normal(size=(9, 9))
        est = Estimate(stamp, rng.normal(size=9) * 20, a @ a.T)
        assert deserialize_message(messages.odometry_data(est), Odometry) == odometry_msg(est, "r5/base_link")
        assert (deserialize_message(messages.acceleration_data(est), AccelWithCovarianceStamped)
                == accel_msg(est, "r5/base_link"))
        _strict_read(messages.odometry_data(est), "nav_msgs/msg/Odometry")
        _strict_read(messages.acceleration_data(est), "geometry_msgs/msg/AccelWithCovarianceStamped")
        # the reused messages hold this estimate, not a previous one's
        assert messages.odometry(est) == odometry_msg(est, "r5/base_link")
    back = deserialize_message(messages.odometry_data(est), Odometry)
    assert back.pose.covariance.reshape(6, 6)[np.ix_((0, 1, 5), (0, 1, 5))] == pytest.approx(est.P[0:3, 0:3])
    assert back.pose.covariance[14] == 1e6 and back.child_frame_id == "r5/base_link"


def test_the_odometry_values_are_what_set_pose_and_set_twist_write():
    from roboat_runtime.ros.convert import planar_pose_values, planar_twist_values

    msg = Odometry()
    set_pose(msg.pose.pose, (1.0, -2.0, 2.5))
    set_twist(msg.twist.twist, (0.3, -0.1, 0.05))
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    assert planar_pose_values((1.0, -2.0, 2.5)) == (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    assert planar_twist_values((0.3, -0.1, 0.05)) == (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y,
                                                      t.angular.z)


def test_the_controllers_command_and_wrench_bytes_are_the_messages_to_an_independent_reader():
    from roboat_runtime.ros.control_messages import ControlMessages
    from roboat_runtime.ros.convert import thrust_command_msg, wrench_msg

    rng = np.random.default_rng(8)
    messages = ControlMessages("r12/base_link")
    for stamp in _stamps(rng, 100):
        thrusts = rng.normal(size=4) * 10.0 ** rng.integers(-300, 300, 4)
        wrench = rng.normal(size=3) * 10.0 ** rng.integers(-300, 300, 3)
        command = messages.command_data(stamp, thrusts)
        assert deserialize_message(command, JointState) == thrust_command_msg(stamp, "r12/base_link", thrusts)
        read = _strict_read(command, "sensor_msgs/msg/JointState")
        assert read.name == ["left", "right", "anterior", "rear"] and read.effort.tobytes() == thrusts.tobytes()
        assert (read.header.stamp.sec, read.header.stamp.nanosec) == divmod(stamp, 1_000_000_000)
        data = messages.wrench_data(stamp, wrench)
        assert deserialize_message(data, WrenchStamped) == wrench_msg(stamp, "r12/base_link", wrench)
        read = _strict_read(data, "geometry_msgs/msg/WrenchStamped")
        assert [read.wrench.force.x, read.wrench.force.y, read.wrench.torque.z] == wrench.tolist()
    with pytest.raises(ValueError):
        messages.command_data(0, [1.0, 2.0, 3.0])  # a thruster missing
