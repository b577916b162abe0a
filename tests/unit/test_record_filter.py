"""The recorder's filter: no non-finite value and no unauthenticated command reaches the bag."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray, Pose, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterValue
from sensor_msgs.msg import Imu, JointState

from roboat_bringup.ros.record_filter import RecordFilter, doubles_finite, stamped_doubles
from roboat_runtime.ros.control_messages import ControlMessages
from roboat_runtime.ros.convert import thrust_command_msg

KEY = bytes(range(32))
# the recorder's check multiplies NaN by zero on purpose; the module silences numpy's warning for
# the recorder's process, which pytest's own warning filters replace
pytestmark = pytest.mark.filterwarnings("ignore:invalid value encountered in dot:RuntimeWarning")


def fresh(key: bytes | None = KEY) -> RecordFilter:
    return RecordFilter(key, deserialize_message)


def odometry(value: float, index: int) -> Odometry:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "map", "r1/base_link"
    cov = np.zeros(36)
    cov[index % 36] = value
    msg.pose.covariance = cov
    msg.twist.twist.linear.x = 0.25
    return msg


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_double_anywhere_is_rejected_and_counted_per_topic(bad):
    f = fresh()
    rng = np.random.default_rng(7)
    for index in rng.integers(0, 36, 5):
        assert f.reject("/r1/lidar/odom", Odometry, serialize_message(odometry(bad, int(index)))) == "non_finite"
    imu = Imu()
    imu.linear_acceleration.z = bad
    assert f.reject("/r2/imu", Imu, serialize_message(imu)) == "non_finite"
    poses = PoseArray(poses=[Pose(), Pose()])
    poses.poses[1].orientation.w = bad
    assert f.reject("/sim/modules/poses", PoseArray, serialize_message(poses)) == "non_finite"
    assert f.summary()["non_finite"] == {"/r1/lidar/odom": 5, "/r2/imu": 1, "/sim/modules/poses": 1}
    assert f.total == 7


def test_the_busy_types_are_read_from_their_bytes_and_the_rest_field_by_field():
    assert stamped_doubles(Odometry).size == 85 and stamped_doubles(Imu).size == 37
    assert stamped_doubles(WrenchStamped).size == 6
    assert stamped_doubles(JointState) is None and stamped_doubles(PoseArray) is None
    f = fresh()
    assert f.reject("/r1/lidar/odom", Odometry, serialize_message(odometry(1e300, 3))) is None
    # an int64 of -1 has every exponent bit set: not a double, not refused
    event = ParameterEvent(node="/x", changed_parameters=[
        Parameter(name="p", value=ParameterValue(type=2, integer_value=-1))])
    assert f.reject("/parameter_events", ParameterEvent, serialize_message(event)) is None
    event.changed_parameters[0].value.double_value = math.nan
    assert f.reject("/parameter_events", ParameterEvent, serialize_message(event)) == "non_finite"
    assert f.reject("/r1/lidar/odom", Odometry, serialize_message(odometry(0.0, 0))[:100]) == "malformed"
    f.counts["malformed"].clear()
    f.counts["non_finite"].clear()
    # no float field at all: not even looked at
    diag = DiagnosticArray(status=[DiagnosticStatus(name="a", values=[KeyValue(key="v", value="nan")])])
    assert f.reject("/diagnostics", DiagnosticArray, serialize_message(diag)) is None
    assert f.total == 0


def test_commands_must_carry_the_runs_tag_for_their_own_robot():
    f = fresh()
    good = ControlMessages("r2/base_link", key=KEY).command_data(300_000_000, [1.0, 2.0, 3.0, 4.0])
    assert f.reject("/r2/thrusters/command", JointState, good) is None
    assert f.reject("/r3/thrusters/command", JointState, good) == "unauthenticated", "r2's command on r3's topic"
    forged = serialize_message(thrust_command_msg(300_000_000, "r2/base_link", [1e6, 1e6, 0.0, 0.0]))
    assert f.reject("/r2/thrusters/command", JointState, forged) == "unauthenticated"
    other = ControlMessages("r2/base_link", key=bytes(32)).command_data(300_000_000, [1.0, 2.0, 3.0, 4.0])
    assert f.reject("/r2/thrusters/command", JointState, other) == "unauthenticated"
    assert f.summary()["unauthenticated"] == {"/r2/thrusters/command": 2, "/r3/thrusters/command": 1}
    # a NaN command is non-finite whoever sent it (as the plant counts it: values before the tag)
    nan = serialize_message(thrust_command_msg(300_000_000, "r2/base_link", [math.nan, 1.0, 1.0, 1.0]))
    assert f.reject("/r2/thrusters/command", JointState, nan) == "non_finite"
    # the applied thrust is not a command: only its values are checked
    applied = serialize_message(JointState(name=["r1/left"], effort=[math.nan]))
    assert f.reject("/sim/thrusters/applied", JointState, applied) == "non_finite"
    wrench = WrenchStamped()
    assert f.reject("/r2/wrench", WrenchStamped, serialize_message(wrench)) is None


def test_without_a_key_commands_are_not_checked_but_their_values_are():
    f = fresh(None)
    bare = serialize_message(thrust_command_msg(0, "r2/base_link", [1.0, 2.0, 3.0, 4.0]))
    assert f.reject("/r2/thrusters/command", JointState, bare) is None
    nan = serialize_message(thrust_command_msg(0, "r2/base_link", [math.nan, 2.0, 3.0, 4.0]))
    assert f.reject("/r2/thrusters/command", JointState, nan) == "non_finite"


def test_the_doubles_check_finds_every_non_finite_value_and_passes_huge_finite_ones():
    values = np.full(85, 1e308)  # a sum would overflow to inf; the dot product with zeros does not
    assert doubles_finite(values) and doubles_finite(np.zeros(0))
    for bad in (math.nan, math.inf, -math.inf):
        for index in (0, 42, 84):
            spoiled = values.copy()
            spoiled[index] = bad
            assert not doubles_finite(spoiled), (bad, index)
