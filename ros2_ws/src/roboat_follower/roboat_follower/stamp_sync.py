"""Pairing messages by stamp: the follower computes when it holds every input with the same new
stamp t_k (docs/interfaces.md, step 3 of the control cycle).

Stamps are integer nanoseconds and are matched exactly. A stamp completes when every key holds a
value for it; it must be newer than the last stamp handed out, so each stamp is handed out at most
once and in increasing order (one command per stamp). Older, never-completed stamps are then
handed out first if they hold the ``required`` keys (a lost optional message must not cost a
command) and dropped otherwise. ``expire`` hands out a stamp that holds the required keys but has
waited ``grace_s`` (wall clock, passed in by the caller) for the others: the only place time
matters, and only when a message was lost.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any, Sequence


@dataclass(frozen=True)
class Match:
    stamp_ns: int
    values: dict[str, Any]  # key -> value; optional keys may be missing when not complete
    complete: bool


class StampMatcher:
    def __init__(self, keys: Sequence[str], required: Sequence[str] | None = None,
                 grace_s: float = 0.5, depth: int = 16) -> None:
        self.keys = tuple(keys)
        self.required = tuple(required if required is not None else keys)
        if not set(self.required) <= set(self.keys):
            raise ValueError("required keys must be among the keys")
        self.grace_s = grace_s
        self.depth = depth
        self.last_done_ns: int | None = None
        self.counts: Counter[str] = Counter()  # "old", "dropped", "late" (handed out incomplete)
        self._pending: dict[int, dict[str, Any]] = {}
        self._ready_since: dict[int, float] = {}  # stamp -> wall time its required keys were all in

    def offer(self, key: str, stamp_ns: int, value: Any, wall_s: float = 0.0) -> list[Match]:
        if key not in self.keys:
            raise KeyError(key)
        if self.last_done_ns is not None and stamp_ns <= self.last_done_ns:
            self.counts["old"] += 1
            return []
        slot = self._pending.setdefault(stamp_ns, {})
        slot[key] = value
        if stamp_ns not in self._ready_since and all(k in slot for k in self.required):
            self._ready_since[stamp_ns] = wall_s
        if len(slot) == len(self.keys):
            return self._hand_out(stamp_ns)
        while len(self._pending) > self.depth:
            self._forget(min(self._pending))
            self.counts["dropped"] += 1
        return []

    def expire(self, wall_s: float) -> list[Match]:
        """Hand out the newest stamp whose required keys have waited ``grace_s`` for the rest."""
        due = [s for s, t in self._ready_since.items() if wall_s - t >= self.grace_s]
        return self._hand_out(max(due)) if due else []

    @property
    def pending_stamps(self) -> list[int]:
        return sorted(self._pending)

    def _hand_out(self, stamp_ns: int) -> list[Match]:
        out = []
        for older in sorted(s for s in self._pending if s < stamp_ns):
            if older in self._ready_since:
                out.append(Match(older, dict(self._pending[older]), False))
            else:
                self.counts["dropped"] += 1
            self._forget(older)
        values = self._pending[stamp_ns]
        out.append(Match(stamp_ns, dict(values), len(values) == len(self.keys)))
        self.counts["late"] += sum(1 for m in out if not m.complete)
        self._forget(stamp_ns)
        self.last_done_ns = stamp_ns
        return out

    def _forget(self, stamp_ns: int) -> None:
        self._pending.pop(stamp_ns, None)
        self._ready_since.pop(stamp_ns, None)
