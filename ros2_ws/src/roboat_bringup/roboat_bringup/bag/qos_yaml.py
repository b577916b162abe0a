"""QoS profiles as rosbag2 v9 writes them (``offered_qos_profiles``)."""

from __future__ import annotations

from typing import Any

import yaml

# rmw enum values (rmw/types.h) -> the lower-case names of rosbag2 metadata v9
HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"}
LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"}
# rmw's "infinite" duration as Jazzy's rosbag2 records it: RMW_DURATION_INFINITE (rmw/time.h),
# not Foxy's Fast DDS value {2147483647, 4294967295}, which rosbag2 reads only as a legacy alias
INFINITE = {"sec": 9223372036, "nsec": 854775807}


def duration(sec: int, nsec: int, infinite: bool) -> dict[str, int]:
    return dict(INFINITE) if infinite else {"sec": int(sec), "nsec": int(nsec)}


def qos_dict(
    history: int, depth: int, reliability: int, durability: int, liveliness: int = 1,
    deadline: dict[str, int] | None = None, lifespan: dict[str, int] | None = None,
    lease: dict[str, int] | None = None,
) -> dict[str, Any]:
    return {
        "history": HISTORY.get(history, "unknown"),
        "depth": int(depth),
        "reliability": RELIABILITY.get(reliability, "unknown"),
        "durability": DURABILITY.get(durability, "unknown"),
        "deadline": deadline or dict(INFINITE),
        "lifespan": lifespan or dict(INFINITE),
        "liveliness": LIVELINESS.get(liveliness, "unknown"),
        "liveliness_lease_duration": lease or dict(INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def dump(profiles: list[dict[str, Any]]) -> str:
    """The YAML string rosbag2 stores in MCAP channel metadata."""
    return yaml.safe_dump(profiles, default_flow_style=False, sort_keys=False).strip() if profiles else ""
