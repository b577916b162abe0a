"""A lockstep bag's two times, read with the mcap library: the publish time of a stamped message is
its sender's stamp, its log time when it arrived (never before), on the run's simulated clock."""

from __future__ import annotations

from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

STAMPED = ("/r2/imu", "/r2/lidar/odom", "/r1/ekf/odom", "/r2/thrusters/command", "/sim/modules/poses", "/diagnostics")


def test_publish_time_is_the_senders_stamp_and_log_time_when_it_arrived(parallel3_run):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    mcap_path = next((parallel3_run.run_dir / "bag").glob("*.mcap"))
    later = 0
    seen: dict[str, int] = {}
    with open(mcap_path, "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages(topics=list(STAMPED)):
            stamp = typestore.deserialize_cdr(message.data, schema.name).header.stamp
            stamp_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic != "/diagnostics":  # a node's report is stamped by its own clock, maybe behind
                assert message.publish_time == stamp_ns, channel.topic
            assert message.publish_time >= stamp_ns and message.log_time >= message.publish_time
            later += message.log_time > message.publish_time
    assert set(seen) == set(STAMPED)
    # in lockstep a period is one instant: what arrived in a later period than it was sent in says so
    assert 0 < later < sum(seen.values())
