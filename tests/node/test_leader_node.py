"""The leader node on real topics (in-process, the ``ros`` fixture), lockstep-style: the test plays
plant and EKF, publishing /clock and /r1/ekf/odom for period t_k only after the command for t_(k-1)
arrived."""

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from roboat_leader.leader_node import LeaderNode
from roboat_runtime.ros.convert import set_pose, set_twist
from roboat_runtime.ros.qos import qos_profile
from roboat_runtime.ros.trajectory_msg import trajectory_to_msg
from roboat_model.trajectory import TrajectoryBuilder
from roboat_model.trajectory_io import save_csv

PERIOD_NS = 100_000_000
TRAJ = TrajectoryBuilder().hold(0.5).move(2.0, 1.0, 0.0, 8.0).move(0.0, 0.0, math.pi / 2, 6.0).build()


class FakeTeam:
    """Plays /clock and ekf/odom; records what the leader publishes."""

    def __init__(self, ros):
        self.ros = ros
        node = ros.node("fake_team")
        self.clock = node.create_publisher(Clock, "/clock", qos_profile("clock"))
        self.odom = node.create_publisher(Odometry, "/r1/ekf/odom", qos_profile("state"))
        self.commands: list[JointState] = []
        self.wrenches: list[WrenchStamped] = []
        self.paths: list[Path] = []
        self.diagnostics: list[DiagnosticArray] = []
        node.create_subscription(JointState, "/r1/thrusters/command", self.commands.append, qos_profile("command"))
        node.create_subscription(WrenchStamped, "/r1/wrench", self.wrenches.append, qos_profile("state"))
        node.create_subscription(Path, "/r1/nmpc/path", self.paths.append, qos_profile("state"))
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, qos_profile("diagnostics"))
        self.node = node

    def wait_connected(self, leader):
        assert self.ros.spin_until(lambda: self.odom.get_subscription_count() > 0
                                   and leader.pub_command.get_subscription_count() > 0
                                   and leader.pub_path.get_subscription_count() > 0, 10.0)

    def tick(self, t_ns: int, eta=(0.0, 0.0, 0.0), nu=(0.0, 0.0, 0.0), clock_ns: int | None = None) -> JointState:
        """One lockstep period: /clock, then the estimate stamped t_ns; returns the command."""
        clock_ns = t_ns if clock_ns is None else clock_ns
        self.clock.publish(Clock(clock=_stamp(clock_ns)))
        msg = Odometry()
        msg.header.stamp = _stamp(t_ns)
        msg.header.frame_id = "map"
        msg.child_frame_id = "r1/base_link"
        set_pose(msg.pose.pose, eta)
        set_twist(msg.twist.twist, nu)
        counts = (len(self.commands), len(self.wrenches), len(self.paths))
        self.odom.publish(msg)
        assert self.ros.spin_until(lambda: len(self.commands) > counts[0] and len(self.wrenches) > counts[1]
                                   and len(self.paths) > counts[2], 10.0), f"no command for t = {t_ns} ns"
        return self.commands[-1]

    def status(self, concern: str) -> dict[str, str]:
        for array in reversed(self.diagnostics):
            for s in array.status:
                if s.name == f"/r1/leader: {concern}":
                    return {kv.key: kv.value for kv in s.values}
        return {}


def _stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.fixture
def reference_file(tmp_path):
    path = tmp_path / "reference.csv"
    save_csv(TRAJ, path)
    return path


def _leader(ros, **params):
    # a path every period here (default: every 5th), so each tick can wait for it
    return ros.make(LeaderNode, namespace="r1", params={"use_sim_time": True, "path_every_n": 1, **params})


def test_one_command_per_period_stamped_t_k_and_latched_reference(ros, reference_file):
    leader = _leader(ros, reference_source="file", reference_file=str(reference_file), reference_start_s=0.2)
    team = FakeTeam(ros)
    team.wait_connected(leader)
    stamps = []
    for k in range(12):
        cmd = team.tick(k * PERIOD_NS)
        stamps.append(_ns(cmd.header.stamp))
        assert cmd.header.frame_id == "r1/base_link"
        assert list(cmd.name) == ["left", "right", "anterior", "rear"]
        assert all(math.isfinite(f) and abs(f) <= 6.0 for f in cmd.effort)
    ros.spin_for(0.3)  # nothing more arrives: exactly one command per estimate
    assert stamps == [k * PERIOD_NS for k in range(12)] and len(team.commands) == 12
    assert [_ns(w.header.stamp) for w in team.wrenches] == stamps
    # the reference starts at 0.2 s and moves forward: the leader pushes forward once it looms
    assert sum(team.commands[-1].effort[:2]) > 0.0
    path = team.paths[-1]
    assert len(path.poses) == 41 and path.header.frame_id == "map"
    assert _ns(path.poses[1].header.stamp) - _ns(path.poses[0].header.stamp) == PERIOD_NS
    assert path.poses[-1].pose.position.x > path.poses[0].pose.position.x  # predicted to move ahead
    # a late subscriber still gets the reference (transient local), stamped reference_start_s
    got: list[MultiDOFJointTrajectory] = []
    team.node.create_subscription(MultiDOFJointTrajectory, "/r1/reference", got.append, qos_profile("latched"))
    assert ros.spin_until(lambda: bool(got), 10.0)
    assert _ns(got[0].header.stamp) == 200_000_000 and len(got[0].points) == TRAJ.t.size
    assert got[0].points[-1].transforms[0].translation.x == pytest.approx(2.0)


def test_nan_and_stale_estimates_give_zero_thrust_and_are_reported(ros, reference_file):
    leader = _leader(ros, reference_source="file", reference_file=str(reference_file))
    team = FakeTeam(ros)
    team.wait_connected(leader)
    for k in range(5):
        team.tick(k * PERIOD_NS, eta=(-0.5, 0.0, 0.0))  # behind the reference: the leader pushes
    assert sum(team.commands[-1].effort[:2]) > 0.5
    nan_cmd = team.tick(5 * PERIOD_NS, eta=(float("nan"), 0.0, 0.0))
    assert _ns(nan_cmd.header.stamp) == 5 * PERIOD_NS and list(nan_cmd.effort) == [0.0] * 4
    assert team.wrenches[-1].wrench.force.x == 0.0 and len(team.paths[-1].poses) == 0
    # an estimate 2 s older than the node clock (the EKF stalled): hold
    stale = team.tick(6 * PERIOD_NS, eta=(-0.5, 0.0, 0.0), clock_ns=26 * PERIOD_NS)
    assert _ns(stale.header.stamp) == 6 * PERIOD_NS and list(stale.effort) == [0.0] * 4
    fresh = team.tick(27 * PERIOD_NS, eta=(-0.5, 0.0, 0.0))
    assert sum(fresh.effort[:2]) > 0.5
    # the diagnostics (1 Hz of sim time) report both holds and the rejected message
    reports = len(team.diagnostics)
    team.clock.publish(Clock(clock=_stamp(40 * PERIOD_NS)))
    assert ros.spin_until(lambda: len(team.diagnostics) > reports, 10.0)
    assert team.status("estimate")["stale_holds"] == "1"
    estimate = team.status("estimate")
    assert estimate["invalid_holds"] == "1" and estimate["rejected_count"] == "1"
    nmpc = team.status("nmpc")
    assert float(nmpc["solve_ms"]) > 0.0 and nmpc["outcome"] == "solved" and nmpc["failures"] == "0"


def test_topic_reference_rejects_malformed_and_tracks_a_valid_one(ros):
    leader = _leader(ros, reference_source="topic", **{"followers.baseline": "oracle"})
    team = FakeTeam(ros)
    ref_pub = team.node.create_publisher(MultiDOFJointTrajectory, "/r1/reference", qos_profile("latched"))
    oracle: list[WrenchStamped] = []
    team.node.create_subscription(WrenchStamped, "/baseline/leader_wrench", oracle.append, qos_profile("state"))
    team.wait_connected(leader)
    assert ros.spin_until(lambda: leader.pub_oracle.get_subscription_count() > 0, 10.0)
    assert list(team.tick(0).effort) == [0.0] * 4  # no reference yet: hold
    bad = trajectory_to_msg(TRAJ)
    bad.points = bad.points[:1]
    ref_pub.publish(bad)
    assert ros.spin_until(lambda: leader.rejects.counts["reference"] == 1, 10.0)
    assert list(team.tick(PERIOD_NS).effort) == [0.0] * 4
    good = trajectory_to_msg(TrajectoryBuilder((1.0, 0.0, 0.0)).hold(5.0).build(), start_time_s=0.0)
    ref_pub.publish(good)
    assert ros.spin_until(lambda: leader.core.reference is not None, 10.0)
    cmd = team.tick(2 * PERIOD_NS)  # 1 m behind a reference at rest: push forward
    assert sum(cmd.effort[:2]) > 1.0 and np.all(np.abs(cmd.effort) <= 6.0)
    # the optional baseline carries the same wrench as /r1/wrench, stamp for stamp
    assert ros.spin_until(lambda: len(oracle) == 3, 10.0)
    assert _ns(oracle[-1].header.stamp) == 2 * PERIOD_NS
    assert oracle[-1].wrench.force.x == team.wrenches[-1].wrench.force.x and oracle[-1].wrench.force.x > 1.0


def test_bad_configuration_fails_before_anything_starts(ros, tmp_path):
    from roboat_model.errors import ConfigError

    with pytest.raises(ConfigError, match="leader.reference_file: required"):
        ros.make(LeaderNode, namespace="r1", params={"reference_source": "file"})
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x\n0,0\n")
    with pytest.raises(ConfigError, match="reference_file: .*header must be"):
        ros.make(LeaderNode, namespace="r1", params={"reference_file": str(bad)})
