"""The orchestrator's refusals and results without a team (no rclpy): a refused --out or domain
writes nothing, a full disk while finishing is a one-line failure with no truncated JSON, a
crashed child gives the run its abort_reason, and a process past its clean-up marker is not waited
for."""

from __future__ import annotations

import errno
import json
import sys
import time
from types import SimpleNamespace

import pytest

from roboat_bringup import orchestrator
from roboat_bringup.orchestrator import Team, TeamError
from roboat_bringup.process import TEARDOWN_GRACE_S, ManagedProcess, describe_stop
from roboat_bringup.team_plan import RunOptions
from roboat_model.errors import ConfigError
from roboat_runtime.domain import lease_domain


def snapshot(directory):
    return {p.relative_to(directory).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(directory.rglob("*")) if p.is_file()}


def earlier_run(tmp_path):
    run = tmp_path / "earlier"
    (run / "bag").mkdir(parents=True)
    (run / "metrics.json").write_text(json.dumps({"wall_s": 61.2, "rtf": 1.1}))
    (run / "run_stats.json").write_text(json.dumps({"wall_s": 61.2}))
    (run / "bag" / "bag_0.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    return run


def test_a_refused_out_leaves_an_earlier_run_byte_for_byte_even_after_finish(tmp_path):
    run = earlier_run(tmp_path)
    before = snapshot(run)
    team = Team(RunOptions(duration_s=1.0), run_dir=run, echo=None)
    with pytest.raises(ConfigError, match="^out: .* exists and is not empty"):
        team.start()
    summary = team.finish()  # what run() does in its finally: must not write into someone else's run
    assert snapshot(run) == before
    assert summary.metrics == {} and team.lease is None


def test_a_domain_in_use_is_refused_before_the_run_directory_exists(tmp_path):
    with lease_domain() as held:  # another run's lease
        team = Team(RunOptions(duration_s=1.0, domain_id=held.domain_id), run_dir=tmp_path / "new", echo=None)
        with pytest.raises(ConfigError) as err:
            team.start()
        team.finish()
    assert err.value.field == "domain_id" and f"ROS_DOMAIN_ID {held.domain_id} is in use" in str(err.value)
    assert not (tmp_path / "new").exists()
    with pytest.raises(ConfigError, match="^domain_id: must be in 0..232"):
        Team(RunOptions(domain_id=500), run_dir=tmp_path / "other", echo=None).start()


def test_a_full_disk_while_finishing_is_a_failure_and_leaves_no_truncated_json(tmp_path, monkeypatch):
    team = Team(RunOptions(duration_s=1.0), run_dir=tmp_path / "run", echo=None)
    (tmp_path / "run").mkdir()
    team.owns_run_dir = True  # as start() leaves it; no process ran

    def full(path, data, **_kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(orchestrator, "write_json_atomic", full)
    summary = team.finish()
    assert any(f.startswith("[run_stats] cannot write") and "No space left on device" in f for f in summary.failures)
    assert not summary.ok and list((tmp_path / "run").iterdir()) == []


def test_a_crashed_child_is_the_runs_abort_reason_with_its_sim_time(tmp_path):
    team = Team(RunOptions(duration_s=30.0), run_dir=tmp_path / "run", echo=None)
    team.sim_s_seen = 12.34
    team.processes = [SimpleNamespace(name="r1", poll=lambda: None, stopped_by_us=False, log_path=tmp_path / "r1.log"),
                      SimpleNamespace(name="r2", poll=lambda: -9, stopped_by_us=False, log_path=tmp_path / "r2.log")]
    with pytest.raises(TeamError) as err:
        team._check_children()
    assert team.abort_reason == "r2 ended unexpectedly (killed by SIGKILL) at t = 12.3 s"
    assert str(err.value) == f"[r2] ended unexpectedly (killed by SIGKILL) at t = 12.3 s; see {tmp_path / 'r2.log'}"
    team._abort("a later reason")  # the first reason stays
    assert team.abort_reason.startswith("r2 ended")


def test_an_interruption_is_an_abort_reason_too(tmp_path):
    team = Team(RunOptions(duration_s=30.0), run_dir=tmp_path / "run", echo=None)
    team.sim_s_seen = 5.0
    team.monitor = SimpleNamespace(latest=lambda: (5.0, None), close=lambda: None)
    team.request_stop("SIGTERM")
    team.processes = []
    assert team.wait_done() is False
    assert team.abort_reason == "interrupted by SIGTERM at t = 5.0 s"


HANGS_AFTER_MARKER = """
import pathlib, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN)
print("ready", flush=True)
time.sleep(0.5)
pathlib.Path(sys.argv[1]).write_text('{"exit_code": 0}')  # the clean-up is done ...
time.sleep(600)  # ... and its teardown blocks
"""


def test_a_process_past_its_clean_up_marker_gets_the_teardown_grace_not_sigints_allowance(tmp_path):
    marker = tmp_path / "p.cleanup.json"
    p = ManagedProcess("p", [sys.executable, "-c", HANGS_AFTER_MARKER, str(marker)], {}, tmp_path / "p.log",
                       cleanup_done=marker.exists)
    deadline = time.monotonic() + 30
    while "ready" not in p.log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    started = time.monotonic()
    code = p.stop(timeouts=(15.0, 3.0))
    waited_s = time.monotonic() - started
    assert code == -9 and p.killed_by_us
    assert waited_s < 0.5 + TEARDOWN_GRACE_S + 2.0, waited_s  # not 18 s (the default grace: a process of no nodes)
    assert p.cleanup_seen_s is not None and p.killed_after_s == pytest.approx(p.cleanup_seen_s + TEARDOWN_GRACE_S,
                                                                              abs=0.11)
    assert "its clean-up was done" in describe_stop(p, code)
    kind, _ = orchestrator.exit_problem(p, code, 0)
    assert kind == "warning"  # its data was delivered: the run's data is complete


def test_a_process_killed_before_the_run_ran_is_a_warning(tmp_path):
    p = ManagedProcess("r1", [sys.executable, "-c", "import signal, time; signal.signal(signal.SIGINT, "
                              "signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN); print('ready', "
                              "flush=True); time.sleep(60)"], {}, tmp_path / "r1.log")
    deadline = time.monotonic() + 30
    while "ready" not in p.log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    code = p.stop(timeouts=(0.2, 0.2))
    assert orchestrator.exit_problem(p, code, None, ran=False)[0] == "warning"
    assert orchestrator.exit_problem(p, code, None, ran=True)[0] == "failure"


def test_the_teardown_grace_grows_with_the_nodes_a_process_hosts():
    from roboat_bringup.process import STOP_TIMEOUTS_S, teardown_grace_s

    pool, canal = teardown_grace_s(2), teardown_grace_s(18)  # r1 (ekf, leader); 9 robots' ekf and follower
    assert TEARDOWN_GRACE_S < pool < canal <= STOP_TIMEOUTS_S[0]  # never longer than SIGINT's allowance
