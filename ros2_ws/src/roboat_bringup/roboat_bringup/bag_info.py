"""``roboat info DIR``: what ``ros2 bag info`` prints, from the MCAP file's own summary (pure).

The figures come from the .mcap (its statistics, channels, schemas and the ``rosbag2`` metadata
record), not from ``metadata.yaml``, so the command also tells whether the two agree.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.reader import make_reader

from roboat_model.errors import ConfigError


@dataclass(frozen=True)
class TopicInfo:
    name: str
    msg_type: str
    count: int
    serialization_format: str


@dataclass(frozen=True)
class BagInfo:
    path: Path
    size_bytes: int
    ros_distro: str
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple[TopicInfo, ...]
    metadata_yaml_agrees: bool | None  # None: the bag directory has no metadata.yaml


def find_mcap(path: Path) -> Path:
    """The .mcap of a run directory, a bag directory or the file itself."""
    path = Path(path)
    if path.is_file() and path.suffix == ".mcap":
        return path
    for directory in (path / "bag", path):
        found = sorted(directory.glob("*.mcap")) if directory.is_dir() else []
        if found:
            return found[0]
    raise ConfigError("info", f"{path}: no .mcap here (give a run directory, its bag/ or the .mcap)")


def read_info(path: Path) -> BagInfo:
    mcap_path = find_mcap(path)
    with open(mcap_path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise ConfigError("info", f"{mcap_path}: no summary (an unfinished bag: `roboat report` repairs it)")
        records = {r.name: r.metadata for r in reader.iter_metadata()}
    stats = summary.statistics
    topics = tuple(sorted(
        (TopicInfo(ch.topic, summary.schemas[ch.schema_id].name if ch.schema_id in summary.schemas else "",
                   stats.channel_message_counts.get(ch.id, 0), ch.message_encoding)
         for ch in summary.channels.values()),
        key=lambda t: t.name,
    ))
    agrees = None
    metadata_yaml = mcap_path.parent / "metadata.yaml"
    if metadata_yaml.exists():
        info = (yaml.safe_load(metadata_yaml.read_text()) or {}).get("rosbag2_bagfile_information", {})
        counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info.get("topics_with_message_count", [])}
        agrees = info.get("message_count") == stats.message_count and counts == {t.name: t.count for t in topics}
    return BagInfo(mcap_path, mcap_path.stat().st_size, records.get("rosbag2", {}).get("ROS_DISTRO", ""),
                   stats.message_start_time, stats.message_end_time, stats.message_count, topics, agrees)


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"


def _when(ns: int) -> str:
    return f"{time.strftime('%b %d %Y %H:%M:%S', time.gmtime(ns // 1_000_000_000))}.{ns % 1_000_000_000:09d} " \
           f"({ns / 1e9:.9f})"


def format_info(info: BagInfo) -> str:
    """The text ``ros2 bag info`` prints (its field names and order), and the metadata check."""
    lines = [
        f"Files:             {info.path.name}",
        f"Bag size:          {_size(info.size_bytes)}",
        "Storage id:        mcap",
        f"ROS Distro:        {info.ros_distro or 'unknown'}",
        f"Duration:          {(info.end_ns - info.start_ns) / 1e9:.9f}s",
        f"Start:             {_when(info.start_ns)}",
        f"End:               {_when(info.end_ns)}",
        f"Messages:          {info.message_count}",
    ]
    width = max((len(t.name) for t in info.topics), default=0)
    for k, t in enumerate(info.topics):
        head = "Topic information: " if k == 0 else " " * 19
        lines.append(f"{head}Topic: {t.name:<{width}} | Type: {t.msg_type} | Count: {t.count} | "
                     f"Serialization Format: {t.serialization_format}")
    if info.metadata_yaml_agrees is not None:
        lines.append(f"metadata.yaml:     {'agrees with the .mcap' if info.metadata_yaml_agrees else 'DIFFERS from the .mcap'}")
    return "\n".join(lines)
