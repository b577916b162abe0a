"""The progress line: sim time, real-time factor, live tracking error (pure formatting)."""

from __future__ import annotations

import sys
import time
from typing import IO


class Progress:
    def __init__(self, duration_s: float, stream: IO[str] = sys.stdout, period_s: float = 5.0) -> None:
        self.duration_s = duration_s
        self.stream = stream
        self.live = hasattr(stream, "isatty") and stream.isatty()
        self.period_s = period_s
        self._started = time.monotonic()
        self._last_print = 0.0

    def restart(self) -> None:
        """Count wall time from now (the plant's start), not from the team's spawning."""
        self._started = time.monotonic()

    def line(self, sim_s: float | None, error_m: float | None) -> str:
        wall = time.monotonic() - self._started
        sim = sim_s or 0.0
        rtf = sim / wall if wall > 0 else 0.0
        err = "  --" if error_m is None else f"{error_m:5.3f}"
        return f"t = {sim:7.1f} / {self.duration_s:.0f} s   rtf {rtf:5.1f}   position error {err} m"

    def update(self, sim_s: float | None, error_m: float | None, force: bool = False) -> None:
        now = time.monotonic()
        if self.live:
            if force or now - self._last_print >= 0.2:
                self.stream.write("\r" + self.line(sim_s, error_m) + "   ")
                self.stream.flush()
                self._last_print = now
        elif force or now - self._last_print >= self.period_s:
            self.stream.write(self.line(sim_s, error_m) + "\n")
            self.stream.flush()
            self._last_print = now

    def finish(self) -> None:
        if self.live:
            self.stream.write("\n")
            self.stream.flush()
