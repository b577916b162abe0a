"""The nodes' process runner (roboat_model.ros.runner.run_nodes) under the orchestrator's stop:
SIGINT ends the spin and runs the clean-up; a clean-up that hangs says where when SIGTERM comes."""

from __future__ import annotations

import os
import signal
import sys
import time

from roboat_bringup.process import ManagedProcess, describe_stop

CHILD = """
import sys, time
from rclpy.node import Node
from roboat_model.ros.runner import run_nodes

HANG = sys.argv[1] == "hang"


class Probe(Node):
    def __init__(self):
        super().__init__("runner_probe")
        print("ready", flush=True)

    def on_shutdown(self):
        print("on_shutdown ran", flush=True)
        if HANG:
            time.sleep(60)  # stands for a teardown that never returns


sys.exit(run_nodes([Probe], "runner_probe", args=[]))
"""


def _wait_for(log, text: str, timeout_s: float = 30.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if text in log.read_text():
            return True
        time.sleep(0.02)
    return False


def _spawn(tmp_path, mode: str) -> ManagedProcess:
    p = ManagedProcess(mode, [sys.executable, "-c", CHILD, mode], dict(os.environ), tmp_path / f"{mode}.log")
    assert _wait_for(p.log_path, "ready"), p.log_path.read_text()
    return p


def test_sigint_runs_the_clean_up_and_exits_zero(tmp_path):
    p = _spawn(tmp_path, "clean")
    code = p.stop(timeouts=(15.0, 3.0))  # generous: a loaded machine must not turn SIGINT into SIGTERM
    log = p.log_path.read_text()
    assert code == 0 and not p.killed_by_us, log
    assert "on_shutdown ran" in log


def test_a_hung_clean_up_dumps_its_stacks_at_sigterm_and_is_killed(tmp_path):
    p = _spawn(tmp_path, "hang")
    os.killpg(p.pid, signal.SIGINT)
    assert _wait_for(p.log_path, "on_shutdown ran"), p.log_path.read_text()
    timeouts = (0.5, 3.0)
    code = p.stop(timeouts=timeouts)  # its SIGINT is ignored now; SIGTERM dumps; SIGKILL ends it
    log = p.log_path.read_text()
    assert code == -signal.SIGKILL and p.killed_by_us, log
    # faulthandler's dump: the hanging frame, inside the runner's clean-up
    assert "most recent call first" in log and "in on_shutdown" in log and "in run_nodes" in log, log
    message = describe_stop(p, code, timeouts)
    assert message.startswith("killed by SIGKILL: it did not exit within 3.5 s of SIGINT")
    assert str(p.log_path) in message
