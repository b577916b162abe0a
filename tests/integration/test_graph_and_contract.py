"""Issue 6 item 4 and the contract, on a live team: no robot listens to another robot or to the
simulation's ground truth; every contract topic is served with its type; one command per period."""

from __future__ import annotations

import re

from rosbags.highlevel import AnyReader

from roboat_runtime import contract

ROBOT_NODE = re.compile(r"^/r(\d+)/(ekf|leader|follower)$")
ALLOWED_GLOBAL = {"/clock", "/parameter_events"}


def test_no_robot_subscribes_to_another_robot_or_to_the_simulation(parallel3_run):
    subs = parallel3_run.probes["graph"]["subscriptions"]
    robot_nodes = {fqn: topics for fqn, topics in subs.items() if ROBOT_NODE.match(fqn)}
    assert len(robot_nodes) == 6, sorted(subs)  # 3 EKFs, the leader, 2 followers
    for fqn, topics in robot_nodes.items():
        own = f"/r{ROBOT_NODE.match(fqn).group(1)}/"
        for name in topics:
            assert name.startswith(own) or name in ALLOWED_GLOBAL, f"{fqn} subscribes {name}"
            assert not name.startswith("/sim/") and not name.startswith("/baseline/"), f"{fqn} subscribes {name}"
    # and the robots do listen to what the law needs: their own sensors and estimates
    assert "/r2/ekf/accel" in robot_nodes["/r2/follower"] and "/r2/imu" in robot_nodes["/r2/ekf"]
    assert "/r1/reference" not in robot_nodes["/r2/follower"]


def test_every_contract_topic_is_served_with_its_type(parallel3_run):
    topics = parallel3_run.probes["graph"]["topics"]
    for name, msg_type in contract.expected_topics(3).items():
        if name.startswith("/baseline"):
            continue
        assert topics.get(name) == [msg_type], name


def test_leader_and_followers_command_every_control_period(parallel3_run):
    """Issue 5: in a lockstep run the leader publishes a command for every period (and so does
    every follower), stamped with the estimate it answers."""
    with AnyReader([parallel3_run.run_dir / "bag"]) as reader:
        stamps: dict[str, list[int]] = {}
        wanted = [c for c in reader.connections if c.topic.endswith(("thrusters/command", "ekf/odom"))]
        for conn, _t, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.setdefault(conn.topic, []).append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
    periods = round(parallel3_run.metrics["duration_s"] * 10) + 1
    for k in (1, 2, 3):
        commands = stamps[f"/r{k}/thrusters/command"]
        assert commands == sorted(set(commands)) and len(commands) == periods
        assert commands == stamps[f"/r{k}/ekf/odom"]
        assert all(s % 100_000_000 == 0 for s in commands)
