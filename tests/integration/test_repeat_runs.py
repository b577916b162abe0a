"""``./scripts/roboat run --repeat K`` as a user types it: three short seeds of parallel3, their
summary, and compare on the group (the refusals, which start nothing: tests/unit/test_repeat.py)."""

from __future__ import annotations

import json
import statistics

import pytest

from teamkit import roboat_command

SHORT = ("--scenario", "parallel3", "--duration", "4", "--quiet",
         "--set", "follower.identification=none")  # tracked from the start: 4 s have a position_rms_m


@pytest.fixture(scope="module")
def repeat3(tmp_path_factory):
    out = tmp_path_factory.mktemp("repeat") / "parallel3x3"
    proc = roboat_command("run", *SHORT, "--repeat", "3", "--seed", "1", "--out", str(out), timeout_s=900)
    return out, proc


def test_repeat_3_writes_summary_json_with_mean_and_sd_of_position_rms(repeat3):
    out, proc = repeat3
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == summary["seeds_ok"] == [1, 2, 3] and summary["seeds_failed"] == []
    per_seed = [json.loads((out / f"seed-{s}" / "metrics.json").read_text()) for s in (1, 2, 3)]
    assert [m["seed"] for m in per_seed] == [1, 2, 3]  # each seed ran as its own single run
    values = [m["position_rms_m"] for m in per_seed]
    stat = summary["metrics"]["position_rms_m"]
    assert stat["n"] == 3 and stat["by_seed"] == {"1": values[0], "2": values[1], "3": values[2]}
    assert stat["mean"] == pytest.approx(statistics.fmean(values))
    assert stat["sd"] == pytest.approx(statistics.stdev(values)) and stat["sd"] > 0  # the seeds' noise differs
    assert "| position_rms_m |" in (out / "summary.md").read_text()
    assert "position_rms_m" in proc.stdout and "3/3 seeds ok" in proc.stdout


def test_compare_takes_the_group_beside_one_of_its_seeds(repeat3):
    out, _ = repeat3
    proc = roboat_command("compare", str(out), str(out / "seed-2"), "--keys", "position_rms_m", timeout_s=60)
    assert proc.returncode == 0, proc.stderr
    rows = proc.stdout.splitlines()
    assert rows[2].startswith("| parallel3x3 (seeds [1,2,3]) | (baseline) |") and " ± " in rows[2]
    assert rows[3].startswith("| seed-2 | plant.seed=2, seed=2 |")  # as two single runs of seeds 1 and 2
