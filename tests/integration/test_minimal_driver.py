"""examples/minimal_driver.py, the file a driver author copies (docs/drivers.md): it drives a short
realtime ``--plant none`` team with the run's command key, obeys only tagged commands, and the
run loses nothing."""

from __future__ import annotations

import ast
import importlib.util
import json
import re
import signal
import subprocess
from types import SimpleNamespace

import pytest
from sensor_msgs.msg import JointState

from teamkit import REPO, assert_clean_exit, start_beside
from roboat_bringup.orchestrator import Team
from roboat_bringup.team_plan import RunOptions
from roboat_runtime import command_auth, contract

EXAMPLE = REPO / "examples" / "minimal_driver.py"
DURATION_S = 4.0
KEY = bytes(range(32))


def _example():
    spec = importlib.util.spec_from_file_location("minimal_driver", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _command(robot: int, stamp_ns: int, efforts: list[float], key: bytes | None) -> JointState:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.name = list(contract.THRUSTER_NAMES)
    msg.effort = efforts
    frame = contract.base_frame(robot)
    if key is not None:
        frame = command_auth.tagged_frame(frame, command_auth.tag(key, f"r{robot}", stamp_ns,
                                                                 command_auth.thrust_bytes(efforts)))
    msg.header.frame_id = frame
    return msg


def test_the_example_checks_each_command_before_it_moves_a_thruster():
    check = _example().DriverNode._check
    node = SimpleNamespace(key=KEY)
    good = _command(2, 1_500_000_000, [1.0, -1.0, 0.5, 0.0], KEY)
    assert check(node, 1, good) is None
    assert check(node, 2, good) == "unauthenticated"  # r2's command on r3's topic
    assert check(node, 1, _command(2, 1_500_000_000, [1.0, -1.0, 0.5, 0.0], bytes(32))) == "unauthenticated"
    assert check(node, 1, _command(2, 1_500_000_000, [1.0, -1.0, 0.5, 0.0], None)) == "unauthenticated"
    assert check(node, 1, _command(2, 1_500_000_000, [float("nan"), 0.0, 0.0, 0.0], KEY)) == "non-finite"
    short = _command(2, 1_500_000_000, [1.0, -1.0, 0.5, 0.0], KEY)
    short.effort = [1.0, -1.0, 0.5]
    assert check(node, 1, short) == "malformed"
    assert check(SimpleNamespace(key=None), 1, _command(2, 1_500_000_000, [1.0, 0.0, 0.0, 0.0], None)) is None


def test_the_example_driver_runs_a_realtime_team(run_dir, monkeypatch):
    # the run's key from the environment (--plant none), given to the driver the same way
    monkeypatch.setenv(command_auth.COMMAND_KEY_ENV, KEY.hex())
    team = Team(RunOptions(scenario="parallel3", plant="none", mode="realtime", duration_s=DURATION_S),
                run_dir=run_dir, echo=None)
    driver = None
    try:
        team.start()
        driver = start_beside(team, [str(EXAMPLE), "--scenario", "parallel3"])
        team.wait_ready(timeout_s=90.0)
        team.start_plant()
        assert team.wait_done(timeout_s=60.0)
    finally:
        summary = team.finish()
        out, stopped_by_itself = "", False
        if driver is not None:
            try:  # it stops once the run's orchestrator has left the graph
                out, _ = driver.communicate(timeout=20)
                stopped_by_itself = True
            except subprocess.TimeoutExpired:
                driver.send_signal(signal.SIGINT)
                out, _ = driver.communicate(timeout=20)
    assert_clean_exit(summary)
    assert driver.returncode == 0, out
    assert stopped_by_itself, "the driver outlived its run"
    assert not [w for w in summary.warnings if w.startswith("[drivers]")], summary.warnings  # /sim/start, /sim/stop
    found = re.search(r"accepted per robot (\[.*?\]), rejected (\{.*?\})", out)
    assert found, out
    accepted, rejected = ast.literal_eval(found.group(1)), ast.literal_eval(found.group(2))
    # every robot's controller commanded at about 10 Hz for the run, every tag verified
    assert all(n >= 0.75 * 10 * DURATION_S for n in accepted), accepted
    assert rejected == {}, rejected
    stats = json.loads((run_dir / "run_stats.json").read_text())
    assert stats["messages_dropped"] == 0, stats["drops_by_topic"]
    assert stats["wall_s"] >= DURATION_S


@pytest.mark.parametrize("value", ["xyz", "ab" * 16])
def test_a_malformed_key_for_the_drivers_is_refused_before_anything_starts(run_dir, monkeypatch, value):
    from roboat_model.errors import ConfigError

    monkeypatch.setenv(command_auth.COMMAND_KEY_ENV, value)
    with pytest.raises(ConfigError, match="command_key"):
        Team(RunOptions(scenario="parallel3", plant="none", mode="realtime", duration_s=DURATION_S),
             run_dir=run_dir, echo=None)
    assert not run_dir.exists()
