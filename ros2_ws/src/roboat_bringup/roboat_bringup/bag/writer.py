"""A rosbag2-compatible bag directory: ``metadata.yaml`` (rosbag2 version 9, storage ``mcap``)
beside ``<name>_0.mcap`` (profile ``ros2``, ``ros2msg`` schemas, ``cdr`` channels whose metadata
carries ``offered_qos_profiles`` and ``topic_type_hash``), the layout ``ros2 bag record -s mcap``
produces. Messages are written as the raw CDR bytes received: no re-serialisation.

Crash safety: chunks are flushed to disk every ``flush_period_s``; a provisional ``metadata.yaml``
is written at start, so even a killed recorder leaves a bag that :func:`repair_bag` can restore
(losing at most the last flush period).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from roboat_bringup.bag import qos_yaml
from roboat_bringup.bag.msgdefs import schema_text

ROSBAG2_VERSION = 9
LIBRARY = "roboat_bringup recorder"


@dataclass
class TopicRecord:
    name: str
    msg_type: str
    offered_qos: list[dict[str, Any]]
    type_hash: str
    channel_id: int = -1
    count: int = 0


@dataclass
class BagWriter:
    directory: Path
    ros_distro: str = "jazzy"
    flush_period_s: float = 1.0
    chunk_size: int = 1024 * 1024
    custom_data: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.directory = Path(self.directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.file_name = f"{self.directory.name}_0.mcap"
        self._stream = open(self.directory / self.file_name, "wb")
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicRecord] = {}
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self._last_flush = time.monotonic()
        self.closed = False
        self.write_metadata()

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())

    def add_topic(self, name: str, msg_type: str, offered_qos: list[dict[str, Any]], type_hash: str = "") -> TopicRecord:
        if name in self.topics:
            return self.topics[name]
        if msg_type not in self._schemas:
            self._schemas[msg_type] = self._writer.register_schema(
                name=msg_type, encoding="ros2msg", data=schema_text(msg_type).encode()
            )
        metadata = {"offered_qos_profiles": qos_yaml.dump(offered_qos), "topic_type_hash": type_hash}
        record = TopicRecord(name, msg_type, offered_qos, type_hash)
        record.channel_id = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[msg_type], metadata=metadata
        )
        self.topics[name] = record
        return record

    def write(self, name: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        record = self.topics[name]
        self._writer.add_message(
            channel_id=record.channel_id,
            log_time=int(log_time_ns),
            data=bytes(data),
            publish_time=int(publish_time_ns if publish_time_ns is not None else log_time_ns),
            sequence=record.count,
        )
        record.count += 1
        self.first_ns = log_time_ns if self.first_ns is None else min(self.first_ns, log_time_ns)
        self.last_ns = log_time_ns if self.last_ns is None else max(self.last_ns, log_time_ns)
        now = time.monotonic()
        if now - self._last_flush >= self.flush_period_s:
            self.flush()

    def flush(self) -> None:
        self._writer.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if self.closed:
            return
        # rosbag2's own record in the file (rosbag2_storage_mcap writes "rosbag2" with the distro; the
        # whole metadata.yaml rides along, so the .mcap alone says what the bag directory says)
        self._writer.add_metadata("rosbag2", rosbag2_record(self.info(), self.ros_distro))
        self._writer.finish()
        self._stream.close()
        self.closed = True
        self.write_metadata()

    def info(self) -> dict[str, Any]:
        return bag_info(self.file_name, list(self.topics.values()), self.first_ns, self.last_ns, self.custom_data,
                        self.ros_distro)

    def write_metadata(self) -> None:
        write_metadata(
            self.directory, self.file_name, list(self.topics.values()), self.first_ns, self.last_ns,
            self.custom_data, self.ros_distro,
        )


def rosbag2_record(info: dict[str, Any], ros_distro: str) -> dict[str, str]:
    """The MCAP metadata record "rosbag2": the distro, as rosbag2_storage_mcap writes it, and the
    bag's ``metadata.yaml`` content."""
    return {"ROS_DISTRO": ros_distro,
            "serialized_metadata": yaml.safe_dump(info, default_flow_style=False, sort_keys=False)}


def write_metadata(
    directory: Path, file_name: str, topics: list[TopicRecord], first_ns: int | None, last_ns: int | None,
    custom_data: dict[str, str], ros_distro: str = "jazzy",
) -> None:
    info = bag_info(file_name, topics, first_ns, last_ns, custom_data, ros_distro)
    tmp = directory / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(info, default_flow_style=False, sort_keys=False))
    tmp.replace(directory / "metadata.yaml")


def bag_info(
    file_name: str, topics: list[TopicRecord], first_ns: int | None, last_ns: int | None,
    custom_data: dict[str, str], ros_distro: str = "jazzy",
) -> dict[str, Any]:
    """The content of ``metadata.yaml`` (rosbag2 version 9)."""
    start = first_ns or 0
    duration = max(0, (last_ns or start) - start)
    count = sum(t.count for t in topics)
    info = {
        "rosbag2_bagfile_information": {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msg_type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.offered_qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.count,
                }
                for t in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [
                {
                    "path": file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": dict(custom_data) or None,
            "ros_distro": ros_distro,
        }
    }
    return info
