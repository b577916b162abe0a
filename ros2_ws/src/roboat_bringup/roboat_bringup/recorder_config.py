"""Parameters of the recorder node (pure)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ParamSpec

PARAM_SPECS = [
    ParamSpec("output_dir", "", "bag directory to create (rosbag2 layout: metadata.yaml + <dir>_0.mcap)",
              role="derived"),
    ParamSpec("topics", [], "topics to subscribe before they appear, as 'name|pkg/msg/Type'", item=str,
              role="derived"),
    ParamSpec("control_rate_hz", 10.0, "the team's control rate: in simulated time a header stamp up to one "
              "period ahead of the bag's clock when the message was sent is its publish time", "Hz",
              min=0.1, max=1000.0, role="team"),
    ParamSpec("record_all", True, "also record every other topic that appears (like ros2 bag record -a)"),
    ParamSpec("exclude", ["/parameter_events"], "topic names (exact) or prefixes ending in '/' never recorded "
              "(parameters are in the run manifest)", item=str),
    ParamSpec("discovery_period_s", 0.5, "how often to look for new topics", "s", min=0.05, max=10.0, advanced=True),
    ParamSpec("flush_period_s", 1.0, "chunks reach the disk at least this often (bounds loss on a crash)", "s",
              min=0.05, max=60.0, advanced=True),
    ParamSpec("queue_depth", 1000, "subscription queue depth (keep_last)", "messages", min=10, max=100000,
              advanced=True),
]


@dataclass(frozen=True)
class RecorderConfig:
    output_dir: str
    topics: tuple[tuple[str, str], ...]
    control_rate_hz: float
    record_all: bool
    exclude: tuple[str, ...]
    discovery_period_s: float
    flush_period_s: float
    queue_depth: int

    def excluded(self, name: str) -> bool:
        return any(name == e or (e.endswith("/") and name.startswith(e)) for e in self.exclude)


def recorder_config(values: dict[str, Any]) -> RecorderConfig:
    if not values["output_dir"]:
        raise ConfigError("recorder.output_dir", "required")
    topics = []
    for entry in values["topics"]:
        name, sep, msg_type = entry.partition("|")
        if not sep or not name.startswith("/") or msg_type.count("/") != 2:
            raise ConfigError("recorder.topics", f"expected '/name|pkg/msg/Type', got {entry!r}")
        topics.append((name, msg_type))
    return RecorderConfig(
        values["output_dir"], tuple(topics), values["control_rate_hz"], values["record_all"], tuple(values["exclude"]),
        values["discovery_period_s"], values["flush_period_s"], values["queue_depth"],
    )
