"""``--plant none``: the team runs against another plant that serves roboat_sim's contract (here a
small stand-in for real boats' drivers), in real time. The orchestrator starts the drivers with
``/sim/start`` once the team and the recorder are ready (docs/drivers.md), so the bag misses
nothing of the start and the run's wall time is the run's."""

from __future__ import annotations

import json
from pathlib import Path

from teamkit import assert_clean_exit, start_beside
from roboat_runtime import command_auth
from roboat_bringup.orchestrator import Team
from roboat_bringup.team_plan import RunOptions

FAKE = Path(__file__).resolve().parent / "fake_boats.py"


def test_the_team_drives_boats_that_serve_the_contract(run_dir, tmp_path):
    team = Team(RunOptions(scenario="parallel3", plant="none", mode="realtime", duration_s=8.0), run_dir=run_dir,
                echo=None)
    counts = tmp_path / "counts.json"
    boats = None
    try:
        team.start()
        boats = start_beside(team, [str(FAKE), "--layout", "parallel3", "--count-file", str(counts)])
        team.wait_ready(timeout_s=90.0)  # the boats' sensors and command subscriptions are in the graph
        team.start_plant()
        assert team.wait_done(timeout_s=60.0)
    finally:
        summary = team.finish()
        if boats is not None:
            boats.send_signal(2)
            boats.wait(timeout=20)
    assert_clean_exit(summary)
    assert not [w for w in summary.warnings if w.startswith("[drivers]")], summary.warnings  # /sim/start, /sim/stop
    seen = json.loads(counts.read_text())
    # every robot commanded the boats at the control rate for the whole run (10 Hz x 8 s)
    assert all(n >= 60 for n in seen["commands"]), seen["commands"]
    # and the team moved the structure along the reference: it started at the pool's origin side
    x, y = seen["final_state"][:2]
    assert abs(x) + abs(y) > 0.05
    bag_topics = (run_dir / "bag" / "metadata.yaml").read_text()
    assert "/r2/imu" in bag_topics and "/sim/structure/odom" not in bag_topics
    stats = json.loads((run_dir / "run_stats.json").read_text())
    # the team started with the drivers, after the recorder matched: nothing it sent was lost
    assert stats["messages_dropped"] == 0, stats["drops_by_topic"]
    # wall_s counts from the start: 8 s of wall-clock stamps took at least 8 s (it was 0.8 s when
    # the team ran on the drivers' samples before the orchestrator's start)
    assert stats["wall_s"] >= 8.0, stats["wall_s"]


def test_a_lockstep_driver_is_started_with_sim_start(run_dir, monkeypatch):
    """A lockstep driver (here the simulator itself, started by hand from the run's params/plant.yaml,
    as a user would start their own) publishes /clock and steps when every robot commanded: it too
    is started with /sim/start once the team is ready, and the run loses nothing."""
    monkeypatch.setenv(command_auth.COMMAND_KEY_ENV, bytes(range(32)).hex())  # the drivers' key
    team = Team(RunOptions(scenario="parallel3", plant="none", mode="lockstep", duration_s=3.0), run_dir=run_dir,
                echo=None)
    driver = None
    try:
        team.start()
        driver = start_beside(team, ["-m", "roboat_sim.plant_node", "--ros-args", "-r", "__ns:=/sim",
                                     "--params-file", str(run_dir / "params" / "plant.yaml"), "-p", "use_sim_time:=true"])
        team.wait_ready(timeout_s=90.0)
        team.start_plant()
        assert team.wait_done(timeout_s=120.0)
    finally:
        summary = team.finish()
        out = ""
        if driver is not None:
            driver.send_signal(2)
            out, _ = driver.communicate(timeout=30)
    assert_clean_exit(summary)
    assert "plant: started (lockstep)" in out, out
    stats = json.loads((run_dir / "run_stats.json").read_text())
    assert stats["messages_dropped"] == 0, stats["drops_by_topic"]
    assert stats["sim_s_seen"] >= team.plan.duration_s - 1e-6  # the driver's /clock ran the whole run
