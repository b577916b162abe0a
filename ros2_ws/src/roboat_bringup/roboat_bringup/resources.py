"""Peak memory of a run's processes, sampled in the background."""

from __future__ import annotations

import threading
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
