"""``roboat info``: a bag's summary from the .mcap itself, as ros2 bag info prints it."""

from __future__ import annotations

import pytest
from rclpy.serialization import serialize_message  # serialisation only: no node, no DDS
from std_msgs.msg import String

from roboat_bringup.bag import qos_yaml
from roboat_bringup.bag.writer import BagWriter
from roboat_bringup.bag_info import format_info, read_info
from roboat_model.errors import ConfigError

QOS = [qos_yaml.qos_dict(history=1, depth=10, reliability=1, durability=2)]


def _bag(run_dir, counts):
    bag = BagWriter(run_dir / "bag", flush_period_s=0.0)
    t = 1_000_000_000
    for topic, n in counts.items():
        bag.add_topic(topic, "std_msgs/msg/String", QOS)
        for _ in range(n):
            bag.write(topic, serialize_message(String(data="x")), t)
            t += 250_000_000
    bag.close()
    return bag


def test_info_reads_counts_times_and_distro_from_the_mcap(tmp_path):
    _bag(tmp_path, {"/b": 3, "/a": 2})
    info = read_info(tmp_path)  # a run directory; its bag/ and the .mcap work too
    assert read_info(tmp_path / "bag") == info == read_info(info.path)
    assert [(t.name, t.count) for t in info.topics] == [("/a", 2), ("/b", 3)]
    assert info.message_count == 5 and info.ros_distro == "jazzy" and info.metadata_yaml_agrees
    assert (info.start_ns, info.end_ns) == (1_000_000_000, 2_000_000_000)
    text = format_info(info)
    assert "Duration:          1.000000000s" in text and "Messages:          5" in text
    assert "Topic: /a | Type: std_msgs/msg/String | Count: 2 | Serialization Format: cdr" in text


def test_info_says_when_metadata_yaml_disagrees_and_refuses_a_directory_without_a_bag(tmp_path):
    bag = _bag(tmp_path, {"/a": 2})
    (tmp_path / "bag" / "metadata.yaml").write_text((tmp_path / "bag" / "metadata.yaml").read_text()
                                                    .replace("message_count: 2", "message_count: 7"))
    assert read_info(tmp_path).metadata_yaml_agrees is False
    assert "DIFFERS" in format_info(read_info(tmp_path))
    with pytest.raises(ConfigError, match="no .mcap"):
        read_info(tmp_path / "elsewhere")
    assert bag.closed
