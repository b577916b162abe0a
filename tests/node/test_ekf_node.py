"""EKF node over real topics: a player node serves R2's IMU and odometry (simulated data, in the
messages the plant's own SensorMessages builds) and the clock the way the lockstep plant does; the
EKF node in namespace r2 publishes its estimates."""

import math
from dataclasses import replace

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from roboat_model.errors import ConfigError
from roboat_runtime.ros.qos import qos_profile
from roboat_estimation.ekf_node import EkfNode
from roboat_runtime.ros.convert import ns_to_stamp, stamp_to_ns
from roboat_sim.ros.plant_msgs import SensorMessages
from roboat_sim.sensor_models import ImuSample
from roboat_testbed.sensor_data import SimSpec, arrivals, simulate

T = 100_000_000
FRAME = "r2/base_link"


class Player:
    """Publishes what the plant would, and collects what the EKF publishes."""

    def __init__(self, ros, data):
        # the plant's own messages for the one robot the samples hold (row 0)
        self.sensors = SensorMessages((data.spec.robot,), data.spec.noise)
        node = ros.node("player")
        self.imu = node.create_publisher(Imu, "/r2/imu", qos_profile("sensor"))
        self.odom = node.create_publisher(Odometry, "/r2/lidar/odom", qos_profile("sensor"))
        self.clock = node.create_publisher(Clock, "/clock", qos_profile("clock"))
        self.estimates: list[Odometry] = []
        self.accels: list[AccelWithCovarianceStamped] = []
        self.diagnostics: list[DiagnosticArray] = []
        node.create_subscription(Odometry, "/r2/ekf/odom", self.estimates.append, qos_profile("state"))
        node.create_subscription(AccelWithCovarianceStamped, "/r2/ekf/accel", self.accels.append, qos_profile("state"))
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, qos_profile("diagnostics"))
        self.node = node

    def send(self, sample):
        if isinstance(sample, ImuSample):
            self.imu.publish(self.sensors.imu_msg(0, sample))
        else:
            self.odom.publish(self.sensors.odom_msg(0, sample))

    def tick(self, t_ns):
        self.clock.publish(Clock(clock=ns_to_stamp(t_ns)))

    def stamps(self):
        return [stamp_to_ns(m.header.stamp) for m in self.estimates]

    def status(self, concern):
        for array in reversed(self.diagnostics):
            for status in array.status:
                if status.name == f"/r2/ekf: {concern}":
                    return status, {kv.key: kv.value for kv in status.values}
        return None, {}


def test_ekf_node_publishes_at_boundaries_once_both_sensors_reached_them(ros):
    data = simulate(SimSpec(duration_s=3.0, seed=5))
    ekf = ros.make(EkfNode, namespace="r2",
                   params={"use_sim_time": True, "sync_grace_s": 5.0, "diagnostics_rate_hz": 5.0})
    player = Player(ros, data)
    assert ros.spin_until(lambda: player.imu.get_subscription_count() == 1
                          and player.odom.get_subscription_count() == 1
                          and ekf.count_subscribers("/r2/ekf/odom") >= 1
                          and ekf.count_subscribers("/r2/ekf/accel") >= 1, timeout_s=10.0)

    held_k, nan_k, jump_k = 12, 18, 22
    for k, group in enumerate(arrivals(data, T)):
        t_k = k * T
        if k == jump_k:
            group = [replace(s, pose=s.pose + np.array([2.0, 0.0, 0.0])) if not isinstance(s, ImuSample) else s
                     for s in group]
        held = [s for s in group if not isinstance(s, ImuSample)] if k == held_k else []
        for sample in group:
            if sample not in held:
                player.send(sample)
        if k == nan_k:
            bad = replace(group[0], t_ns=t_k - 10_000_000, specific_force=np.array([[math.nan, 0.0]]))
            player.send(bad)
        player.tick(t_k)
        if held:
            # The IMU has reached t_k, the odometry (live) has not: nothing stamped t_k yet.
            ros.spin_for(0.5)
            assert t_k not in player.stamps()
            for sample in held:
                player.send(sample)
        assert ros.spin_until(lambda: t_k in player.stamps(), timeout_s=5.0), f"no estimate at {t_k} ns"

    stamps = player.stamps()
    assert stamps == [k * T for k in range(31)]  # exactly the boundaries, in order, each once
    assert ros.spin_until(lambda: len(player.accels) == 31, timeout_s=5.0)
    assert [stamp_to_ns(m.header.stamp) for m in player.accels] == stamps

    last, accel = player.estimates[-1], player.accels[-1]
    assert last.header.frame_id == "map" and last.child_frame_id == FRAME
    assert accel.header.frame_id == FRAME
    truth = data.truth_state(30 * T)
    assert math.hypot(last.pose.pose.position.x - truth[0], last.pose.pose.position.y - truth[1]) < 0.05
    assert abs(last.twist.twist.linear.x - truth[3]) < 0.1
    assert abs(accel.accel.accel.linear.x - truth[6]) < 0.15  # u_dot, not the specific force
    assert all(math.isfinite(v) for m in player.estimates for v in m.pose.covariance)
    assert last.pose.covariance[14] == 1e6  # z unobserved

    # Diagnostics (node clock = sim time): rejections are counted and reported.
    def reported():
        _, imu = player.status("imu")
        _, odom = player.status("odometry")
        return imu.get("rejected_invalid_count") == "1" and odom.get("rejected_gated_count") == "1"

    ros.spin_for(0.1)
    player.tick(31 * T)
    assert ros.spin_until(reported, timeout_s=5.0)
    status, imu = player.status("imu")
    assert status.hardware_id == "r2" and status.level == b"\x00"
    assert float(imu["rate_hz"]) == pytest.approx(50.0, rel=0.05)
    assert float(imu["age_s"]) <= 0.25
    _, filt = player.status("filter")
    assert filt["initialised"] == "true" and filt["late_publishes_count"] == "0"

    # The node listens to its own robot only (plus /clock for use_sim_time, parameter events).
    def subscriptions():
        return {name for name, _ in player.node.get_subscriber_names_and_types_by_node("ekf", "/r2")}

    assert ros.spin_until(lambda: {"/r2/imu", "/r2/lidar/odom"} <= subscriptions(), timeout_s=5.0)
    assert subscriptions() <= {"/r2/imu", "/r2/lidar/odom", "/clock", "/parameter_events"}


def test_sensor_qos_parameter_matches_a_best_effort_driver(ros):
    ros.make(EkfNode, namespace="r3", params={"sensor_qos": "best_effort"})
    probe = ros.node("probe")

    def reliability():
        infos = probe.get_subscriptions_info_by_topic("/r3/imu")
        return infos[0].qos_profile.reliability if infos else None

    assert ros.spin_until(lambda: reliability() is not None, timeout_s=5.0)
    assert reliability() == ReliabilityPolicy.BEST_EFFORT


def test_a_bad_parameter_fails_with_a_config_error(ros):
    with pytest.raises(ConfigError, match="ekf.odom_timeout_s"):
        ros.make(EkfNode, namespace="r4", params={"odom_timeout_s": 0.05})


def test_a_lockstep_ekf_waits_for_every_live_sensor_and_a_realtime_one_for_its_grace(ros):
    import math

    lockstep = ros.make(EkfNode, namespace="r2", params={"use_sim_time": True, "sync_grace_s": 0.25})
    realtime = ros.make(EkfNode, namespace="r3", params={"use_sim_time": False, "sync_grace_s": 0.25})
    assert lockstep.fusion.grace_s == math.inf and realtime.fusion.grace_s == 0.25
