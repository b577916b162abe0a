"""Fast DDS shared-memory files whose owner is gone, removed (pure: files only, no ROS).

Every Fast DDS participant opens a segment (``fastrtps_<16 hex>``, the team's profile makes it
4 MiB) and every reader a port (``fastrtps_port<N>``, with ``sem.fastrtps_port<N>_mutex``); each
holds an exclusive ``flock`` on the file's ``_el`` lock file for as long as the process lives. A
process that exits without its DDS teardown (SIGKILL, or the bounded teardown's exit after its
clean-up marker, ``roboat_runtime.ros.runner``) leaves them in ``/dev/shm``, which is memory: about
44 MB a canal65 run. A lock file nobody holds marks such a leftover, the rule of Fast DDS's own
``fastdds shm clean``; the orchestrator applies it once its processes have exited.
"""

from __future__ import annotations

import fcntl
import os
import re
import time
from pathlib import Path

SHM_DIR = Path("/dev/shm")
_SEGMENT_LOCK = re.compile(r"^fastrtps_[0-9a-z]{16}_el$")
_PORT_LOCK = re.compile(r"^fastrtps_port\d{1,5}_el$")
# a lock file is made and locked in one step of its owner's start; one this young is left alone
MIN_AGE_S = 5.0


def is_held(lock: Path) -> bool:
    """Whether a live process holds ``lock`` (an exclusive flock fails)."""
    try:
        with open(lock, "ab") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    return False


def leftover_files(lock: Path) -> list[Path]:
    """The files of the segment or port that ``lock`` guards, the lock file last."""
    base = lock.name[: -len("_el")]
    files = [lock.with_name(base)]
    if _PORT_LOCK.match(lock.name):
        files.append(lock.with_name(f"sem.{base}_mutex"))
    return [*files, lock]


def remove_leftovers(shm_dir: Path = SHM_DIR, min_age_s: float = MIN_AGE_S,
                     now: float | None = None) -> tuple[int, int]:
    """Remove every Fast DDS segment and port in ``shm_dir`` whose lock nobody holds and that is
    older than ``min_age_s``; (segments and ports removed, bytes freed). Files another user may not
    remove, or that went away meanwhile, are skipped."""
    now = time.time() if now is None else now
    removed = freed = 0
    try:
        names = os.listdir(shm_dir)
    except OSError:
        return 0, 0
    for name in names:
        if not (_SEGMENT_LOCK.match(name) or _PORT_LOCK.match(name)):
            continue
        lock = shm_dir / name
        try:
            if now - lock.stat().st_mtime < min_age_s or is_held(lock):
                continue
        except OSError:
            continue
        size = 0
        for path in leftover_files(lock):
            try:
                size += path.stat().st_size
                path.unlink()
            except OSError:
                pass
        removed += 1
        freed += size
    return removed, freed
