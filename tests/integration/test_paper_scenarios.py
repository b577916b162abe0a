"""The paper's experiments end to end over topics, recorded and reported.

The bounds are statements that hold over seeds (seeds 1-5 are in docs/results.md); the tuned
figures of one seed, e.g. the overall consensus error of the default runs, are measured by
``./scripts/roboat bench --only seeds``, not asserted here."""

from __future__ import annotations

import json
import math

import pytest
from PIL import Image
from rosbags.highlevel import AnyReader

from teamkit import assert_clean_exit, roboat_command
from roboat_bringup.metrics import PHASES
from roboat_bringup.scenarios import get_scenario
from roboat_runtime import contract
from roboat_bringup.animation import MAX_FRAMES
from roboat_bringup.report import ANIMATION, TIMING_FIELDS

PNGS = ("trajectory.png", "orientation.png", "velocities.png", "forces.png", "consensus.png")
TIMING = TIMING_FIELDS  # the keys that follow the machine, not the run


def check_run(run_dir, metrics):
    """What every paper scenario must deliver: tracking, cooperation, a complete bag."""
    assert metrics["position_rms_m"] <= 0.10
    assert metrics["heading_rms_deg"] <= 3.0
    assert metrics["messages_dropped"] == 0
    assert metrics["lockstep_timeouts"] == 0  # every period stepped with every robot's command
    assert metrics["abort_reason"] is None  # the watchdog let it run to its end
    # the scenario's identification manoeuvre first, then its whole reference
    mission_start_s = json.loads((run_dir / "manifest.json").read_text())["mission_start_s"]
    assert mission_start_s > 0.0
    assert metrics["duration_s"] == pytest.approx(mission_start_s + get_scenario(metrics["scenario"]).duration_s,
                                                  abs=0.2)
    # the paper law agrees with the leader on the steady legs; ramps and the turn are where its lag
    # and omega x r show (docs/results.md: the phases, over seeds)
    assert metrics["consensus_force_rel_error_by_phase"]["cruise"] <= 0.15
    assert metrics["consensus_force_rel_error"] <= 0.25
    assert sum(metrics["consensus_phase_share"][p] for p in PHASES) == pytest.approx(1.0, abs=1e-5)  # rounded
    assert metrics["consensus_phase_share"]["cruise"] > 0.3 and metrics["consensus_phase_share"]["turning"] > 0.1
    # the ideal run of the same reference (exact tracking and sensing) agrees better than the run
    assert 0.0 < metrics["consensus_force_rel_error_floor"] < metrics["consensus_force_rel_error"]
    for png in PNGS:
        assert (run_dir / "report" / png).stat().st_size > 10_000
        # the paper's copy: vector, titled with the run (its text kept as text)
        svg = (run_dir / "report" / png).with_suffix(".svg").read_text()
        assert f"{metrics['scenario']}, seed {metrics['seed']}, commit " in svg, png
    # the velocities are the robots' estimates (ekf/odom), over the raw LiDAR odometry
    velocities = (run_dir / "report" / "velocities.svg").read_text()
    assert "estimate, leader R1" in velocities and "raw LiDAR odometry" in velocities
    with Image.open(run_dir / "report" / ANIMATION) as gif:  # the run from above
        assert gif.format == "GIF" and 10 <= gif.n_frames <= MAX_FRAMES
    with AnyReader([run_dir / "bag"]) as reader:
        assert sum(1 for _ in reader.messages()) == metrics["messages_recorded"]
        assert reader.message_count == metrics["messages_recorded"] == sum(metrics["messages_recorded_by_topic"].values())
        recorded = {c.topic: c.msgtype for c in reader.connections}
        # every robot's outputs from the first period on: a writer that matched the recorder only
        # after the plant started would have lost its first samples (the start-up waits for that)
        first: dict[str, float] = {}
        wanted = [c for c in reader.connections if c.topic.endswith(("/lidar/odom", "/ekf/odom"))]
        for conn, _t, raw in reader.messages(connections=wanted):
            if conn.topic not in first:
                stamp = reader.deserialize(raw, conn.msgtype).header.stamp
                first[conn.topic] = stamp.sec + stamp.nanosec * 1e-9
    assert len(first) == 6 and len(set(first.values())) == 1, first
    for name, msg_type in contract.expected_topics(3).items():
        if name.startswith("/baseline"):
            continue
        assert recorded.get(name) == msg_type, name


def test_parallel3_tracks_cooperates_and_records_everything(parallel3_run):
    assert_clean_exit(parallel3_run.summary)
    check_run(parallel3_run.run_dir, parallel3_run.metrics)
    m = parallel3_run.metrics
    # the followers push with the leader: they bring most of the force (3 robots: share -> 1)
    assert m["follower_force_share"] > 0.7


def test_series3_through_the_command_line(tmp_path):
    out = tmp_path / "series3"
    proc = roboat_command("run", "--scenario", "series3", "--seed", "1", "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    metrics = json.loads((out / "metrics.json").read_text())
    check_run(out, metrics)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 1 and manifest["scenario"] == "series3" and manifest["git"]["sha"]
    assert manifest["parameters"]["plant"]["seed"] == 1


def test_the_same_seed_gives_the_same_metrics(tmp_path):
    runs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        proc = roboat_command("run", "--duration", "25", "--seed", "7", "--out", str(out), "--quiet")
        assert proc.returncode == 0, proc.stderr[-3000:]
        runs.append({k: v for k, v in json.loads((out / "metrics.json").read_text()).items() if k not in TIMING})
    assert [r["lockstep_timeouts"] for r in runs] == [0, 0]  # a late command breaks reproducibility
    # The plant's /diagnostics also runs on its wall clock (a stalled lockstep still reports), and
    # /roboat/publisher_matches has one report per DDS match change, so those counts, and the
    # total, follow the wall time and the discovery; every other stream must be equal.
    for r in runs:
        r.pop("messages_recorded")
        assert r["messages_recorded_by_topic"].pop("/diagnostics") > 0
        assert r["messages_recorded_by_topic"].pop("/roboat/publisher_matches") > 0
    assert len(runs[0]["messages_recorded_by_topic"]) > 20  # the sim-time streams are compared
    differ = {k: (v, runs[1].get(k)) for k, v in runs[0].items() if v != runs[1].get(k)}
    assert not differ, differ
    other = tmp_path / "other"
    assert roboat_command("run", "--duration", "25", "--seed", "8", "--out", str(other), "--quiet").returncode == 0
    metrics = json.loads((other / "metrics.json").read_text())
    assert metrics["position_rms_m"] != runs[0]["position_rms_m"]  # the seed reaches the noise
    assert not math.isnan(metrics["position_rms_m"])
