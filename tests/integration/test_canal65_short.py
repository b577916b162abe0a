"""The paper's 65-robot simulation, shortened for CI: canal65, seed 1, its first DURATION_S (the
hold, the 10 s ramp to 0.4 m/s and the straight), through the orchestrator's API, recorded. It must
end cleanly and lose at most 1 message in 10 000, every robot must have commanded every period, and
the structure must have followed its reference up the canal. The whole scenario's figures:
docs/results.md."""

from __future__ import annotations

import json

import pytest

from teamkit import assert_clean_exit, run_team
from roboat_runtime import contract

DURATION_S = 20.0
CONTROL_RATE_HZ = 10.0  # canal65 keeps the team's default
MAX_LOST_FRACTION = 1e-4


def test_canal65_runs_its_first_20_s_cleanly_and_records_every_robots_commands(run_dir):
    run = run_team(run_dir, scenario="canal65", seed=1, duration_s=DURATION_S)
    assert_clean_exit(run.summary)
    m = run.metrics
    assert m["robots"] == 65 and m["abort_reason"] is None
    # which topics lost what (published minus recorded), so a failure names its streams. On two
    # shared cores the recorder's middleware still loses a sample now and then at N = 65 (one
    # /clock of 96 000 messages in a fresh-clone run; docs/results.md, "the whole canal65"): the
    # bound is 1 in 10 000, far below the hundreds a burst of reports lost, and issue 20's to close
    stats = json.loads((run.run_dir / "run_stats.json").read_text())
    assert m["messages_dropped"] <= MAX_LOST_FRACTION * m["messages_recorded"], stats["drops_by_topic"]
    assert m["duration_s"] == pytest.approx(DURATION_S, abs=0.11)
    assert stats["sim_s_seen"] == pytest.approx(DURATION_S, abs=0.11)  # the orchestrator saw the run's /clock
    # lockstep: the plant stepped each period once every robot had commanded it, so every robot's
    # command stream holds one command a period, and the recorder has all of them
    periods = round(DURATION_S * CONTROL_RATE_HZ)
    counts = {k: m["messages_recorded_by_topic"].get(contract.topic_name("thrust_command", k), 0)
              for k in range(1, 66)}
    assert all(periods - 1 <= c <= periods + 1 for c in counts.values()), counts
    # the structure went up the canal with its reference (it moves 4.8 m in these 20 s)
    assert m["max_position_error_m"] < 0.3
    assert m["min_wall_clearance_m"] > 0.5
