"""Peak memory of a run's processes, sampled in the background."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Callable

import psutil


class RssSampler:
    """Samples the summed RSS of the given pids (plus this process) every ``period_s``, and the
    CPU time each one used (user + system, seconds; the last sample before it ended)."""

    def __init__(self, pids: Callable[[], list[int]], period_s: float = 0.5) -> None:
        self._pids = pids
        self._period = period_s
        self.peak_total_mb = 0.0
        self.peak_by_pid_mb: dict[int, float] = {}
        self.cpu_s_by_pid: dict[int, float] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rss", daemon=True)

    def start(self) -> "RssSampler":
        self._thread.start()
        return self

    def sample(self) -> None:
        total = 0.0
        for pid in [psutil.Process().pid, *self._pids()]:
            try:
                proc = psutil.Process(pid)
                mb = proc.memory_info().rss / 2**20
                cpu = proc.cpu_times()
                self.cpu_s_by_pid[pid] = cpu.user + cpu.system
            except (psutil.NoSuchProcess, psutil.AccessDenied):
                continue
            total += mb
            self.peak_by_pid_mb[pid] = max(self.peak_by_pid_mb.get(pid, 0.0), mb)
        self.peak_total_mb = max(self.peak_total_mb, total)

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            self.sample()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)


def process_started_monotonic(pid: int | None = None) -> float:
    """When process ``pid`` (default: this one) started, on ``time.monotonic()``'s clock. For
    ``./scripts/roboat`` that is the start of the command: the script execs Python in its own
    process, so its environment set-up counts too. From the kernel's start time in clock ticks
    since boot (``/proc/<pid>/stat``; psutil's create_time adds a boot time rounded to the
    second)."""
    stat = Path(f"/proc/{pid or os.getpid()}/stat").read_text()
    start_ticks = int(stat[stat.rindex(")") + 2:].split()[19])  # field 22, starttime
    age_s = time.clock_gettime(time.CLOCK_BOOTTIME) - start_ticks / os.sysconf("SC_CLK_TCK")
    return time.monotonic() - max(0.0, age_s)
