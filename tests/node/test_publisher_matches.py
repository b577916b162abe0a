"""Every node reports, latched, how many subscriptions DDS matched to each of its publishers (the
orchestrator waits for these, not only for the graph, before it starts the plant)."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped

from roboat_runtime.contract import topic
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.qos import qos_profile


def test_a_node_reports_each_publishers_matches_and_a_late_reader_gets_the_latest(ros):
    robot = ros.add(ContractNode("matches_probe", namespace="/r2", context=ros.context))
    robot.contract_publisher("wrench")
    robot.contract_publisher("thrust_command")
    sink = ros.node("sink")
    sink.create_subscription(WrenchStamped, "/r2/wrench", lambda _m: None, qos_profile("state"))
    ros.spin_for(0.5)
    reports = []
    qos = qos_profile(topic("publisher_matches").qos)
    qos.depth = 100
    sink.create_subscription(DiagnosticStatus, topic("publisher_matches").name, reports.append, qos)

    def latest():
        mine = [r for r in reports if r.name == "/r2/matches_probe"]
        return {kv.key: kv.value for kv in mine[-1].values} if mine else {}

    # joined after the match: the latched report already counts it
    assert ros.spin_until(lambda: latest() == {"/r2/wrench": "1", "/r2/thrusters/command": "0"}), latest()
    sink.create_subscription(WrenchStamped, "/r2/wrench", lambda _m: None, qos_profile("state"))
    assert ros.spin_until(lambda: latest().get("/r2/wrench") == "2"), latest()
