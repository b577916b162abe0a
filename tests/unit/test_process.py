"""Child process control (ExecuteLocal-like): own session, prefixed output, escalating stop."""

import io
import os
import signal
import sys
import time

import pytest

from roboat_bringup.process import ManagedProcess, describe_exit, describe_stop, stop_all

CHILD = """
import signal, sys, time
mode = sys.argv[1]
# what the child inherited: a shell that starts the tests in the background without job control
# hands every child SIGINT ignored (POSIX); the ROS nodes install their own handlers, this child
# starts from Python's default so the test does not depend on how the suite was launched
print("inherited", signal.getsignal(signal.SIGINT), sorted(signal.pthread_sigmask(signal.SIG_BLOCK, [])), flush=True)
signal.signal(signal.SIGINT, signal.default_int_handler)
if mode in ("no-int", "stubborn", "stuck"):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
if mode in ("stubborn", "stuck"):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
if mode == "stuck":  # as the nodes' runner: its stacks on SIGUSR1, from C even if Python is held
    import faulthandler
    faulthandler.register(signal.SIGUSR1, file=sys.stdout, all_threads=True, chain=False)
print("ready", flush=True)
while True:
    time.sleep(0.05)
"""


def _spawn(tmp_path, mode, echo=None):
    p = ManagedProcess(mode, [sys.executable, "-c", CHILD, mode], dict(os.environ), tmp_path / f"{mode}.log", echo=echo)
    deadline = time.monotonic() + 10
    while "ready" not in (tmp_path / f"{mode}.log").read_text() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert "ready" in (tmp_path / f"{mode}.log").read_text(), f"{mode} did not start within 10 s"
    return p


def test_child_runs_in_its_own_session_with_prefixed_output(tmp_path):
    echo = io.StringIO()
    p = _spawn(tmp_path, "polite", echo)
    assert os.getpgid(p.pid) == p.pid != os.getpgid(0)
    started = time.monotonic()
    code = p.stop(timeouts=(15.0, 3.0))  # generous: a loaded machine must not turn SIGINT into SIGTERM
    assert code == -signal.SIGINT, (code, time.monotonic() - started, (tmp_path / "polite.log").read_text())  # KeyboardInterrupt ends Python by SIGINT
    assert "[polite] ready" in echo.getvalue()
    assert "\nready" in (tmp_path / "polite.log").read_text()


def test_stop_escalates_to_sigterm_then_sigkill_and_is_safe_twice(tmp_path):
    no_int = _spawn(tmp_path, "no-int")
    stubborn = _spawn(tmp_path, "stubborn")
    started = time.monotonic()
    codes = stop_all([no_int, stubborn], timeouts=(0.5, 0.5))
    assert codes == {"no-int": -signal.SIGTERM, "stubborn": -signal.SIGKILL}
    assert stubborn.killed_by_us and not no_int.killed_by_us
    assert describe_stop(no_int, codes["no-int"]) == "killed by SIGTERM"
    assert describe_stop(stubborn, codes["stubborn"]).startswith("killed by SIGKILL: it did not exit within 1 s")
    assert time.monotonic() - started < 5.0  # concurrently, not one after the other
    assert stubborn.stop() == -signal.SIGKILL  # second call: same answer, no error
    with pytest.raises(ProcessLookupError):
        os.kill(stubborn.pid, 0)
    assert describe_exit(-signal.SIGKILL) == "killed by SIGKILL" and describe_exit(3) == "exit code 3"


def test_only_our_stop_ending_a_process_after_a_clean_exit_0_clean_up_is_a_warning(tmp_path):
    from types import SimpleNamespace

    from roboat_bringup.orchestrator import exit_problem

    killed = SimpleNamespace(name="r1", stopped_by_us=True, killed_by_us=True, killed_after_s=8.0,
                             log_path=tmp_path / "r1.log")
    terminated = SimpleNamespace(name="r3", stopped_by_us=True, killed_by_us=False, killed_after_s=None,
                                 log_path=tmp_path / "r3.log")
    crashed = SimpleNamespace(name="r2", stopped_by_us=False, killed_by_us=False, killed_after_s=None,
                              log_path=tmp_path / "r2.log")
    assert exit_problem(killed, 0, 0) is None
    assert exit_problem(killed, -signal.SIGKILL, 0)[0] == "warning"
    assert exit_problem(terminated, -signal.SIGTERM, 0)[0] == "warning"  # ended by our SIGTERM in teardown
    assert exit_problem(killed, -signal.SIGKILL, 1)[0] == "failure"  # a callback had crashed
    assert exit_problem(killed, -signal.SIGKILL, None)[0] == "failure"  # clean-up never finished
    assert exit_problem(terminated, -signal.SIGTERM, None)[0] == "failure"
    assert exit_problem(crashed, 1, 0) == ("failure", "[r2] exit code 1")
    assert exit_problem(crashed, -signal.SIGTERM, 0)[0] == "failure"  # somebody else's signal


def test_a_process_start_is_read_on_the_monotonic_clock():
    import subprocess

    from roboat_bringup.resources import process_started_monotonic

    before = time.monotonic()
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        time.sleep(0.5)
        # the kernel keeps a start time in clock ticks (10 ms)
        assert before - 0.05 <= process_started_monotonic(child.pid) <= before + 0.25
        assert process_started_monotonic() < before  # this test's own process started earlier
    finally:
        child.kill()
        child.wait()


def test_a_process_stuck_before_its_clean_up_dumps_its_stacks_before_sigkill(tmp_path):
    stuck = _spawn(tmp_path, "stuck")
    assert stuck.stop(timeouts=(0.3, 0.3)) == -signal.SIGKILL
    log = (tmp_path / "stuck.log").read_text()
    assert "(most recent call first)" in log and 'File "<string>"' in log  # the child's stack
    assert "SIGUSR1 before SIGKILL" in describe_stop(stuck, -signal.SIGKILL)
    # a process without a handler is not sent it (it would end by SIGUSR1, not be killed by us)
    stubborn = _spawn(tmp_path, "stubborn")
    assert stubborn.stop(timeouts=(0.3, 0.3)) == -signal.SIGKILL
    assert "Current thread" not in (tmp_path / "stubborn.log").read_text()
