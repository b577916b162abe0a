"""Reading the contract's sensor and estimate messages from their bytes (roboat_runtime.ros.wire,
cdr.StampedDoubles): the values equal the message's fields whatever the frames' lengths, bad bytes
are refused, and the consumers read the same quantities as from the message object."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import AccelWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.measurements import InvalidMeasurement
from roboat_estimation.ros.messages import imu_from_wire, odometry_from_wire
from roboat_follower.ros.messages import accel_rate, odom_velocity
from roboat_leader.ros.leader_msgs import odometry_planar
from roboat_runtime.ros import wire
from roboat_runtime.ros.cdr import MalformedMessage, StampedDoubles

READERS = (wire.IMU, wire.ODOMETRY, wire.ACCEL)


def _filled(reader: StampedDoubles, rng: np.random.Generator):
    """A message of the reader's type with every double random and frames of random lengths."""
    msg = reader.msg_class()
    msg.header.stamp.sec = int(rng.integers(0, 2**31))
    msg.header.stamp.nanosec = int(rng.integers(0, 1_000_000_000))
    for path in reader.strings:
        *owners, leaf = path.split(".")
        owner = msg
        for name in owners:
            owner = getattr(owner, name)
        setattr(owner, leaf, "".join(chr(97 + int(c)) for c in rng.integers(0, 26, int(rng.integers(0, 18)))))
    values = rng.normal(size=reader.size) * 10.0 ** rng.integers(-300, 300, reader.size)
    k = 0
    for path in reader.fields:
        *owners, leaf = path.split(".")
        owner = msg
        for name in owners:
            owner = getattr(owner, name)
        current = getattr(owner, leaf)
        if isinstance(current, float):
            setattr(owner, leaf, float(values[k]))
            k += 1
        else:
            setattr(owner, leaf, values[k:k + len(current)])
            k += len(current)
    return msg, values


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.msg_class.__name__)
def test_the_bytes_read_as_the_message_holds_them_for_any_frames_and_values(reader):
    rng = np.random.default_rng(11)
    for _ in range(300):
        msg, values = _filled(reader, rng)
        stamp_ns, frames, read = reader.read(serialize_message(msg))
        assert stamp_ns == msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        assert frames == reader.values(msg)[1]
        assert read.tobytes() == values.tobytes()  # bit for bit, NaN payloads and signed zeros too
        assert reader.values(msg)[2].tobytes() == values.tobytes()


@pytest.mark.parametrize("reader", READERS, ids=lambda r: r.msg_class.__name__)
def test_bytes_that_are_not_the_message_are_refused(reader):
    msg, _ = _filled(reader, np.random.default_rng(2))
    data = serialize_message(msg)
    for bad in (data[:-8], data[:10], b"", data[:2] + b"\0\0" + data[4:12] + b"\xff\xff\xff\x7f"):
        with pytest.raises(MalformedMessage, match="malformed"):
            reader.read(bad)
    unterminated = bytearray(data)
    length = int.from_bytes(data[12:16], "little")
    unterminated[16 + length - 1] = ord("x")  # the frame's NUL overwritten
    with pytest.raises(MalformedMessage, match="NUL"):
        reader.read(bytes(unterminated))


def test_another_encapsulation_is_read_by_rclpy_into_the_same_values():
    msg, values = _filled(wire.ODOMETRY, np.random.default_rng(5))
    data = serialize_message(msg)
    # what a reader gives on the other path (any encapsulation rclpy accepts): the same values
    stamp_ns, frames, read = wire.ODOMETRY._read_any(data)
    assert (stamp_ns, frames, read.tobytes()) == (wire.ODOMETRY.values(msg)[0], wire.ODOMETRY.values(msg)[1],
                                                 values.tobytes())
    with pytest.raises(MalformedMessage):
        wire.ODOMETRY.read(b"\x00\x00" + data[2:20])  # not little-endian CDR, and truncated


def test_a_wrong_field_list_is_refused_when_the_reader_is_made():
    with pytest.raises(ValueError, match="wire form"):
        StampedDoubles(Imu, ("header.frame_id",), ("orientation_covariance", "orientation.x", "orientation.y",
                                                   "orientation.z", "orientation.w", "angular_velocity.x",
                                                   "angular_velocity.y", "angular_velocity.z",
                                                   "angular_velocity_covariance", "linear_acceleration.x",
                                                   "linear_acceleration.y", "linear_acceleration.z",
                                                   "linear_acceleration_covariance"))
    with pytest.raises(ValueError, match="wire form"):
        StampedDoubles(Odometry, ("header.frame_id",), wire.ODOMETRY.fields)  # child_frame_id left out


def _odometry(yaw=0.7, frame="map", child="r2/base_link"):
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = frame, child
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 300_000_000
    msg.pose.pose.position.x, msg.pose.pose.position.y = 1.5, -2.25
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z = 0.3, -0.1, 0.05
    cov = np.diag([1e-4, 2e-4, 1e6, 1e6, 1e6, 3e-4])
    cov[0, 5] = cov[5, 0] = 1e-5
    msg.pose.covariance = cov.reshape(-1)
    msg.twist.covariance = (cov * 2).reshape(-1)
    return msg


def test_the_consumers_read_their_quantities_from_the_bytes():
    config = ekf_config()
    data = serialize_message(_odometry())
    m = odometry_from_wire(wire.ODOMETRY.read(data), config)
    assert m.stamp_ns == 12_300_000_000
    pose, twist = m.blocks
    np.testing.assert_allclose(pose.z, [1.5, -2.25, 0.7], atol=1e-15)
    np.testing.assert_array_equal(pose.cov, [[1e-4, 0, 1e-5], [0, 2e-4, 0], [1e-5, 0, 3e-4]])
    np.testing.assert_array_equal(twist.z, [0.3, -0.1, 0.05])
    np.testing.assert_array_equal(twist.cov, 2 * pose.cov)
    with pytest.raises(InvalidMeasurement, match="unit quaternion"):
        bad = _odometry()
        bad.pose.pose.orientation.w = 2.0
        odometry_from_wire(wire.ODOMETRY.read(serialize_message(bad)), config)

    reading = odom_velocity(data, "r2/base_link")
    assert reading.stamp_ns == 12_300_000_000 and reading.value.tolist() == [0.3, -0.1, 0.05]
    assert odom_velocity(data, "r3/base_link").value is None  # another robot's estimate
    assert odom_velocity(data[:-9], "r2/base_link").stamp_ns is None  # not a message at all

    stamp, eta, nu, problem = odometry_planar(data)
    assert problem == "" and stamp == 12_300_000_000
    np.testing.assert_allclose(eta, [1.5, -2.25, 0.7], atol=1e-15)
    assert odometry_planar(serialize_message(_odometry(frame="odom")))[3] == "frame_id 'odom' is not 'map'"
    assert odometry_planar(b"junk")[0] is None

    imu = Imu()
    imu.header.stamp.sec = 3
    imu.angular_velocity.z, imu.linear_acceleration.x, imu.linear_acceleration.y = 0.02, 0.4, -0.3
    imu.angular_velocity_covariance = [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 4e-4]
    imu.linear_acceleration_covariance = [1e-2, 0, 0, 0, 2e-2, 0, 0, 0, 1e-2]
    block, = imu_from_wire(wire.IMU.read(serialize_message(imu)), ekf_config({"covariance_source": "message"})).blocks
    assert block.z.tolist() == [0.02, 0.4, -0.3]
    np.testing.assert_array_equal(np.diag(block.cov), [4e-4, 1e-2, 2e-2])

    accel = AccelWithCovarianceStamped()
    accel.header.frame_id = "r2/base_link"
    accel.accel.accel.linear.x, accel.accel.accel.linear.y, accel.accel.accel.angular.z = 0.1, 0.2, 0.3
    assert accel_rate(serialize_message(accel), "r2/base_link").value.tolist() == [0.1, 0.2, 0.3]


def test_a_joint_state_reads_as_the_message_holds_it_and_bad_bytes_are_refused():
    from sensor_msgs.msg import JointState

    from roboat_runtime.ros.cdr import read_joint_state

    rng = np.random.default_rng(4)
    for _ in range(300):
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
        msg.header.frame_id = "r" * int(rng.integers(0, 15))
        msg.name = ["n" * int(rng.integers(0, 9)) for _ in range(int(rng.integers(0, 6)))]
        msg.position = rng.normal(size=int(rng.integers(0, 4))).tolist()
        msg.velocity = rng.normal(size=int(rng.integers(0, 4))).tolist()
        msg.effort = rng.normal(size=int(rng.integers(0, 6))).tolist()
        data = serialize_message(msg)
        stamp_ns, frame, names, effort = read_joint_state(data)
        assert stamp_ns == msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        assert (frame, names, effort.tolist()) == (msg.header.frame_id, list(msg.name), list(msg.effort))
        for bad in (data[:len(data) // 2], data[:12], b""):
            with pytest.raises(MalformedMessage):
                read_joint_state(bad)
        assert read_joint_state(data + b"\x7f" * 16)[2] == list(msg.name)  # trailing bytes ignored, as rclpy does


def test_a_clock_message_reads_as_its_time():
    from rosgraph_msgs.msg import Clock

    from roboat_runtime.ros.cdr import clock_ns

    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = 1_797_581_660, 32_600_003
    assert clock_ns(serialize_message(msg)) == 1_797_581_660_032_600_003
    with pytest.raises(MalformedMessage):
        clock_ns(serialize_message(msg)[:9])
