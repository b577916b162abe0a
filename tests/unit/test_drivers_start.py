"""The start and stop of a ``--plant none`` run without a team (no rclpy): the orchestrator starts
the drivers with /sim/start as it starts its plant, says when they ran before it, names them when
they do not start, stops them with /sim/stop before the team; the run's command key is the
environment's only with --plant none."""

from __future__ import annotations

import pytest

from roboat_bringup.orchestrator import Team, TeamError, run_command_key
from roboat_bringup.team_plan import RunOptions
from roboat_model.errors import ConfigError
from roboat_runtime import command_auth

KEY = bytes(range(32))


class Monitor:
    """The orchestrator's monitor as start_plant sees it: the time seen so far, the service's answer."""

    def __init__(self, seen_s, answer, stop_answer=(True, "stopped")):
        self.seen_s, self.answer, self.calls = seen_s, answer, 0
        self.stop_answer, self.stops, self.closed = stop_answer, 0, False

    def latest(self):
        return self.seen_s, None

    def start_plant(self, timeout_s):
        self.calls += 1
        return self.answer

    def stop_drivers(self, timeout_s):
        self.stops += 1
        return self.stop_answer

    def close(self):
        self.closed = True


def team(tmp_path, plant="none"):
    return Team(RunOptions(scenario="parallel3", plant=plant, mode="realtime", duration_s=4.0),
                run_dir=tmp_path / "run", echo=None)


def test_the_drivers_are_started_with_sim_start(tmp_path):
    t = team(tmp_path)
    t.monitor = Monitor(None, (True, "started"))
    t.start_plant()
    assert t.monitor.calls == 1 and t.plant_started_wall is not None and t.warnings == []


def test_drivers_that_ran_before_the_start_are_a_warning(tmp_path):
    t = team(tmp_path)
    t.monitor = Monitor(3.3, (True, "started"))  # the leader's estimates went on before the call
    t.start_plant()
    assert len(t.warnings) == 1 and "before /sim/start" in t.warnings[0]


def test_drivers_that_do_not_start_end_the_run_naming_them(tmp_path):
    t = team(tmp_path)
    t.monitor = Monitor(None, (False, "service /sim/start not available"))
    with pytest.raises(TeamError, match=r"the drivers .* did not start: service /sim/start not available"):
        t.start_plant()
    assert t.plant_started_wall is None and "drivers" in t.abort_reason


def test_the_command_key_comes_from_the_environment_only_with_plant_none():
    env = {command_auth.COMMAND_KEY_ENV: KEY.hex()}
    assert run_command_key(with_plant=False, env=env) == KEY
    assert run_command_key(with_plant=True, env=env) != KEY  # a simulated run's key is always new
    fresh = {run_command_key(with_plant=False, env={}) for _ in range(3)}
    assert len(fresh) == 3 and all(len(k) == command_auth.KEY_BYTES for k in fresh)
    with pytest.raises(ConfigError, match="command_key"):
        run_command_key(with_plant=False, env={command_auth.COMMAND_KEY_ENV: "ab" * 16})


def test_the_drivers_are_stopped_with_sim_stop_before_the_team(tmp_path):
    t = team(tmp_path)
    monitor = t.monitor = Monitor(None, (True, "started"))
    t.start_plant()
    t.stop()
    assert monitor.stops == 1 and monitor.closed and t.warnings == []


def test_drivers_without_sim_stop_are_a_warning(tmp_path):
    t = team(tmp_path)
    monitor = t.monitor = Monitor(None, (True, "started"), stop_answer=(False, "service /sim/stop not available"))
    t.start_plant()
    t.stop()
    assert monitor.stops == 1 and any(w.startswith("[drivers] /sim/stop") for w in t.warnings)


def test_a_team_that_never_started_the_drivers_does_not_stop_them(tmp_path):
    t = team(tmp_path)
    monitor = t.monitor = Monitor(None, (False, "service /sim/start not available"))
    t.stop()
    assert monitor.stops == 0
