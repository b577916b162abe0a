"""Counting rejected input, and saying so at most once per second per source."""

from __future__ import annotations

import time
from collections import Counter
from typing import Callable


class RejectCounter:
    """``reject(source, reason)`` counts and returns the message to log, or None when the same
    source was logged less than ``interval_s`` ago (wall-clock, so a flood stays quiet)."""

    def __init__(self, interval_s: float = 1.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.interval_s = interval_s
        self.counts: Counter[str] = Counter()
        self._last_logged: dict[str, float] = {}
        self._clock = clock

    def reject(self, source: str, reason: str) -> str | None:
        self.counts[source] += 1
        now = self._clock()
        last = self._last_logged.get(source)
        if last is not None and now - last < self.interval_s:
            return None
        self._last_logged[source] = now
        return f"rejected {source}: {reason} ({self.counts[source]} rejected so far)"

    @property
    def total(self) -> int:
        return sum(self.counts.values())
