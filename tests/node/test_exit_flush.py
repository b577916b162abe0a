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
    assert node.flush_publishers(max_s=5.0)
    assert ros.spin_until(lambda: len(got) == 5)


def test_the_publishers_are_waited_for_together_within_the_bound_and_the_unacknowledged_named(ros, capsys):
    import time

    node, pub = _publisher_node(ros)
    other = node.contract_publisher("thrust_command")
    polls = {"wrench": 0, "command": 0}

    def never_acked(timeout_s):
        polls["wrench"] += 1
        return False

    started = time.monotonic()

    def acked_after_a_while(timeout_s):  # a recorder catching up
        polls["command"] += 1
        return time.monotonic() - started > 0.2

    pub.wait_for_all_acked = never_acked
    other.wait_for_all_acked = acked_after_a_while
    assert node.flush_publishers(max_s=0.5) is False
    waited = time.monotonic() - started
    assert 0.5 <= waited < 0.5 + 0.2, waited  # the bound is the whole flush's, not each publisher's
    assert polls["wrench"] > polls["command"] > 1  # polled in rounds; the acknowledged one not again
    err = capsys.readouterr().err
    assert "/r2/wrench" in err and "/r2/thrusters/command" not in err
