"""The rest of ./scripts/roboat as a user types it: scenarios, report, bench, a run with
--no-record on a chosen --domain-id stopped by SIGTERM, a run the tracking watchdog ends, and a
run on the user's own --trajectory file."""

from __future__ import annotations

import json
import shutil
import signal
import time

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from teamkit import interrupt_run, orphans, roboat_command
from roboat_bringup.run_data import read_run
from roboat_bringup.scenarios import SCENARIOS
from roboat_runtime.domain import lease_domain
from roboat_model.trajectory import TrajectoryBuilder
from roboat_model.trajectory_io import save_csv
from roboat_bringup.report import TIMING_FIELDS

TIMING = TIMING_FIELDS  # the keys that follow the machine, not the run


def test_scenarios_lists_every_scenario():
    proc = roboat_command("scenarios", timeout_s=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert [line.split()[0] for line in lines if line[:1].strip()] == list(SCENARIOS)
    # the parameters a scenario sets, as --set entries, indented under it
    canal = lines.index(next(line for line in lines if line.startswith("canal65")))
    assert lines[canal + 1].split() == ["sets", *SCENARIOS["canal65"].sets]


def test_report_regenerates_a_recorded_runs_metrics_and_figures(parallel3_run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(parallel3_run.run_dir, copy)
    (copy / "metrics.json").unlink()
    shutil.rmtree(copy / "report")
    proc = roboat_command("report", str(copy), timeout_s=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    regenerated = json.loads((copy / "metrics.json").read_text())
    assert regenerated == parallel3_run.metrics  # from the bag and run_stats.json alone
    assert sorted(p.name for p in (copy / "report").iterdir()) == sorted(
        p.name for p in (parallel3_run.run_dir / "report").iterdir())  # PNGs, SVGs, the animation


def test_info_summarises_the_default_runs_bag_and_refuses_a_directory_without_one(parallel3_run, tmp_path):
    proc = roboat_command("info", str(parallel3_run.run_dir), timeout_s=60)
    assert proc.returncode == 0, proc.stderr[-2000:]
    m = parallel3_run.metrics
    assert f"Messages:          {m['messages_recorded']}" in proc.stdout
    assert "Topic: /r2/thrusters/command" in proc.stdout and "ROS Distro:        jazzy" in proc.stdout
    assert "metadata.yaml:     agrees with the .mcap" in proc.stdout
    bad = roboat_command("info", str(tmp_path), timeout_s=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "no .mcap" in bad.stderr


def test_bench_writes_json_for_the_part_asked(tmp_path):
    out = tmp_path / "bench.json"
    proc = roboat_command("bench", "--only", "plant", "--quick", "--out", str(out), timeout_s=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(out.read_text())
    assert result["plant.step_ms_n3"] > 0 and not any(k.startswith(("nmpc.", "ekf.", "team.")) for k in result)
    bad = roboat_command("bench", "--only", "nonsense", timeout_s=60)
    assert bad.returncode != 0 and "nonsense" in bad.stderr


def test_sigterm_ends_an_unrecorded_run_on_the_domain_it_was_given(tmp_path):
    with lease_domain() as lease:  # a free id, released for the run to take
        domain = lease.domain_id
    out = tmp_path / "unrecorded"
    run = interrupt_run(out, signal.SIGTERM, 5.0, "--no-record", "--domain-id", str(domain))
    assert len(run.children) >= 4  # r1..r3 and the plant, no recorder
    assert run.stop_s <= 15.0
    assert run.returncode == 130, run.stderr[-2000:]
    assert orphans(run.children) == []
    assert not (out / "bag").exists()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["ros_domain_id"] == domain


def test_the_watchdog_ends_a_run_that_leaves_its_reference_and_keeps_its_bag(tmp_path):
    out = tmp_path / "watched"
    # 2 cm: the paper noise moves the structure that far within the first seconds (max 7 cm a run)
    proc = roboat_command("run", "--max-error", "0.02", "--duration", "40", "--out", str(out), "--quiet",
                          "--set", "follower.identification=none")  # tracked from the start
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert "from its reference" in proc.stderr and "--max-error 0.02 m" in proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert "run aborted" in metrics["abort_reason"]
    assert metrics["duration_s"] < 20.0
    assert metrics["max_position_error_m"] > 0.02
    with AnyReader([out / "bag"]) as reader:
        assert reader.message_count == metrics["messages_recorded"] > 0
    assert json.loads((out / "manifest.json").read_text())["max_position_error_m"] == 0.02


def test_compare_puts_recorded_runs_side_by_side(parallel3_run, tmp_path):
    other = tmp_path / "fixed_gain"
    other.mkdir()
    manifest = json.loads((parallel3_run.run_dir / "manifest.json").read_text())
    manifest["parameters"]["follower"]["law"] = "fixed_gain"
    (other / "manifest.json").write_text(json.dumps(manifest))
    (other / "metrics.json").write_text(json.dumps(parallel3_run.metrics | {"position_rms_m": 0.5}))
    proc = roboat_command("compare", str(parallel3_run.run_dir), str(other), "--keys", "position_rms_m,rtf",
                          timeout_s=60)
    assert proc.returncode == 0, proc.stderr
    rows = proc.stdout.splitlines()
    assert rows[2].startswith(f"| {parallel3_run.run_dir.name} | (baseline) |")
    assert rows[3].startswith("| fixed_gain | follower.law=fixed_gain | 0.5 |")
    assert roboat_command("compare", str(tmp_path), timeout_s=60).returncode == 2  # not a run directory


def test_a_run_follows_the_users_trajectory_file_from_its_first_pose(tmp_path):
    # a side step with a turn, far from the pool trajectory's start (2, 1.2, 0)
    mine = TrajectoryBuilder((8.0, 3.0, 1.0)).hold(1.0).move(-1.5, 0.8, 0.4, 6.0).hold(1.0).build()
    csv = tmp_path / "my_pool.csv"
    save_csv(mine, csv)
    out = tmp_path / "mine"
    started = time.monotonic()
    proc = roboat_command("run", "--scenario", "series3", "--trajectory", str(csv), "--out", str(out))
    command_s = time.monotonic() - started
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert f"(reference {csv})" in proc.stdout
    # the echo: the two followers' identical start-up line once, with their count
    follower_lines = [line for line in proc.stdout.splitlines() if "paper law" in line]
    assert len(follower_lines) == 1 and follower_lines[0].startswith("[follower x2] [INFO] "), follower_lines
    metrics = json.loads((out / "metrics.json").read_text())
    # ready_s: from the command's start to every node ready, before the run's own wall time
    assert 0.5 < metrics["ready_s"] < command_s - metrics["wall_s"], (metrics["ready_s"], command_s)
    mission_start_s = json.loads((out / "manifest.json").read_text())["mission_start_s"]
    assert metrics["duration_s"] == pytest.approx(mission_start_s + 8.0, abs=0.11) and metrics["scenario"] == "series3"
    # tracked: the structure started at the file's first pose and followed it
    assert metrics["max_position_error_m"] < 0.3 and metrics["abort_reason"] is None
    run = read_run(out)
    times = np.arange(0.0, 8.0, 0.5)  # on the reference's clock: the mission's, after the manoeuvre
    assert run.reference.sample_many(mission_start_s + times)[0] == pytest.approx(mine.sample_many(times)[0], abs=1e-6)
    end = run.truth_eta[np.searchsorted(run.truth_t, mission_start_s + 7.9)]
    assert end[:2] == pytest.approx([6.5, 3.8], abs=0.3)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["trajectory_file"] == str(csv) and manifest["parameters"]["plant"]["initial_pose"] == [8.0, 3.0, 1.0]
