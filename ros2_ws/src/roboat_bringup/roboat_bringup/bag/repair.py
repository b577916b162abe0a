"""Restore a bag whose recorder died before closing it (like ``ros2 bag reindex``).

Reads the MCAP stream record by record up to the first damaged or missing byte, rewrites a
complete MCAP (summary and indexes) with every message recovered, and regenerates
``metadata.yaml`` from what was actually recovered.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from roboat_bringup.bag.writer import LIBRARY, TopicRecord, bag_info, rosbag2_record, write_metadata

def is_complete(path: Path) -> bool:
    """An MCAP that ends with its footer and closing magic."""
    try:
        with open(path, "rb") as fh:
            fh.seek(-8, 2)
            return fh.read(8) == b"\x89MCAP0\r\n"
    except OSError:
        return False


def repair_bag(directory: Path) -> dict[str, int]:
    """Rewrite ``directory``'s MCAP if incomplete. Returns {topic: messages recovered}."""
    directory = Path(directory)
    files = sorted(directory.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"no .mcap in {directory}")
    source = files[0]
    if is_complete(source):
        return {}
    old_meta = {}
    try:
        old_meta = yaml.safe_load((directory / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    except Exception:  # noqa: BLE001 - metadata is rebuilt anyway
        pass
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    try:
        with open(source, "rb") as fh:
            for record in StreamReader(fh, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
    except Exception:  # noqa: BLE001 - any decoding error marks where the damage starts
        pass
    fixed = source.with_suffix(".repaired")
    topics: dict[int, TopicRecord] = {}
    first = last = None
    with open(fixed, "wb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library=LIBRARY + " (repaired)")
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in schemas.items()}
        channel_ids = {}
        for cid, ch in channels.items():
            if ch.schema_id not in schema_ids:
                continue
            channel_ids[cid] = writer.register_channel(ch.topic, ch.message_encoding, schema_ids[ch.schema_id], ch.metadata)
            qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles") or "[]") or []
            topics[cid] = TopicRecord(ch.topic, schemas[ch.schema_id].name, qos, ch.metadata.get("topic_type_hash", ""))
        for msg in messages:
            if msg.channel_id not in channel_ids:
                continue
            writer.add_message(channel_ids[msg.channel_id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
            topics[msg.channel_id].count += 1
            first = msg.log_time if first is None else min(first, msg.log_time)
            last = msg.log_time if last is None else max(last, msg.log_time)
        custom = dict(old_meta.get("custom_data") or {})
        custom["repaired"] = "true"
        distro = old_meta.get("ros_distro", "jazzy")
        writer.add_metadata("rosbag2", rosbag2_record(bag_info(source.name, list(topics.values()), first, last, custom,
                                                               distro), distro))
        writer.finish()
    fixed.replace(source)
    write_metadata(directory, source.name, list(topics.values()), first, last, custom, distro)
    return {t.name: t.count for t in topics.values()}
