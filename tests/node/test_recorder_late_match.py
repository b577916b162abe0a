"""The recorder gets what a robot published before DDS matched the recorder (contract QoS: the
robots' outputs are transient_local writers), while the run's own subscribers stay live-only."""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rosbags.highlevel import AnyReader

from roboat_bringup.recorder_node import RecorderNode
from roboat_model.ros.node import ContractNode

EARLY = 7  # published while only a live subscriber (the robot's own controller, say) listens


def _publish_early(ros):
    robot = ros.add(ContractNode("late_match_probe", namespace="/r2", context=ros.context))
    pub = robot.contract_publisher("wrench")
    live = []
    robot.contract_subscription("wrench", live.append)
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)
    for k in range(EARLY):
        msg = WrenchStamped()
        msg.wrench.force.x = float(k)
        pub.publish(msg)
    assert ros.spin_until(lambda: len(live) == EARLY)
    return robot, pub


def test_a_recorder_that_matches_late_records_what_was_published_before(ros, tmp_path, monkeypatch):
    monkeypatch.setenv("ROBOAT_STATS_DIR", str(tmp_path / "stats"))
    robot, pub = _publish_early(ros)
    recorder = ros.make(RecorderNode, params={
        "output_dir": str(tmp_path / "bag"), "record_all": False,
        "topics": ["/r2/wrench|geometry_msgs/msg/WrenchStamped"],
    })
    assert ros.spin_until(lambda: recorder.received.get("/r2/wrench", 0) == EARLY, timeout_s=10.0), recorder.received
    late_reader = []  # a run subscriber that joins now gets nothing old
    robot.contract_subscription("wrench", late_reader.append)
    ros.spin_for(0.5)
    assert late_reader == []
    ros.nodes.remove(recorder)
    ros.executor.remove_node(recorder)
    recorder.on_shutdown()
    recorder.destroy_node()
    with AnyReader([tmp_path / "bag"]) as reader:
        forces = [reader.deserialize(raw, c.msgtype).wrench.force.x for c, _, raw in reader.messages()]
    assert forces == [float(k) for k in range(EARLY)]
    assert robot.published["/r2/wrench"] == EARLY  # the drop check compares these counts

