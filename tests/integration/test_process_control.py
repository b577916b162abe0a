"""The orchestrator as a process supervisor: Ctrl-C mid-run, a crashed child, a bad
configuration, and large teams packed several robots per process."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest
from rosbags.highlevel import AnyReader

from teamkit import assert_clean_exit, interrupt_run, orphans, roboat_command, run_team
from roboat_bringup.orchestrator import Team, TeamError
from roboat_bringup.team_plan import RunOptions


def test_sigint_mid_run_stops_everyone_and_leaves_a_complete_bag(tmp_path):
    out = tmp_path / "interrupted"
    run = interrupt_run(out, signal.SIGINT, 15.0)
    assert len(run.children) >= 5  # python orchestrator's children: recorder, r1..r3, plant (and more)
    assert run.stop_s <= 15.0
    assert run.returncode == 130, run.stderr[-2000:]
    assert orphans(run.children) == []
    metadata = (out / "bag" / "metadata.yaml").read_text()
    assert "version: 9" in metadata and "repaired" not in metadata  # closed by the recorder itself
    metrics = json.loads((out / "metrics.json").read_text())
    with AnyReader([out / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == metrics["messages_recorded"] > 1000
    assert 10.0 < metrics["duration_s"] < 600.0  # interrupted, and everything up to then is there


@pytest.mark.parametrize("name", ["r2", "recorder"])
def test_a_crashed_child_ends_the_run_non_zero_and_says_which(run_dir, name):
    """A robot or the recorder SIGKILLed mid-run: the run aborts, says which and why, and the bag
    (repaired when the recorder could not close it) reads."""
    team = Team(RunOptions(scenario="parallel3", duration_s=60.0), run_dir=run_dir, echo=None)
    team.start()
    team.wait_ready(timeout_s=90.0)
    team.start_plant()
    time.sleep(2.0)
    victim = next(p for p in team.processes if p.name == name)
    os.killpg(victim.pid, signal.SIGKILL)
    with pytest.raises(TeamError, match=rf"\[{name}\] ended unexpectedly \(killed by SIGKILL\)"):
        team.wait_done(timeout_s=60.0)
    summary = team.finish()
    assert any(name in f and "SIGKILL" in f for f in summary.failures)
    assert all(not p.running for p in team.processes)
    stats = json.loads((run_dir / "run_stats.json").read_text())
    assert stats["abort_reason"].startswith(f"{name} ended unexpectedly (killed by SIGKILL)")
    with AnyReader([run_dir / "bag"]) as reader:
        assert reader.message_count > 0
        assert sum(1 for _ in reader.messages()) == reader.message_count


def test_a_bad_parameter_stops_before_anything_starts(tmp_path):
    out = tmp_path / "never"
    proc = roboat_command("run", "--set", "follower.law=fast", "--out", str(out), timeout_s=120)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert lines[-1] == "roboat run: configuration error: follower.law: must be one of paper, fixed_gain, margin, got 'fast'"
    assert not out.exists()
    # a team fact set on one node type, and the leader's copy of the followers' variant
    for entry, line in (("follower.control_rate_hz=20", "follower.control_rate_hz: a team fact, the same for every "
                         "node: set it once with --set team.control_rate_hz=HZ"),
                        ("follower.robots=5", "follower.robots: a team fact, the same for every node: set it once "
                         "with --robots or --layout"),
                        ("leader.followers.model_scale=0.9", "leader.followers.model_scale: derived from the "
                         "followers' own value: set follower.model_scale")):
        proc = roboat_command("run", "--set", entry, "--out", str(out), timeout_s=120)
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert proc.returncode == 2 and lines == [f"roboat run: configuration error: {line}"], proc.stderr
        assert not out.exists()
    proc = roboat_command("run", "--layout", "3x3", "--robots", "4", timeout_s=120)
    assert proc.returncode == 2 and "robots: --robots 4 but layout 3x3 has 9" in proc.stderr


def test_a_large_team_runs_several_robots_per_process(run_dir):
    # in the basin: 5 x 5 modules (4.5 x 2.25 m) do not fit the pool at its start pose
    run = run_team(run_dir, scenario="basin", layout="5x5", duration_s=4.0, sets=("follower.identification=none",))
    assert_clean_exit(run.summary)
    names = [p["name"] for p in json.loads((run_dir / "manifest.json").read_text())["processes"]]
    assert "robots-1-4" in names and len(names) <= 10  # 25 robots in 7 processes + plant + recorder
    assert run.metrics["robots"] == 25 and run.metrics["messages_dropped"] == 0
    assert run.metrics["duration_s"] == pytest.approx(4.0, abs=0.11)
