"""The follower node over real topics: one command per estimate stamp, only its own namespace's
topics, NaN estimates still answered, and the oracle baseline."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelWithCovarianceStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from roboat_runtime.ros.qos import qos_profile
from roboat_follower.follower_node import FollowerNode
from roboat_runtime.ros.convert import ns_to_stamp, stamp_to_ns

T_NS = 100_000_000
TEAM = {"robots": 3, "structure_length_m": 2.7, "structure_width_m": 0.45}
ALLOWED_GLOBAL = {"/clock", "/parameter_events"}


class Harness:
    """Plays r2's EKF (and the leader's baseline broadcast) and listens to r2's outputs."""

    def __init__(self, ros):
        self.ros = ros
        self.node = ros.node("fake_ekf")
        state = qos_profile("state")
        self.odom = self.node.create_publisher(Odometry, "/r2/ekf/odom", state)
        self.accel = self.node.create_publisher(AccelWithCovarianceStamped, "/r2/ekf/accel", state)
        self.oracle = self.node.create_publisher(WrenchStamped, "/baseline/leader_wrench", state)
        self.commands, self.wrenches = [], []
        self.node.create_subscription(JointState, "/r2/thrusters/command", self.commands.append, qos_profile("command"))
        self.node.create_subscription(WrenchStamped, "/r2/wrench", self.wrenches.append, state)
        # stamps near the node clock (wall time here), on period boundaries
        self.t0 = (self.node.get_clock().now().nanoseconds // T_NS) * T_NS

    def wait_matched(self, follower_subs: int = 2) -> None:
        assert self.ros.spin_until(
            lambda: self.odom.get_subscription_count() >= 1 and self.accel.get_subscription_count() >= 1
            and len(self.node.get_publishers_info_by_topic("/r2/thrusters/command")) >= 1, 10.0)

    def estimate(self, k: int, u_dot: float = 0.2, accel_first: bool = False) -> None:
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = ns_to_stamp(self.t0 + k * T_NS), "map", "r2/base_link"
        odom.twist.twist.linear.x = 0.1
        acc = AccelWithCovarianceStamped()
        acc.header.stamp, acc.header.frame_id = ns_to_stamp(self.t0 + k * T_NS), "r2/base_link"
        acc.accel.accel.linear.x = u_dot
        for pub, msg in ((self.accel, acc), (self.odom, odom)) if accel_first else ((self.odom, odom), (self.accel, acc)):
            pub.publish(msg)


def test_one_command_per_estimate_stamp_exactly_stamped(ros):
    follower = ros.make(FollowerNode, "r2", TEAM)
    h = Harness(ros)
    h.wait_matched()
    for k in range(8):
        h.estimate(k, accel_first=bool(k % 2))
    h.estimate(8, u_dot=math.nan)  # a NaN estimate is answered too (decaying)
    assert ros.spin_until(lambda: len(h.commands) >= 9 and len(h.wrenches) >= 9, 10.0)
    ros.spin_for(0.3)
    assert [stamp_to_ns(c.header.stamp) for c in h.commands] == [h.t0 + k * T_NS for k in range(9)]
    assert [stamp_to_ns(w.header.stamp) for w in h.wrenches] == [h.t0 + k * T_NS for k in range(9)]
    for cmd in h.commands:
        assert list(cmd.name) == ["left", "right", "anterior", "rear"] and cmd.header.frame_id == "r2/base_link"
        assert all(math.isfinite(f) and abs(f) <= 6.0 for f in cmd.effort)
    surge = [w.wrench.force.x for w in h.wrenches]
    assert all(b > a > 0 for a, b in zip(surge[:7], surge[1:8]))  # the law builds up the shared push
    assert surge[8] == pytest.approx(surge[7] * math.exp(-0.1 / 0.5), rel=1e-9)  # then decays on the NaN
    assert follower.rejects.counts["accel"] == 1


def test_watchdog_keeps_decaying_when_estimates_stop_and_diagnostics_say_so(ros):
    ros.make(FollowerNode, "r2", TEAM | {"estimate_timeout_s": 0.3})
    h = Harness(ros)
    diagnostics = []
    h.node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, qos_profile("diagnostics"))
    h.wait_matched()
    h.t0 = (h.node.get_clock().now().nanoseconds // T_NS) * T_NS
    for k in range(5):
        h.estimate(k, u_dot=0.5)
    assert ros.spin_until(lambda: len(h.wrenches) >= 5, 5.0)
    assert ros.spin_until(lambda: len(h.wrenches) >= 10, 5.0)  # nothing more sent: the watchdog commands
    stamps = [stamp_to_ns(w.header.stamp) for w in h.wrenches]
    assert stamps == sorted(set(stamps)) and stamps[5] - stamps[4] > 0.3e9  # one per stamp, after the timeout
    surge = [w.wrench.force.x for w in h.wrenches]
    assert all(b < a for a, b in zip(surge[4:], surge[5:]))
    assert ros.spin_until(lambda: any(
        st.name == "/r2/follower: estimate" and st.level == b"\x02" for d in diagnostics for st in d.status), 3.0)
    law = next(st for d in diagnostics for st in d.status if st.name == "/r2/follower: law")
    keys = {kv.key for kv in law.values}
    assert law.hardware_id == "r2" and {"convergence_time_s", "wrench_x_n", "decay_count"} <= keys


def test_after_the_watchdog_the_follower_commands_the_estimates_that_come_back(ros):
    """Estimates resume stamped a little behind the node clock, as an EKF's are: the periods the
    watchdog already decayed are refused, then the follower commands the new ones and the watchdog
    stops (it used to lock the follower out: every later estimate lagged its last decay's stamp)."""
    ros.make(FollowerNode, "r2", TEAM | {"estimate_timeout_s": 0.3})
    h = Harness(ros)
    h.wait_matched()
    h.t0 = (h.node.get_clock().now().nanoseconds // T_NS) * T_NS
    for k in range(3):
        h.estimate(k)
    assert ros.spin_until(lambda: len(h.wrenches) >= 6, 5.0)  # 3 commanded, then the watchdog's decay
    latency_ns = 50_000_000
    resumed = []
    for _ in range(12):  # the estimates come back, one a period
        now = h.node.get_clock().now().nanoseconds
        k = (now - latency_ns - h.t0) // T_NS
        h.estimate(int(k))
        resumed.append(h.t0 + int(k) * T_NS)
        ros.spin_for(0.1)
    ros.spin_for(0.3)
    stamps = [stamp_to_ns(w.header.stamp) for w in h.wrenches]
    assert stamps == sorted(set(stamps))  # one command per stamp, in order
    commanded = [t for t in resumed if t in stamps]
    assert len(commanded) >= 8, (len(commanded), resumed, stamps)  # all but the first few
    after = [t for t in stamps if resumed[3] < t <= resumed[-1]]
    assert set(after) <= set(resumed)  # no watchdog decay once the estimates are back


def test_subscribes_only_its_own_namespace(ros):
    follower = ros.make(FollowerNode, "r2", TEAM | {"use_sim_time": True})
    subs = {name for name, _ in follower.get_subscriber_names_and_types_by_node("follower", "/r2")}
    assert {"/r2/ekf/odom", "/r2/ekf/accel"} <= subs
    assert all(s.startswith("/r2/") or s in ALLOWED_GLOBAL for s in subs), subs
    pubs = {name for name, _ in follower.get_publisher_names_and_types_by_node("follower", "/r2")}
    assert {"/r2/thrusters/command", "/r2/wrench", "/diagnostics"} <= pubs
    assert all(p.startswith("/r2/") or p in {"/diagnostics", "/rosout", "/parameter_events", "/roboat/publisher_matches"}
               for p in pubs), pubs


def test_oracle_baseline_subscribes_the_leaders_wrench_and_applies_it(ros):
    follower = ros.make(FollowerNode, "r2", TEAM | {"baseline": "oracle", "oracle_grace_s": 0.2})
    subs = {name for name, _ in follower.get_subscriber_names_and_types_by_node("follower", "/r2")}
    assert "/baseline/leader_wrench" in subs
    assert all(s.startswith("/r2/") or s in ALLOWED_GLOBAL | {"/baseline/leader_wrench"} for s in subs), subs
    h = Harness(ros)
    h.wait_matched()
    assert ros.spin_until(lambda: h.oracle.get_subscription_count() >= 1, 10.0)
    for k, wrench in enumerate(([3.0, 1.0, -0.5], [2.0, -1.0, 0.25])):
        h.estimate(k)  # the estimates first: the command waits for the leader's wrench of that stamp
        ros.spin_for(0.1)
        msg = WrenchStamped()
        msg.header.stamp = ns_to_stamp(h.t0 + k * T_NS)
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.torque.z = wrench
        h.oracle.publish(msg)
        assert ros.spin_until(lambda: len(h.wrenches) > k, 5.0)
        got = h.wrenches[k].wrench
        np.testing.assert_allclose([got.force.x, got.force.y, got.torque.z], wrench, atol=1e-9)
    h.estimate(2)  # the leader's wrench of this stamp is lost: after the grace, the newest one is held
    assert ros.spin_until(lambda: len(h.wrenches) > 2, 5.0)
    got = h.wrenches[2].wrench
    np.testing.assert_allclose([got.force.x, got.force.y, got.torque.z], [2.0, -1.0, 0.25], atol=1e-9)
    assert stamp_to_ns(h.wrenches[2].header.stamp) == h.t0 + 2 * T_NS
    assert follower.controller.counts["oracle"] == 3 and follower.matcher.counts["late"] == 1
