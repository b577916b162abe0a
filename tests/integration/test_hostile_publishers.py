"""Who may command a boat, and the record stays true (docs/security.md), with a real team: a rogue
process (roboat_testbed.rogue_node, no command key) sends r2 NaN and 1e6 N commands, publishes a
/r1/reference 50 m away and a /clock one second behind. The run tracks exactly as the same seed's
run without it (lockstep is bit-reproducible), the bag holds no non-finite value and no rogue
command, and the rejections are counted."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader

from roboat_bringup.orchestrator import Team
from roboat_bringup.ros.record_filter import all_finite
from roboat_bringup.team_plan import RunOptions
from roboat_runtime import command_auth
from roboat_runtime.ros.qos import message_class
from teamkit import assert_clean_exit, start_beside

DURATION_S = 12.0
ROGUE = ["--robot", "2", "--from-s", "3", "--to-s", "11", "--reference", "--clock-back"]


def _run(run_dir, rogue: bool):
    team = Team(RunOptions(scenario="parallel3", seed=1, duration_s=DURATION_S), run_dir=run_dir, echo=None)
    proc, sent = None, {}
    try:
        team.start()
        if rogue:
            proc = start_beside(team, ["-m", "roboat_testbed.rogue_node", *ROGUE], with_key=False,
                                stderr=subprocess.PIPE)
        team.wait_ready(timeout_s=120.0)
        team.start_plant()
        assert team.wait_done(timeout_s=300.0)
    finally:
        summary = team.finish()
        if proc is not None:
            proc.send_signal(2)
            out, err = proc.communicate(timeout=20)
            assert out.strip(), f"the rogue said nothing: {err[-2000:]}"
            sent = json.loads(out.strip().splitlines()[-1])
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return summary, metrics, sent


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile")
    return _run(base / "calm", rogue=False), _run(base / "rogue", rogue=True), base / "rogue"


def test_a_rogue_publisher_changes_nothing_and_leaves_no_trace_in_the_record(runs):
    (calm_summary, calm, _), (summary, metrics, sent), run_dir = runs
    assert_clean_exit(calm_summary)
    assert_clean_exit(summary)
    assert sent["commands"] > 50 and sent["references"] == 1 and sent["clocks"] > 20, sent
    # the team did not notice: the same seed tracks identically
    for key in ("position_rms_m", "heading_rms_deg", "max_position_error_m"):
        assert metrics[key] == calm[key], key
    assert "digest" in metrics["reference_scored"]
    # the bag: no non-finite value anywhere, no rogue command (all of r2's commands are tagged, finite)
    r2_commands = 0
    with AnyReader([run_dir / "bag"]) as reader:
        for conn, _t, raw in reader.messages():
            if conn.msgtype == "tf2_msgs/msg/TFMessage":  # the recorder's /tf: no rclpy class (no wheel)
                tf = reader.deserialize(raw, conn.msgtype).transforms
                assert np.all(np.isfinite([[t.transform.translation.x, t.transform.translation.y, t.transform.rotation.z,
                                            t.transform.rotation.w] for t in tf])), conn.topic
                continue
            msg = deserialize_message(raw, message_class(conn.msgtype))
            assert all_finite(msg), conn.topic
            if conn.topic == "/r2/thrusters/command":
                r2_commands += 1
                assert command_auth.split_frame(msg.header.frame_id)[1] is not None
                assert np.max(np.abs(msg.effort)) < 1e5
        topics = {c.topic for c in reader.connections}
    assert r2_commands >= 100 and "/r1/reference" in topics
    rejected = json.loads((run_dir / "stats" / "recorder.rejected.json").read_text())
    # half the rogue's commands are NaN (non-finite, whoever sent them), half 1e6 N without a tag
    assert rejected["unauthenticated"] == {"/r2/thrusters/command": sent["commands"] // 2}
    assert rejected["non_finite"] == {"/r2/thrusters/command": sent["commands"] // 2}, "the nodes' own are finite"
    # the plant counted them, by reason, in its diagnostics
    with AnyReader([run_dir / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic == "/diagnostics"]
        clock = [{kv.key: kv.value for kv in st.values} for c, _t, raw in reader.messages(connections=conns)
                 for st in reader.deserialize(raw, c.msgtype).status if st.name == "/sim/plant: clock"]
    final = clock[-1]
    # the NaN commands fail the plant's check of the values first (malformed), the 1e6 N ones the tag
    assert int(final["rejected_malformed_count"]) > 0 and int(final["rejected_unauthenticated_count"]) > 0
    assert sent["commands"] - 2 <= int(final["rejected_commands_count"]) <= sent["commands"], (final, sent)
    assert final["commands_authenticated"] == "true"
    assert int(final["clock_backward_ignored_count"]) > 0, "the rogue's /clock, seen and ignored by the plant"
