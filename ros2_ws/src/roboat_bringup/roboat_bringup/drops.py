"""Did the recorder get everything the publishers sent? (pure)"""

from __future__ import annotations

import json
from pathlib import Path


def count_drops(stats_dir: Path, *other_stats_dirs: Path) -> tuple[int | None, dict[str, int]]:
    """(total dropped, {topic: dropped}) from the processes' ``*.published.json`` and the
    recorder's ``recorder.received.json``; None when the recorder left no count. A team over
    several hosts: the recorder's host's ``stats_dir`` and the other hosts' (``other_stats_dirs``)."""
    received_path = Path(stats_dir) / "recorder.received.json"
    if not received_path.exists():
        return None, {}
    received = json.loads(received_path.read_text())
    published: dict[str, int] = {}
    for path in sorted(p for d in (stats_dir, *other_stats_dirs) for p in Path(d).glob("*.published.json")):
        for topic_name, count in json.loads(path.read_text()).items():
            published[topic_name] = published.get(topic_name, 0) + int(count)
    drops = {
        name: published[name] - received.get(name, 0)
        for name in sorted(published)
        if name in received and published[name] > received.get(name, 0)
    }
    return sum(drops.values()), drops
