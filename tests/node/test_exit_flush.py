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
    assert node.flush_publishers(idle_s=2.0, max_s=5.0)
    assert ros.spin_until(lambda: len(got) == 5)


def test_the_flush_waits_while_subscribers_catch_up_and_names_the_unacknowledged(ros, capsys):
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
    assert node.flush_publishers(idle_s=0.3, max_s=5.0) is False
    waited = time.monotonic() - started
    # it went on after the acknowledgement at 0.2 s, then gave up idle_s later
    assert 0.2 + 0.3 <= waited < 0.2 + 0.3 + 0.3, waited
    command_polls = polls["command"]
    assert polls["wrench"] > command_polls  # the acknowledged one is not asked again
    err = capsys.readouterr().err
    assert "/r2/wrench" in err and "/r2/thrusters/command" not in err
    # nothing acknowledged at all: it gives up after idle_s
    other.wait_for_all_acked = never_acked
    started = time.monotonic()
    assert node.flush_publishers(idle_s=0.2, max_s=5.0) is False
    assert time.monotonic() - started < 0.2 + 0.2
