"""Where node processes leave what the orchestrator checks after a run (pure)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path
from typing import Any, Callable

# The orchestrator sets this in every child's environment: the run's stats directory.
STATS_DIR_ENV = "ROBOAT_STATS_DIR"
# The orchestrator's last word before SIGKILL to a process that never reached its clean-up; the
# nodes' runner dumps every thread's stack to its log on it (faulthandler's handler is C: it runs
# also when the main thread is held in C++, where no Python signal handler does).
STACK_DUMP_SIGNAL = signal.SIGUSR1


def stats_dir() -> Path | None:
    value = os.environ.get(STATS_DIR_ENV)
    return Path(value) if value else None


def write_json_atomic(path: Path, data: Any, indent: int = 2, sort_keys: bool = False,
                      default: Callable[[Any], Any] | None = None) -> Path:
    """Write ``data`` as JSON to ``path`` so that a reader finds the whole new file or the old one
    (or none), never a truncated one: into a temporary file beside it, flushed to disk, then
    renamed over it. If writing fails (a full disk: OSError ENOSPC) the temporary file is removed
    and the error raised; ``path`` is untouched."""
    path = Path(path)
    text = json.dumps(data, indent=indent, sort_keys=sort_keys, default=default) + "\n"  # before opening: a bad value leaves nothing
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_stats(name: str, data: Any) -> Path | None:
    """Write ``<stats dir>/<name>.json`` atomically (nothing without a stats dir)."""
    directory = stats_dir()
    if directory is None:
        return None
    directory.mkdir(parents=True, exist_ok=True)
    return write_json_atomic(directory / f"{name}.json", data, indent=1, sort_keys=True)


# <stats dir>/<process>.cleanup.json, written by the nodes' runner once on_shutdown, the exit flush
# and the message counts are done, just before DDS is torn down: {"exit_code": what it will return}.
CLEANUP_MARKER = "cleanup"


def write_cleanup_marker(process_name: str, exit_code: int) -> Path | None:
    return write_stats(f"{process_name}.{CLEANUP_MARKER}", {"exit_code": int(exit_code)})


def cleanup_exit_code(directory: Path, process_name: str) -> int | None:
    """The exit code a process was about to return when its clean-up was done; None if it never
    got that far (or the marker is unreadable)."""
    try:
        data = json.loads((Path(directory) / f"{process_name}.{CLEANUP_MARKER}.json").read_text())
        return int(data["exit_code"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
