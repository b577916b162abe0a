"""A node's exit flush (roboat_runtime.ros.node.ContractNode.flush_publishers): the last samples of a
process reach the recorder, or the topics that did not are named."""

from __future__ import annotations

from roboat_runtime.ros.node import ContractNode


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


def test_the_publishers_are_waited_for_together_within_the_budget_and_the_unacknowledged_named(ros, capsys):
    import time

    node, pub = _publisher_node(ros)
    other = node.contract_publisher("thrust_command")
    polls = {"wrench": 0, "command": 0}

    def never_acked(timeout_s):
        polls["wrench"] += 1
        return False

    def acked_on_third_poll(timeout_s):
        polls["command"] += 1
        return polls["command"] >= 3

    pub.wait_for_all_acked = never_acked
    other.wait_for_all_acked = acked_on_third_poll
    started = time.monotonic()
    assert node.flush_publishers(timeout_s=0.3) is False
    assert time.monotonic() - started < 0.3 + 0.2  # the budget is the whole flush's, not each one's
    assert polls["command"] == 3 and polls["wrench"] > 3  # the acknowledged one is not asked again
    err = capsys.readouterr().err
    assert "/r2/wrench" in err and "/r2/thrusters/command" not in err
