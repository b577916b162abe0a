"""Subscription callbacks get each message with its MessageInfo under either executor, and
take_pending empties a subscription (roboat_bringup.ros.message_info)."""

from __future__ import annotations

import time

from rclpy.experimental import EventsExecutor
from std_msgs.msg import String

from roboat_bringup.ros.message_info import take_pending, with_message_info


def test_both_executors_pass_the_message_and_its_timestamps(ros):
    node = ros.node("info_probe")
    got = []
    node.create_subscription(String, "/info_probe", with_message_info(lambda m, i: got.append((m, i))), 10, raw=True)
    pub = node.create_publisher(String, "/info_probe", 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)
    before_ns = time.time_ns()
    pub.publish(String(data="a"))
    assert ros.spin_until(lambda: len(got) == 1)  # the harness's SingleThreadedExecutor: (msg, info)
    events = EventsExecutor(context=ros.context)
    ros.executor.remove_node(node)
    events.add_node(node)
    try:
        pub.publish(String(data="b"))
        end = time.monotonic() + 5.0
        while len(got) < 2 and time.monotonic() < end:
            events.spin_once(timeout_sec=0.05)  # Jazzy's EventsExecutor: one (msg, info) tuple
    finally:
        events.remove_node(node)
        events.shutdown()
        ros.executor.add_node(node)
    assert [bytes(m)[-2:-1] for m, _ in got] == [b"a", b"b"]
    for _m, info in got:
        assert before_ns <= info["source_timestamp"] <= info["received_timestamp"] <= time.time_ns()


def test_take_pending_takes_everything_a_subscription_holds_in_order(ros):
    node = ros.node("pending_probe")
    sub = node.create_subscription(String, "/pending_probe", lambda _m: None, 10, raw=True)
    pub = node.create_publisher(String, "/pending_probe", 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() == 1)
    for text in "xyz":
        pub.publish(String(data=text))
    time.sleep(0.2)  # delivered, not taken: the harness is not spun
    taken = take_pending(sub)
    assert [bytes(m)[-2:-1] for m, _ in taken] == [b"x", b"y", b"z"]
    assert all(info["received_timestamp"] > 0 for _m, info in taken)
    assert take_pending(sub) == []
