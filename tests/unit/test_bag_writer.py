"""The recorder's bag format, checked with the independent ``rosbags`` reader."""

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.serialization import serialize_message  # serialisation only: no node, no DDS
from rosbags.highlevel import AnyReader
from std_msgs.msg import String
from geometry_msgs.msg import WrenchStamped

from roboat_bringup.bag import qos_yaml
from roboat_bringup.bag.msgdefs import field_types, schema_text
from roboat_bringup.bag.repair import is_complete, repair_bag
from roboat_bringup.bag.writer import BagWriter

QOS = [qos_yaml.qos_dict(history=3, depth=0, reliability=1, durability=2)]


def _write(directory: Path, n: int, close: bool = True) -> BagWriter:
    bag = BagWriter(directory, flush_period_s=0.0)
    bag.add_topic("/chatter", "std_msgs/msg/String", QOS)
    bag.add_topic("/r1/wrench", "geometry_msgs/msg/WrenchStamped", QOS)
    for k in range(n):
        bag.write("/chatter", serialize_message(String(data=f"m{k}")), 1_000_000_000 + k * 1000)
        w = WrenchStamped()
        w.wrench.force.x = float(k)
        bag.write("/r1/wrench", serialize_message(w), 1_000_000_000 + k * 1000 + 1)
    if close:
        bag.close()
    return bag


def test_bag_opens_with_rosbags_and_holds_every_message(tmp_path):
    _write(tmp_path / "bag", 50)
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["message_count"] == 100
    with AnyReader([tmp_path / "bag"]) as reader:
        assert {c.topic for c in reader.connections} == {"/chatter", "/r1/wrench"}
        forces = []
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/r1/wrench":
                forces.append(msg.wrench.force.x)
        assert forces == [float(k) for k in range(50)]
        chatter = next(c for c in reader.connections if c.topic == "/chatter")
        assert chatter.ext.offered_qos_profiles[0].reliability.name == "RELIABLE"
        # an infinite duration the way Jazzy writes it (RMW_DURATION_INFINITE), not Foxy's
        deadline = chatter.ext.offered_qos_profiles[0].deadline
        assert (deadline.sec, deadline.nsec) == (9223372036, 854775807)


def test_the_mcap_holds_rosbag2s_own_record_and_the_publish_times(tmp_path):
    bag = BagWriter(tmp_path / "bag", flush_period_s=0.0)
    bag.add_topic("/chatter", "std_msgs/msg/String", QOS)
    for k in range(3):
        bag.write("/chatter", serialize_message(String(data=f"m{k}")), 2_000 + k, publish_time_ns=1_000 + k)
    bag.close()
    with open(tmp_path / "bag" / bag.file_name, "rb") as fh:  # the mcap library, not our reader
        reader = make_reader(fh)
        times = [(m.log_time, m.publish_time) for _s, _c, m in reader.iter_messages()]
        records = {r.name: r.metadata for r in reader.iter_metadata()}
    assert times == [(2_000 + k, 1_000 + k) for k in range(3)]
    assert records["rosbag2"]["ROS_DISTRO"] == "jazzy"
    inside = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert inside == yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
    assert inside["rosbag2_bagfile_information"]["message_count"] == 3


def test_schema_text_inlines_every_nested_definition():
    text = schema_text("geometry_msgs/msg/WrenchStamped")
    assert text.startswith("# A wrench with reference coordinate frame and timestamp")
    for nested in ("std_msgs/Header", "geometry_msgs/Wrench", "geometry_msgs/Vector3", "builtin_interfaces/Time"):
        assert f"MSG: {nested}\n" in text
    assert text.count("MSG: geometry_msgs/Vector3") == 1
    assert field_types("uint8 STATUS=1\nfloat64[9] c\nPoint[] pts\nstring<=8 s\n", "geometry_msgs") == [
        "geometry_msgs/Point"
    ]


def test_a_killed_recorder_leaves_a_bag_that_repairs(tmp_path):
    bag = _write(tmp_path / "bag", 40, close=False)
    bag.flush()  # what the periodic flush leaves on disk; the process then dies without close()
    mcap_path = tmp_path / "bag" / bag.file_name
    assert not is_complete(mcap_path)
    recovered = repair_bag(tmp_path / "bag")
    assert recovered == {"/chatter": 40, "/r1/wrench": 40}
    assert is_complete(mcap_path)
    with open(mcap_path, "rb") as fh:
        record = {r.name: r.metadata for r in make_reader(fh).iter_metadata()}["rosbag2"]
    assert yaml.safe_load(record["serialized_metadata"])["rosbag2_bagfile_information"]["custom_data"] == {
        "repaired": "true"}
    with AnyReader([tmp_path / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == 80
    assert repair_bag(tmp_path / "bag") == {}  # a complete bag is left alone


def test_unknown_types_are_reported():
    from roboat_bringup.bag.msgdefs import MessageDefinitionError

    with pytest.raises(MessageDefinitionError):
        schema_text("nope_msgs/msg/Nothing")
