"""rclpy QoS profiles and message classes from the contract's data."""

from __future__ import annotations

import importlib
from functools import lru_cache

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from roboat_runtime.contract import QOS, QosSpec, TopicSpec


def qos_profile(spec: QosSpec | str, reliability: str | None = None) -> QoSProfile:
    if isinstance(spec, str):
        spec = QOS[spec]
    rel = reliability or spec.reliability
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=ReliabilityPolicy.RELIABLE if rel == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local" else DurabilityPolicy.VOLATILE
        ),
    )


@lru_cache(maxsize=None)
def message_class(msg_type: str) -> type:
    """``"sensor_msgs/msg/Imu"`` -> the generated class."""
    pkg, kind, name = msg_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def topic_message_class(spec: TopicSpec) -> type:
    return message_class(spec.msg_type)
