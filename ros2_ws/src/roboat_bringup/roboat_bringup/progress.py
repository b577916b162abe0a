"""What a run is doing, on the terminal (pure formatting and timing; the orchestrator calls it).

* ``phase(name, detail)``: a start-up or shutdown phase (starting nodes x/y, waiting for the graph,
  the recorder, DDS matches, starting the plant, finalising the bag, report). A new phase is
  printed at once, one that lasts again every ``period_s``, with its time so far, so the start-up
  is never silent for longer than that.
* ``update(sim_s, error_m)`` once the run runs: ``t = 23.4 / 65 s (36 %)   rtf 5.2   ETA 0:08
  position error 0.041 m``. The real-time factor is the run time that passed over the wall time
  that passed *since the run's first sample after ``restart()``*: both clocks over the same span,
  because the run time may count from before the start (a realtime ``--plant none`` run's counts
  from the leader's first estimate, seconds before the team is ready). It shows ``--`` until
  RTF_MIN_WALL_S of wall time have passed. The ETA is the run time left over that rate.

On a terminal the running line is rewritten in place (``\\r``); in a log, a line every ``period_s``.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Callable

RTF_MIN_WALL_S = 0.5  # below this a rate is mostly the jitter of the first samples (5 periods at 10 Hz)
LIVE_PERIOD_S = 0.2  # how often a terminal's running line is rewritten


def gap_text(missing: list[str], total: int, word: str = "ready") -> str:
    """'128/130 ready; e.g. /r12/imu: 0/1 publishers and 1 more': how much is there, the first gap."""
    done = max(0, total - len(missing))
    more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
    return f"{done}/{total} {word}" + (f"; e.g. {missing[0]}{more}" if missing else "")


def clock_text(seconds: float) -> str:
    """'m:ss' (h:mm:ss from an hour)."""
    s = max(0, int(round(seconds)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    def __init__(self, duration_s: float, stream: IO[str] = sys.stdout, period_s: float = 5.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.duration_s = duration_s
        self.stream = stream
        self.live = hasattr(stream, "isatty") and stream.isatty()
        self.period_s = period_s
        self.clock = clock
        self._last_print: float | None = None
        self._phase: str | None = None
        self._phase_started = clock()
        self._base: tuple[float, float] | None = None  # (wall, run time) of the first sample after restart()
        self._open_line = False  # a live line waits for its newline

    # -- phases -----------------------------------------------------------------------------
    def phase_line(self, name: str, detail: str = "") -> str:
        spent = self.clock() - self._phase_started
        since = f" ({spent:.0f} s)" if spent >= 1.0 else ""
        return f"roboat run: {name}{': ' + detail if detail else ''}{since}"

    def phase(self, name: str, detail: str = "") -> None:
        """Say that ``name`` goes on: at once when it is new, else every ``period_s``."""
        now = self.clock()
        if name != self._phase:
            self._phase, self._phase_started = name, now
        elif self._last_print is not None and now - self._last_print < self.period_s:
            return
        self._end_live_line()
        self.stream.write(self.phase_line(name, detail) + "\n")
        self.stream.flush()
        self._last_print = now

    # -- running ----------------------------------------------------------------------------
    def restart(self) -> None:
        """The run starts now (the plant's start): rates and the ETA count from its first sample."""
        self._base = None
        self._phase, self._phase_started = "running", self.clock()
        self._last_print = None

    def rtf(self, sim_s: float | None) -> float | None:
        """Run time over wall time since the first sample after restart(); None while too short."""
        if sim_s is None:
            return None
        now = self.clock()
        if self._base is None:
            self._base = (now, sim_s)
        wall = now - self._base[0]
        return None if wall < RTF_MIN_WALL_S else max(0.0, sim_s - self._base[1]) / wall

    def line(self, sim_s: float | None, error_m: float | None) -> str:
        rtf = self.rtf(sim_s)
        sim = sim_s or 0.0
        share = 100.0 * min(1.0, max(0.0, sim / self.duration_s)) if self.duration_s > 0 else 0.0
        eta = "  --" if not rtf else clock_text(max(0.0, self.duration_s - sim) / rtf)
        rate = "  --" if rtf is None else f"{rtf:5.1f}"
        err = "  --" if error_m is None else f"{error_m:5.3f}"
        return (f"t = {sim:7.1f} / {self.duration_s:.0f} s ({share:3.0f} %)   rtf {rate}   ETA {eta}   "
                f"position error {err} m")

    def update(self, sim_s: float | None, error_m: float | None, force: bool = False) -> None:
        now = self.clock()
        due = self._last_print is None or now - self._last_print >= (LIVE_PERIOD_S if self.live else self.period_s)
        if not (force or due):
            self.rtf(sim_s)  # the first sample sets the base, whether printed or not
            return
        text = self.line(sim_s, error_m)
        if self.live:
            self.stream.write("\r" + text + "   ")
            self._open_line = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self._last_print = now

    def _end_live_line(self) -> None:
        if self._open_line:
            self.stream.write("\n")
            self._open_line = False

    def finish(self) -> None:
        """End the running line (a terminal's) before other lines follow."""
        self._end_live_line()
        self.stream.flush()
