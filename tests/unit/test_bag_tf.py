"""The bag's /tf: truth and estimate bytes in, TFMessage bytes out, read back with rosbags.

Inputs are serialised by rosbags (little- and big-endian), so the fast reader is checked against
an independent writer; outputs are read by rosbags' deserialiser and from a bag by its AnyReader."""

import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from roboat_bringup import bag_tf
from roboat_bringup.bag.writer import BagWriter
from roboat_bringup.derived_topics import OPEN_WALL_S, SCENE_TOPIC, DerivedTopics, type_hash
from roboat_runtime import contract

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
ROBOTS = 3


def _time(ns):
    return T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _pose(x, y, psi):
    return T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x, y, 0.0),
                                       orientation=T["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(psi / 2),
                                                                                    math.cos(psi / 2)))


def pose_array(stamp_ns, poses, little_endian=True, frame="map"):
    msg = T["geometry_msgs/msg/PoseArray"](header=T["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame),
                                           poses=[_pose(*p) for p in poses])
    return bytes(TS.serialize_cdr(msg, "geometry_msgs/msg/PoseArray", little_endian=little_endian))


def odometry(stamp_ns, pose, child="r1/base_link", little_endian=True, frame="map"):
    cov = np.arange(36, dtype=np.float64)
    msg = T["nav_msgs/msg/Odometry"](
        header=T["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame), child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(*pose), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](0.4, 0.1, 0.0),
                                               angular=T["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.05)),
            covariance=cov))
    return bytes(TS.serialize_cdr(msg, "nav_msgs/msg/Odometry", little_endian=little_endian))


def decode_tf(data):
    return TS.deserialize_cdr(data, bag_tf.TF_TYPE).transforms


def _as_tuple(ts):
    tr, q = ts.transform.translation, ts.transform.rotation
    return (ts.header.stamp.sec * 1_000_000_000 + ts.header.stamp.nanosec, ts.header.frame_id, ts.child_frame_id,
            (tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w))


@pytest.fixture
def poses(rng):
    return [(float(x), float(y), float(p)) for x, y, p in rng.uniform([-5, -5, -3], [5, 5, 3], size=(ROBOTS, 3))]


@pytest.mark.parametrize("little_endian", [True, False])
def test_pose_array_and_odometry_are_read_as_rosbags_wrote_them(poses, little_endian):
    stamp_ns, frame, read = bag_tf.read_pose_array(pose_array(20_600_000_001, poses, little_endian, "map"))
    assert (stamp_ns, frame) == (20_600_000_001, "map") and len(read) == ROBOTS
    for (x, y, psi), row in zip(poses, read):
        assert list(row) == [x, y, 0.0, 0.0, 0.0, math.sin(psi / 2), math.cos(psi / 2)]
    stamp_ns, frame, child, pose = bag_tf.read_odometry_pose(odometry(5, poses[1], "r2/base_link", little_endian))
    assert (stamp_ns, frame, child) == (5, "map", "r2/base_link")
    assert list(pose) == [poses[1][0], poses[1][1], 0.0, 0.0, 0.0, math.sin(poses[1][2] / 2),
                             math.cos(poses[1][2] / 2)]


def test_encoded_tf_message_decodes_with_rosbags_to_the_same_transforms(rng):
    # odd-length frame names shift the alignment of every field after them
    transforms = [bag_tf.Transform(int(s), p, c, tuple(rng.normal(size=7)))
                  for s, p, c in ((0, "map", "r1/base_link"), (-1, "m", "structure"),
                                  (2**31 * 1_000_000_000 - 1, "map", "r12/ekf/base_link"))]
    decoded = decode_tf(bag_tf.encode_tf_message(transforms))
    assert [_as_tuple(t) for t in decoded] == [tuple(t) for t in transforms]
    assert decode_tf(bag_tf.encode_tf_message([])) == []


def test_truth_gives_each_robot_its_base_link_and_refuses_what_is_not_a_rotation(poses):
    frames = [contract.base_frame(k) for k in range(1, ROBOTS + 1)]
    out, bad = bag_tf.truth_transforms(pose_array(7, poses), frames)
    assert bad == 0 and [t.child for t in out] == ["r1/base_link", "r2/base_link", "r3/base_link"]
    assert [t.pose[:2] for t in out] == [p[:2] for p in poses] and {t.parent for t in out} == {"map"}
    raw = bytearray(pose_array(7, poses))
    raw[-32:] = np.zeros(4).tobytes()  # the last pose's quaternion: zero, no rotation
    out, bad = bag_tf.truth_transforms(bytes(raw), frames)
    assert bad == 1 and [t.child for t in out] == ["r1/base_link", "r2/base_link"]
    with pytest.raises(bag_tf.BadTransform):
        bag_tf.read_pose_array(pose_array(7, poses)[:60])  # truncated
    with pytest.raises(bag_tf.BadTransform):
        bag_tf.odometry_transform(odometry(7, poses[0], frame=""), "r1/ekf/base_link")  # attached to nothing


def _children(records):
    [(topic, msg_type, data)] = records
    assert (topic, msg_type) == ("/tf", "tf2_msgs/msg/TFMessage")
    return {t.child_frame_id: _as_tuple(t) for t in decode_tf(data)}


def test_a_truth_period_is_one_record_of_every_robot_and_the_estimates_one_more(poses):
    topics = list(contract.expected_topics(ROBOTS))
    derived = DerivedTopics(topics, scene_cdr=b"scene")
    first = derived.on_message("/rosout", b"any")
    assert first == [(SCENE_TOPIC, "visualization_msgs/msg/MarkerArray", b"scene")]  # once, with the first message
    assert derived.on_message("/r1/imu", b"not a pose") == []
    truth = _children(derived.on_message("/sim/modules/poses", pose_array(100, poses)))
    assert list(truth) == ["r1/base_link", "r2/base_link", "r3/base_link"]
    assert [v[3][:2] for v in truth.values()] == [p[:2] for p in poses] and {v[0] for v in truth.values()} == {100}
    structure = _children(derived.on_message("/sim/structure/odom", odometry(100, (1.0, 2.0, 0.3), "structure")))
    assert structure["structure"][1:3] == ("map", "structure") and structure["structure"][3][:2] == (1.0, 2.0)
    # the estimates of a period: one record once every robot's came in, whatever their order
    assert derived.on_message("/r3/ekf/odom", odometry(90, poses[2])) == []
    assert derived.on_message("/r1/ekf/odom", odometry(90, poses[0])) == []
    got = _children(derived.on_message("/r2/ekf/odom", odometry(90, poses[1])))
    assert set(got) == {f"r{k}/ekf/base_link" for k in (1, 2, 3)}
    assert got["r2/ekf/base_link"][0] == 90 and got["r2/ekf/base_link"][3][:2] == poses[1][:2]
    assert derived.on_message("/r2/ekf/odom", b"\x00\x01\x00\x00short") == [] and derived.skipped == {"/r2/ekf/odom": 1}


def test_without_the_plants_truth_the_estimates_place_the_bodies(poses):
    topics = list(contract.expected_topics(ROBOTS, with_sim=False))
    derived = DerivedTopics(topics)
    assert not derived.truth
    assert derived.on_message("/r1/ekf/odom", odometry(100, poses[0])) == []
    assert derived.on_message("/r2/ekf/odom", odometry(100, poses[1])) == []
    got = _children(derived.on_message("/r3/ekf/odom", odometry(100, poses[2])))  # every robot's: one record
    assert set(got) == {f"r{k}/{f}" for k in (1, 2, 3) for f in ("base_link", "ekf/base_link")}
    assert got["r3/base_link"][3] == got["r3/ekf/base_link"][3]
    # a robot that stopped does not hold the others' back for ever: a period closes incomplete
    # OPEN_WALL_S after it opened, and what is still open is written at the end
    assert derived.on_message("/r1/ekf/odom", odometry(200, poses[0]), wall_s=10.0) == []
    assert derived.on_message("/r2/ekf/odom", odometry(200, poses[1]), wall_s=10.1) == []
    assert derived.on_message("/r1/ekf/odom", odometry(300, poses[0]), wall_s=10.0 + OPEN_WALL_S) == []
    closed = derived.on_message("/r2/ekf/odom", odometry(300, poses[1]), wall_s=10.01 + OPEN_WALL_S)
    assert sorted(_children(closed)) == ["r1/base_link", "r1/ekf/base_link", "r2/base_link", "r2/ekf/base_link"]


def test_a_period_is_one_record_whatever_order_the_estimates_come_in(poses, tmp_path):
    topics = list(contract.expected_topics(ROBOTS))
    records = []
    in_order = [(1, 100), (2, 100), (3, 100), (1, 200), (2, 200), (3, 200)]
    r1_ahead = [(1, 100), (1, 200), (2, 100), (3, 100), (2, 200), (3, 200)]  # r1's second before r2's first
    for order in (in_order, r1_ahead):
        derived = DerivedTopics(topics)
        out = []
        for robot, stamp in order:
            out += derived.on_message(f"/r{robot}/ekf/odom", odometry(stamp, poses[robot - 1]))
        records.append(sorted(sorted(_children([r]).items()) for r in out))
    assert records[0] == records[1] and len(records[0]) == 2
    bag = BagWriter(tmp_path / "bag", flush_period_s=0.0)
    derived = DerivedTopics(topics)
    derived.on_message("/r1/ekf/odom", odometry(300, poses[0]))
    derived.finish(bag, 300)  # the last period, incomplete, is written at the end
    bag.close()
    with AnyReader([tmp_path / "bag"]) as reader:
        assert [c.topic for c in reader.connections] == ["/tf"] and reader.message_count == 1


def test_the_records_land_in_a_bag_rosbags_reads(tmp_path, poses):
    bag = BagWriter(tmp_path / "bag", flush_period_s=0.0)
    derived = DerivedTopics(list(contract.expected_topics(ROBOTS)))
    for period in range(5):
        stamp = 1_000_000_000 + period * 100_000_000
        derived.record(bag, "/r1/ekf/odom", odometry(stamp, poses[0]), stamp)
        derived.record(bag, "/sim/modules/poses", pose_array(stamp, poses), stamp)
    bag.close()
    with AnyReader([tmp_path / "bag"]) as reader:
        [conn] = [c for c in reader.connections if c.topic == "/tf"]
        assert conn.msgtype == "tf2_msgs/msg/TFMessage"
        assert conn.ext.offered_qos_profiles[0].durability.name == "VOLATILE"
        counts = [len(reader.deserialize(raw, conn.msgtype).transforms) for _c, _t, raw in reader.messages([conn])]
    # r1's estimate alone of three: its periods stay open (written at the end), the truth's are written
    assert counts == [ROBOTS] * 5
    assert type_hash("tf2_msgs/msg/TFMessage").startswith("RIHS01_")
    assert "type_description_hash: RIHS01_" in (tmp_path / "bag" / "metadata.yaml").read_text()


def test_the_tf_schema_comes_from_the_type_store_and_parses():
    from rosbags.typesys import get_types_from_msg

    from roboat_bringup.bag.msgdefs import schema_text

    text = schema_text("tf2_msgs/msg/TFMessage")  # no package installs tf2_msgs/msg/TFMessage.msg
    assert text.startswith("geometry_msgs/TransformStamped[] transforms\n")
    for nested in ("geometry_msgs/TransformStamped", "std_msgs/Header", "builtin_interfaces/Time",
                   "geometry_msgs/Transform", "geometry_msgs/Vector3", "geometry_msgs/Quaternion"):
        assert text.count(f"MSG: {nested}\n") == 1, nested
    main = text.split("=" * 80)[0]
    types = get_types_from_msg(main, "tf2_msgs/msg/TFMessage")
    assert types["tf2_msgs/msg/TFMessage"] == TS.fielddefs["tf2_msgs/msg/TFMessage"]
