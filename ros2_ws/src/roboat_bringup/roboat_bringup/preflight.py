"""What a run's files and domain need, checked before anything starts (pure: no rclpy).

``check_out_dir``: the run directory must be new (or an empty directory), creatable and writable,
on a file system with at least MIN_FREE_START_MB free. ``check_domain_id``: an id ROS 2 accepts.
Each refusal is one ConfigError naming the field (``out``, ``domain_id``): the orchestrator prints
one line and exits 2 before it writes anything, so a refused ``--out`` leaves an earlier run in it
byte for byte.

``low_space_reason``: while a run goes on, the file system of its directory keeps at least
MIN_FREE_RUN_MB free; below that the orchestrator stops the run while the bag can still be closed
and the report written (a disk that fills to its last byte leaves truncated files).

``DiskReserve``: RESERVE_MB allocated in the run directory at the start and freed when the run
stops, so that even a disk another process filled to its last byte between two checks leaves the
recorder room to close the bag and the orchestrator room to write run_stats.json and metrics.json.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

from roboat_model.errors import ConfigError

# a parallel3 run writes about 30 MB (bag, logs, report); canal65's 60 s about 150 MB
MIN_FREE_START_MB = 200.0
# enough to close the bag (its summary and index) and write metrics.json and the figures
MIN_FREE_RUN_MB = 50.0
MAX_DOMAIN_ID = 232  # ROS 2's largest ROS_DOMAIN_ID (Fast DDS' port formula); 0 is everyone's default
MB = 1024.0 * 1024.0

FreeBytes = Callable[[Path], float]


def free_bytes(path: Path) -> float:
    return float(shutil.disk_usage(path).free)


def existing_ancestor(path: Path) -> Path:
    """The nearest of ``path`` and its parents that exists."""
    for candidate in (path, *path.parents):
        if candidate.exists() or candidate.is_symlink():
            return candidate
    return Path("/")


def check_out_dir(path: Path, free: FreeBytes = free_bytes, min_free_mb: float = MIN_FREE_START_MB) -> None:
    """ConfigError("out", why) unless ``path`` can become a new run directory."""
    path = Path(path)
    if path.is_dir():
        if any(path.iterdir()):
            raise ConfigError("out", f"{path} exists and is not empty (a run directory is never reused)")
        base = path
    elif path.exists() or path.is_symlink():
        raise ConfigError("out", f"{path} exists and is not a directory")
    else:
        base = existing_ancestor(path.parent)
        if not base.is_dir():
            raise ConfigError("out", f"{path} cannot be created: {base} is not a directory")
    what = "read-only" if base == path else f"read-only at {base}"
    if not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError("out", f"{path} cannot be written: {what} (permissions or a read-only file system)")
    try:  # what access(2) does not see (root on a read-only or immutable directory): an unnamed file
        with tempfile.TemporaryFile(dir=base):
            pass
    except OSError as err:
        raise ConfigError("out", f"{path} cannot be written: {what} ({err.strerror or err})") from None
    free_mb = free(base) / MB
    if free_mb < min_free_mb:
        raise ConfigError("out", f"{path}: only {free_mb:.0f} MB free on its file system, a run needs "
                          f"{min_free_mb:.0f} MB")


def create_out_dir(path: Path) -> None:
    """mkdir -p, its OSError (a race with another writer, a file system that turned read-only) as
    the one-line ConfigError."""
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError("out", f"{path} cannot be created: {err.strerror or err}") from None


RESERVE_MB = 20.0  # a parallel3 bag's summary and index, metrics.json and run_stats.json take under 1 MB
RESERVE_FILE = ".disk_reserve"


class DiskReserve:
    """RESERVE_MB of disk held in ``directory/RESERVE_FILE`` until ``release()`` (safe twice)."""

    def __init__(self, directory: Path, mb: float = RESERVE_MB) -> None:
        self.path = Path(directory) / RESERVE_FILE
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        try:
            os.posix_fallocate(fd, 0, int(mb * MB))
        except OSError as err:
            os.close(fd)
            self.path.unlink(missing_ok=True)
            raise ConfigError("out", f"{directory}: cannot reserve {mb:.0f} MB for the end of the run "
                              f"({err.strerror or err})") from None
        os.close(fd)

    def release(self) -> None:
        self.path.unlink(missing_ok=True)


def check_domain_id(domain_id: int | None) -> None:
    if domain_id is not None and not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise ConfigError("domain_id", f"must be in 0..{MAX_DOMAIN_ID}, got {domain_id}")


def low_space_reason(path: Path, free: FreeBytes = free_bytes, min_free_mb: float = MIN_FREE_RUN_MB) -> str | None:
    """Why the run must stop now (its file system nearly full), or None."""
    try:
        free_mb = free(Path(path)) / MB
    except OSError:
        return None  # the directory went away or cannot be statted: the writers will say so
    if free_mb >= min_free_mb:
        return None
    return (f"the disk of {path} is nearly full ({free_mb:.0f} MB free, below {min_free_mb:.0f} MB): run "
            "stopped so that the bag and report can still be written")
