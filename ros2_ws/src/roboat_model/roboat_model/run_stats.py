"""Where node processes leave what the orchestrator checks after a run (pure)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

# The orchestrator sets this in every child's environment: the run's stats directory.
STATS_DIR_ENV = "ROBOAT_STATS_DIR"


def stats_dir() -> Path | None:
    value = os.environ.get(STATS_DIR_ENV)
    return Path(value) if value else None


def write_stats(name: str, data: Any) -> Path | None:
    """Write ``<stats dir>/<name>.json`` atomically (nothing without a stats dir)."""
    directory = stats_dir()
    if directory is None:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True))
    tmp.replace(path)
    return path
