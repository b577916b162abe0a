"""A node's exit flush (roboat_runtime.ros.node.ContractNode.flush_publishers): the last samples of a
process reach the recorder, or the topics that did not are named."""

from __future__ import annotations

from roboat_runtime.ros.node import FLUSH_MIN_WAIT_S, ContractNode


def _publisher_node(ros):
    node = ros.add(ContractNode("flush_probe", namespace="/r2", context=ros.context))
    return node, node.contract_publisher("wrench")


def test_flush_waits_for_a_live_subscriber(ros):
    from geometry_msgs.msg import WrenchStamped

    node, pub = _publisher_node(ros)
    got = []
    sink = ros.node("sink")
    from roboat_runtime.contract import topic
    from roboat_runtime.ros.qos import qos_profile

    sink.create_subscription(WrenchStamped, "/r2/wrench", got.append, qos_profile(topic("wrench").qos))
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)
    for _ in range(5):
        pub.publish(WrenchStamped())
    assert node.flush_publishers(timeout_s=2.0)
    assert ros.spin_until(lambda: len(got) == 5)


def test_an_unacknowledged_topic_is_named_and_every_publisher_still_waits(ros, capsys):
    node, pub = _publisher_node(ros)
    other = node.contract_publisher("thrust_command")
    waits = []

    def never_acked(timeout_s):
        waits.append(timeout_s)
        return False

    pub.wait_for_all_acked = never_acked
    other.wait_for_all_acked = never_acked
    assert node.flush_publishers(timeout_s=0.0) is False
    assert waits == [FLUSH_MIN_WAIT_S, FLUSH_MIN_WAIT_S]  # an exhausted budget still leaves each its share
    err = capsys.readouterr().err
    assert "/r2/wrench" in err and "/r2/thrusters/command" in err
