"""Free ROS_DOMAIN_IDs, held by file locks so concurrent runs and tests never share a domain.

``scripts/lib/env.sh`` uses the same lock files from bash. A lock lives as long as the returned
:class:`DomainLease` (and any child process that inherited its file descriptor).
"""

from __future__ import annotations

import fcntl
import os
from dataclasses import dataclass
from pathlib import Path

LOCK_DIR = Path(os.environ.get("ROBOAT_DOMAIN_LOCK_DIR", "/tmp/roboat-domain-locks"))
DOMAIN_RANGE = range(1, 101)  # 0 is everyone's default; above ~101 ports collide on Linux


@dataclass
class DomainLease:
    domain_id: int
    _fd: int

    def release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _try_lock(domain_id: int) -> DomainLease | None:
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    fd = os.open(LOCK_DIR / f"{domain_id}.lock", os.O_WRONLY | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return DomainLease(domain_id, fd)


def lease_domain(preferred: int | None = None) -> DomainLease:
    """Lock ``preferred`` (error if taken) or a random free id in 1..100."""
    if preferred is not None:
        lease = _try_lock(preferred)
        if lease is None:
            raise RuntimeError(f"ROS_DOMAIN_ID {preferred} is in use by another roboat run on this machine")
        return lease
    # Scan from a pid-dependent start (no random generator): concurrent processes rarely race for
    # the same id, and the flock settles it when they do.
    ids = list(DOMAIN_RANGE)
    start = os.getpid() % len(ids)
    ids = ids[start:] + ids[:start]
    for domain_id in ids:
        if domain_id == _env_domain():
            continue
        lease = _try_lock(domain_id)
        if lease is not None:
            return lease
    raise RuntimeError(f"no free ROS_DOMAIN_ID in 1..100 (all locked under {LOCK_DIR})")


def _env_domain() -> int | None:
    value = os.environ.get("ROS_DOMAIN_ID", "")
    return int(value) if value.isdigit() else None
