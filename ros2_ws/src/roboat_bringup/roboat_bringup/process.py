"""Child processes the way ros2/launch's ExecuteLocal runs them.

* Each child runs in its own session (its own process group), so a signal to the orchestrator's
  terminal does not reach it directly and its whole group can be stopped.
* Output: every line is prefixed ``[name]`` on the terminal (optional; a shared
  :class:`roboat_bringup.echo.NodeEcho` folds a team's identical start-up lines) and kept verbatim
  in ``logs/<name>.log``.
* :meth:`ManagedProcess.stop`: SIGINT, wait; SIGTERM, wait; SIGKILL - to the whole process group;
  safe to call twice and from several threads. A process that says its clean-up is done
  (``cleanup_done``, the runner's marker: only DDS teardown is left, its data delivered) gets
  ``teardown_grace`` from then on (``teardown_grace_s``: by the nodes it hosts), not the rest of
  SIGINT's allowance, which is for the exit flush.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO, Callable, Sequence

from roboat_bringup.echo import NodeEcho
from roboat_runtime.run_stats import STACK_DUMP_SIGNAL

# after SIGINT, after SIGTERM; then SIGKILL. SIGINT's allowance covers a node's exit flush, which
# waits up to FLUSH_MAX_S (30 s) while a lagging recorder catches up (roboat_runtime.ros.node)
STOP_TIMEOUTS_S = (33.0, 3.0)
# after the clean-up marker: the runner's own bound on DDS teardown (TEARDOWN_MAX_S, 2 s) and a
# margin, and more for each node the process hosts (canal65's processes host 18 nodes each, and
# SIGTERM in the middle of their teardown has ended two of them with SIGSEGV); a teardown that
# blocks in the middleware with the interpreter's lock held cannot end itself, and waiting the
# whole SIGINT allowance for it was most of a stop's time
TEARDOWN_GRACE_S = 3.0
# a process that ignored SIGINT and SIGTERM before its clean-up gets STACK_DUMP_SIGNAL (its
# stacks into its log), this long to write them, then SIGKILL
STACK_DUMP_WAIT_S = 1.0
TEARDOWN_GRACE_PER_NODE_S = 0.5


def teardown_grace_s(nodes: int) -> float:
    return TEARDOWN_GRACE_S + TEARDOWN_GRACE_PER_NODE_S * nodes
POLL_S = 0.05  # how often stop() looks at a process it waits for
# a team stopped before it ran (no plant step yet) has nothing to flush: a node still building
# (the leader's NMPC takes up to 20 s on a loaded machine) is not waited for
EARLY_STOP_TIMEOUTS_S = (2.0, 1.0)


class ManagedProcess:
    def __init__(
        self,
        name: str,
        argv: Sequence[str],
        env: dict[str, str],
        log_path: Path,
        echo: IO[str] | NodeEcho | None = None,
        cwd: Path | None = None,
        preexec: Callable[[], None] | None = None,
        cleanup_done: Callable[[], bool] | None = None,
        teardown_grace: float = TEARDOWN_GRACE_S,
    ) -> None:
        self.name = name
        self._cleanup_done = cleanup_done or (lambda: False)
        self.teardown_grace_s = teardown_grace
        self.argv = list(argv)
        self.log_path = Path(log_path)
        if echo is not None and not isinstance(echo, NodeEcho):
            echo = NodeEcho(echo)
            echo.end_startup()  # a stream of its own: nothing to fold with
        self._echo = echo
        self._lock = threading.Lock()
        self._log_lock = threading.Lock()
        self.stopped_by_us = False
        self.killed_after_s: float | None = None  # stop() sent SIGKILL this long after its SIGINT
        self.cleanup_seen_s: float | None = None  # stop() saw the clean-up marker this long after its SIGINT
        self.stop_s: float | None = None  # SIGINT to exit
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "w", buffering=1)
        self.proc = subprocess.Popen(
            self.argv,
            env=env,
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            preexec_fn=preexec,
            text=True,
            bufsize=1,
        )
        self.pid = self.proc.pid
        self._reader = threading.Thread(target=self._pump, name=f"out-{name}", daemon=True)
        self._reader.start()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        log_ok = True
        for line in self.proc.stdout:
            if log_ok:
                try:
                    self._log.write(line)
                except OSError as err:  # a full disk: the echo goes on, the process is not blocked
                    log_ok = False
                    print(f"roboat: [{self.name}] log {self.log_path} stopped: {err.strerror or err}",
                          file=sys.stderr, flush=True)
            if self._echo is not None:
                self._echo.write(self.name, line)
        self._close_log()

    def _close_log(self) -> None:
        with self._log_lock:
            if self._log.closed:
                return
            try:
                self._log.close()
            except OSError:  # what a full disk kept from being written is lost; the run says why
                pass

    @property
    def killed_by_us(self) -> bool:
        """stop() had to send SIGKILL: SIGINT and SIGTERM did not end the process."""
        return self.killed_after_s is not None

    def poll(self) -> int | None:
        return self.proc.poll()

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    def _signal(self, sig: int) -> None:
        try:
            os.killpg(self.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def _wait_stopping(self, timeout: float, started: float) -> bool:
        """Wait up to ``timeout`` for the exit; True if it exited. Cut short TEARDOWN_GRACE_S
        after the clean-up marker appeared."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                return True
            if self._cleanup_done():
                if self.cleanup_seen_s is None:
                    self.cleanup_seen_s = time.monotonic() - started
                end = min(end, started + self.cleanup_seen_s + self.teardown_grace_s)
            time.sleep(POLL_S)
        return self.proc.poll() is not None

    def stop(self, timeouts: tuple[float, float] = STOP_TIMEOUTS_S) -> int:
        """Stop the process group: SIGINT -> SIGTERM -> SIGKILL. Returns the exit code."""
        with self._lock:
            if self.proc.poll() is None:
                self.stopped_by_us = True
                started = time.monotonic()
                for sig, timeout in ((signal.SIGINT, timeouts[0]), (signal.SIGTERM, timeouts[1])):
                    self._signal(sig)
                    if self._wait_stopping(timeout, started):
                        break
                if self.proc.poll() is None:
                    # the allowance it had: SIGINT's and SIGTERM's, or its teardown's grace
                    self.killed_after_s = (sum(timeouts) if self.cleanup_seen_s is None
                                           else round(min(sum(timeouts), self.cleanup_seen_s + self.teardown_grace_s), 1))
                    if self.cleanup_seen_s is None and catches(self.pid, STACK_DUMP_SIGNAL):
                        self._signal(STACK_DUMP_SIGNAL)  # never reached its clean-up: its stacks first
                        self._wait_stopping(STACK_DUMP_WAIT_S, started)
                    self._signal(signal.SIGKILL)
                    self.proc.wait()
                self.stop_s = time.monotonic() - started
            # the group may hold grandchildren even after the leader exited
            self._signal(signal.SIGKILL)
            self._reader.join(timeout=2.0)
            self._close_log()
            return self.proc.returncode

    def wait(self, timeout: float | None = None) -> int | None:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None


def catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (Linux: SigCgt of /proc/PID/status); a
    process without one would be ended by it instead."""
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) >> (int(sig) - 1) & 1)
    except (OSError, ValueError):
        pass
    return False


def stop_all(processes: Sequence[ManagedProcess], timeouts: tuple[float, float] = STOP_TIMEOUTS_S) -> dict[str, int]:
    """Stop several processes concurrently (a whole team stops in one timeout, not N)."""
    codes: dict[str, int] = {}
    threads = []
    for p in processes:
        t = threading.Thread(target=lambda p=p: codes.__setitem__(p.name, p.stop(timeouts)), daemon=True)
        t.start()
        threads.append(t)
    for t in threads:
        t.join()
    return codes


def python_argv(module: str, *args: str) -> list[str]:
    return [sys.executable, "-m", module, *args]


def describe_stop(process: ManagedProcess, code: int | None) -> str:
    """``describe_exit``, and for a process stop() had to kill, how long it was given and where its
    stacks are (the nodes' runner dumps them to its log at SIGTERM)."""
    text = describe_exit(code)
    if process.killed_after_s is not None and getattr(process, "cleanup_seen_s", None) is not None:
        text += (f": its clean-up was done {process.cleanup_seen_s:.1f} s after SIGINT, its DDS teardown did not "
                 f"end within {process.teardown_grace_s:g} s more; the stacks it dumped at SIGTERM are in "
                 f"{process.log_path}")
    elif process.killed_after_s is not None:
        text += (f": it did not exit within {process.killed_after_s:g} s of SIGINT; the stacks it dumped at "
                 f"SIGUSR1 before SIGKILL are in {process.log_path}")
    return text


def describe_exit(code: int | None) -> str:
    if code is None:
        return "running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"
