"""The nodes' process runner (roboat_runtime.ros.runner.run_nodes) under the orchestrator's stop:
SIGINT ends the spin and runs the clean-up, which leaves its marker; a process that hangs says
where when SIGTERM comes."""

from __future__ import annotations

import os
import signal
import sys
import time

from roboat_bringup.orchestrator import exit_problem
from roboat_bringup.process import ManagedProcess
from roboat_runtime.ros.runner import TEARDOWN_MAX_S
from roboat_runtime.run_stats import STATS_DIR_ENV, cleanup_exit_code

CHILD = """
import sys, time
from rclpy.node import Node
from roboat_runtime.ros.runner import run_nodes

MODE = sys.argv[1]


class Probe(Node):
    def __init__(self):
        super().__init__("runner_probe")
        if MODE == "hang-in-callback":
            self.create_timer(0.05, self.stuck_callback)
        print("ready", flush=True)

    def stuck_callback(self):
        print("in the callback", flush=True)
        time.sleep(600)  # stands for a call into C++ that never returns: the spin never ends

    def on_shutdown(self):
        print("on_shutdown ran", flush=True)
        if MODE == "hang-in-clean-up":
            time.sleep(60)  # stands for a clean-up that never returns

    def destroy_node(self):
        if MODE == "hang-in-teardown":
            print("tearing down", flush=True)
            time.sleep(60)  # stands for a DDS teardown that never returns
        super().destroy_node()


sys.exit(run_nodes([Probe], MODE, args=[]))
"""


def _wait_for(log, text: str, timeout_s: float = 30.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if text in log.read_text():
            return True
        time.sleep(0.02)
    return False


def _spawn(tmp_path, mode: str) -> ManagedProcess:
    env = dict(os.environ) | {STATS_DIR_ENV: str(tmp_path / "stats")}
    p = ManagedProcess(mode, [sys.executable, "-c", CHILD, mode], env, tmp_path / f"{mode}.log")
    assert _wait_for(p.log_path, "ready"), p.log_path.read_text()
    return p


def _interrupt_and_kill(p: ManagedProcess, reached: str, timeouts=(0.5, 3.0)) -> tuple[int, str]:
    os.killpg(p.pid, signal.SIGINT)
    assert _wait_for(p.log_path, reached), p.log_path.read_text()
    code = p.stop(timeouts=timeouts)  # its SIGINT is ignored now; SIGTERM dumps; SIGKILL ends it
    return code, p.log_path.read_text()


def test_sigint_runs_the_clean_up_marks_it_and_exits_zero(tmp_path):
    p = _spawn(tmp_path, "clean")
    code = p.stop(timeouts=(15.0, 3.0))  # generous: a loaded machine must not turn SIGINT into SIGTERM
    log = p.log_path.read_text()
    assert code == 0 and not p.killed_by_us, log
    assert "on_shutdown ran" in log
    assert cleanup_exit_code(tmp_path / "stats", "clean") == 0
    assert exit_problem(p, code, 0) is None


def test_a_hung_clean_up_dumps_its_stacks_at_sigterm_and_fails_the_run(tmp_path):
    p = _spawn(tmp_path, "hang-in-clean-up")
    code, log = _interrupt_and_kill(p, "on_shutdown ran")
    assert code == -signal.SIGKILL and p.killed_by_us, log
    # faulthandler's dump: the hanging frame, inside the runner's clean-up
    assert "most recent call first" in log and "in on_shutdown" in log and "in run_nodes" in log, log
    marker = cleanup_exit_code(tmp_path / "stats", "hang-in-clean-up")
    assert marker is None  # it never finished its clean-up: its last samples may be missing
    kind, message = exit_problem(p, code, marker)
    assert kind == "failure"
    assert message.startswith("[hang-in-clean-up] killed by SIGKILL: it did not exit within 3.5 s of SIGINT")
    assert str(p.log_path) in message


def test_a_hang_in_teardown_ends_the_process_with_its_clean_up_code_without_waiting(tmp_path):
    p = _spawn(tmp_path, "hang-in-teardown")
    os.killpg(p.pid, signal.SIGINT)
    assert _wait_for(p.log_path, "tearing down"), p.log_path.read_text()
    started = time.monotonic()
    code = p.stop(timeouts=(15.0, 3.0))  # it must end itself well inside SIGINT's allowance
    waited_s = time.monotonic() - started
    log = p.log_path.read_text()
    assert code == 0 and not p.killed_by_us, log
    assert waited_s < TEARDOWN_MAX_S + 5.0, (waited_s, log)
    assert f"DDS teardown took longer than {TEARDOWN_MAX_S:g} s; exiting without it" in log
    assert cleanup_exit_code(tmp_path / "stats", "hang-in-teardown") == 0
    assert exit_problem(p, code, 0) is None


def test_a_process_killed_after_its_clean_up_is_only_a_warning(tmp_path, monkeypatch):
    monkeypatch.setattr("roboat_bringup.process.STACK_DUMP_WAIT_S", 0.0)
    p = _spawn(tmp_path, "clean")
    code = p.stop(timeouts=(0.0, 0.0))  # no time for anything: SIGKILL straight away
    assert code == -signal.SIGKILL and p.killed_by_us
    kind, message = exit_problem(p, code, 0)  # as if its marker had been written
    assert kind == "warning" and "the run's data is complete" in message
    kind, _ = exit_problem(p, code, None)  # without the marker its last data may be missing
    assert kind == "failure"


def test_the_clean_up_guard_falls_back_to_ignoring_sigterm_without_a_stderr_descriptor(monkeypatch):
    import faulthandler
    import io

    from roboat_runtime.ros.runner import guard_clean_up

    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # embedded use: no file descriptor to dump to
    try:
        guard_clean_up()
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
    finally:
        faulthandler.unregister(signal.SIGTERM)
        for sig, handler in before.items():
            signal.signal(sig, handler)


def test_a_process_stuck_in_a_callback_dumps_its_stacks_before_sigkill(tmp_path):
    p = _spawn(tmp_path, "hang-in-callback")
    assert _wait_for(p.log_path, "in the callback"), p.log_path.read_text()
    code = p.stop(timeouts=(0.5, 0.5))
    log = p.log_path.read_text()
    assert code == -signal.SIGKILL and p.cleanup_seen_s is None, log
    assert "stuck_callback" in log and "(most recent call first)" in log  # where it was held
