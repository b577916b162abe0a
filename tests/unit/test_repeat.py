"""``run --repeat K``: the statistics of the seeds, the refusals before anything starts, and each
seed's command line (pure: synthetic metrics, no team)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np
import pytest

from roboat_bringup.cli import build_parser
from roboat_bringup.repeat import (MAX_SEED, SeedRun, aggregate, check_repeat, child_argv, numeric_metrics,
                                   preflight, summary_markdown)
from roboat_bringup.team_plan import RunOptions
from roboat_model.errors import ConfigError


def metrics(rng: np.random.Generator, seed: int) -> dict:
    return {"scenario": "parallel3", "robots": 3, "seed": seed, "mode": "lockstep", "tracking_point": "com",
            "position_rms_m": float(rng.uniform(0.03, 0.07)), "messages_dropped": int(rng.integers(0, 3)),
            "min_wall_clearance_m": None, "abort_reason": None, "interrupted_flag": False,
            "consensus_force_rel_error_by_phase": {"cruise": float(rng.uniform(0, 1)), "turning": None},
            "faults": []}


def test_every_numeric_metric_gets_the_sample_mean_and_sd_over_the_good_seeds_only():
    rng = np.random.default_rng(7)
    runs = [SeedRun(s, 0, metrics(rng, s)) for s in (1, 2, 4)]
    runs.insert(2, SeedRun(3, 1, metrics(rng, 3) | {"abort_reason": "r2 ended unexpectedly", "position_rms_m": 9.0}))
    summary = aggregate(runs, [1, 2, 3, 4], ["roboat", "run", "--repeat", "4"])
    good = [r.metrics["position_rms_m"] for r in runs if r.seed != 3]
    stat = summary["metrics"]["position_rms_m"]
    assert stat["n"] == 3 and stat["mean"] == pytest.approx(np.mean(good))
    assert stat["sd"] == pytest.approx(np.std(good, ddof=1))  # sample sd (n - 1), as summary.json says
    assert "n - 1" in summary["sd"]
    assert stat["by_seed"] == {"1": good[0], "2": good[1], "4": good[2]}  # seed 3 failed: not a value
    assert summary["seeds_ok"] == [1, 2, 4] and summary["seeds_failed"] == [3]
    failed = next(r for r in summary["runs"] if r["seed"] == 3)
    assert failed["status"] == "failed" and failed["reason"] == "r2 ended unexpectedly"
    assert "left out" in summary["excluded"]
    # nested numbers flattened; what ran (seed, robots), text, booleans and lists are not statistics
    assert "consensus_force_rel_error_by_phase.cruise" in summary["metrics"]
    assert "consensus_force_rel_error_by_phase.turning" not in summary["metrics"]  # null in every seed
    assert not {"seed", "robots", "scenario", "interrupted_flag", "faults", "min_wall_clearance_m"} & set(
        summary["metrics"])
    assert summary["complete"] is True


def test_one_good_seed_has_no_sd_and_a_key_null_in_some_seeds_counts_its_values():
    assert aggregate([SeedRun(5, 0, {"rtf": 4.0})], [5])["metrics"]["rtf"]["sd"] is None
    runs = [SeedRun(1, 0, {"min_wall_clearance_m": 0.4}), SeedRun(2, 0, {"min_wall_clearance_m": None}),
            SeedRun(3, 0, {"min_wall_clearance_m": float("nan")})]
    stat = aggregate(runs, [1, 2, 3])["metrics"]["min_wall_clearance_m"]
    assert stat["n"] == 1 and stat["by_seed"] == {"1": 0.4, "2": None, "3": None}
    assert numeric_metrics({"a": {"b": {"c": 2}}, "flag": True}) == {"a.b.c": 2.0}


def test_an_interrupted_repeat_says_which_seeds_did_not_run():
    runs = [SeedRun(1, 0, {"position_rms_m": 0.05}), SeedRun(2, 130, {"position_rms_m": 0.01})]
    summary = aggregate(runs, [1, 2, 3])
    assert summary["complete"] is False and summary["seeds_ok"] == [1]
    assert summary["metrics"]["position_rms_m"]["n"] == 1
    text = summary_markdown(summary)
    assert "seed 2 interrupted" in text and "Not run (the repeat was stopped): seeds 3." in text


def test_the_table_shows_mean_plus_minus_sd_and_each_seed():
    values = [0.0512, 0.0498, 0.0531]
    summary = aggregate([SeedRun(s, 0, {"position_rms_m": v, "by": {"x": 1.0}}) for s, v in zip((1, 2, 3), values)],
                        [1, 2, 3])
    lines = summary_markdown(summary).splitlines()
    header = next(line for line in lines if line.startswith("| metric"))
    assert header == "| metric | mean ± sd | n | seed 1 | seed 2 | seed 3 |"
    row = next(line for line in lines if line.startswith("| position_rms_m"))
    sd = statistics.stdev(values)
    assert row == f"| position_rms_m | {statistics.fmean(values):.3g} ± {sd:.2g} | 3 | 0.0512 | 0.0498 | 0.0531 |"
    assert not any(line.startswith("| by.x") for line in lines)  # nested: summary.json only


def test_each_seed_runs_the_users_command_with_its_own_seed_and_directory():
    out = Path("/r/out/seed-3")
    tail = ["--seed", "3", "--out", str(out)]
    assert child_argv(["run", "--scenario", "series3", "--repeat", "5", "--seed", "2", "--out", "/r/out",
                       "--set", "follower.law=margin"], 3, out) == [
        "run", "--scenario", "series3", "--set", "follower.law=margin", *tail]
    # '=' forms and the prefixes argparse accepts for them
    assert child_argv(["run", "--repeat=5", "--seed=2", "--out=/r/out", "--quiet"], 3, out) == ["run", "--quiet", *tail]
    argv = ["run", "--rep", "5", "--see", "2", "--ou", "/r/out", "--respawn", "--fault", "kill:2@20"]
    args = build_parser().parse_args(argv)
    assert (args.repeat, args.seed, args.out) == (5, 2, Path("/r/out"))
    assert child_argv(argv, 3, out) == ["run", "--respawn", "--fault", "kill:2@20", *tail]
    child = build_parser().parse_args(child_argv(argv, 3, out))
    assert (child.repeat, child.seed, child.out, child.respawn) == (None, 3, out, True)


def test_bad_repeats_are_refused_with_the_field_named():
    with pytest.raises(ConfigError, match="repeat: must be at least 1, got 0"):
        check_repeat(1, 0)
    with pytest.raises(ConfigError, match="repeat: seeds .* pass the largest seed"):
        check_repeat(MAX_SEED - 1, 3)
    check_repeat(MAX_SEED - 2, 3)
    with pytest.raises(ConfigError, match="seed: must be >= 0"):
        check_repeat(-1, 2)


def test_preflight_refuses_before_writing_anything(tmp_path):
    earlier = tmp_path / "earlier"
    earlier.mkdir()
    (earlier / "summary.json").write_text("{}")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(ConfigError, match="out: .* exists and is not empty"):
        preflight(RunOptions(), 3, earlier)
    with pytest.raises(ConfigError, match="repeat: needs each seed's metrics.json"):
        preflight(RunOptions(record=False), 3, tmp_path / "new")
    with pytest.raises(ConfigError, match="follower.law"):  # the configuration, as a single run plans it
        preflight(RunOptions(sets=("follower.law=fast",)), 3, tmp_path / "new")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    assert json.loads((earlier / "summary.json").read_text()) == {}
    assert preflight(RunOptions(seed=4), 2, tmp_path / "new") == [4, 5]
    assert not (tmp_path / "new").exists()


SHORT = ["run", "--scenario", "parallel3", "--duration", "4", "--quiet"]


@pytest.mark.parametrize("args, says", [
    (["--repeat", "0"], "repeat: must be at least 1, got 0"),
    (["--repeat", "3", "--seed", str(MAX_SEED - 1)], "pass the largest seed"),
    (["--repeat", "2", "--no-record"], "drop --no-record"),
    (["--repeat", "2", "--set", "follower.law=fast"], "follower.law"),
])
def test_the_command_refuses_a_bad_repeat_in_one_line_exit_2_and_writes_nothing(tmp_path, capsys, args, says):
    from roboat_bringup.cli import main

    out = tmp_path / "new"
    assert main([*SHORT, "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1 and err.startswith("roboat run: configuration error: ")
    assert not out.exists()


def test_the_command_leaves_an_earlier_directory_as_it_was(tmp_path, capsys):
    from roboat_bringup.cli import main

    earlier = tmp_path / "earlier"
    (earlier / "seed-1").mkdir(parents=True)
    (earlier / "summary.json").write_text('{"seeds": [1]}')
    assert main([*SHORT, "--out", str(earlier), "--repeat", "2"]) == 2
    assert "out: " in capsys.readouterr().err
    assert sorted(p.name for p in earlier.iterdir()) == ["seed-1", "summary.json"]
    assert (earlier / "summary.json").read_text() == '{"seeds": [1]}'


def test_a_repeat_with_no_good_seed_has_an_empty_table_and_still_names_its_scenario():
    summary = aggregate([SeedRun(1, 130, {"scenario": "series3", "position_rms_m": 0.01})], [1, 2], scenario=None)
    assert summary["scenario"] == "series3" and summary["metrics"] == {}
    lines = summary_markdown(summary).splitlines()
    assert lines[0] == "# series3: seeds 1, 2"
    assert "| metric | mean ± sd | n |" in lines and "|---|---|---|" in lines
