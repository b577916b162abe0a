"""run --fault on a whole team: two short parallel3 runs (no identification manoeuvre, so the mission
starts at t = 0), one with the plant's, the command hook's and the rogue's faults at once, one with
a kill and --respawn; each shared by its assertions.

The respawn run is in real time: a restarted process takes seconds of wall clock to come up (16 s
on a loaded 2-core machine), and a lockstep plant that no longer waits for the dead robot can
finish a short run before that; in real time the run lasts as long as its simulated duration. The
lockstep rejoin (the plant waits for a tripped robot again from its first, stale, command) is a
unit test (tests/unit/test_faults.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from teamkit import FinishedRun, assert_clean_exit, run_team

SHORT = {"scenario": "parallel3", "seed": 1, "sets": ("follower.identification=none",)}
MANY = ("thruster:3:left@3", "dropout:3:odom@4-5", "nan:2@5", "delay:3:20", "rogue:2@7-8")


@pytest.fixture(scope="module")
def many_faults(tmp_path_factory: pytest.TempPathFactory) -> FinishedRun:
    run_dir = tmp_path_factory.mktemp("faults") / "run"
    return run_team(run_dir, **SHORT, duration_s=10.0, noise="none", faults=MANY)


@pytest.fixture(scope="module")
def kill_respawn(tmp_path_factory: pytest.TempPathFactory) -> FinishedRun:
    run_dir = tmp_path_factory.mktemp("kill") / "run"
    return run_team(run_dir, **SHORT, duration_s=30.0, mode="realtime", faults=("kill:2@3",), respawn=True)


def _messages(run: FinishedRun, *topics: str) -> dict[str, list]:
    out: dict[str, list] = {t: [] for t in topics}
    with AnyReader([run.run_dir / "bag"]) as reader:
        wanted = [c for c in reader.connections if c.topic in topics]
        for conn, _t, raw in reader.messages(connections=wanted):
            out[conn.topic].append(reader.deserialize(raw, conn.msgtype))
    return out


def _t(msg) -> float:  # noqa: ANN001 - a rosbags message with a header
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _events(run: FinishedRun) -> dict[str, list[dict]]:
    return {f["spec"]: f["events"] for f in run.metrics["faults"]}


def test_a_run_with_many_faults_ends_cleanly_and_lists_each_with_what_happened(many_faults):
    assert_clean_exit(many_faults.summary)
    events = _events(many_faults)
    assert list(events) == list(MANY)
    assert [e["what"] for e in events["thruster:3:left@3"]] == ["thruster left produces no force"]
    assert events["thruster:3:left@3"][0]["sim_time_s"] == pytest.approx(3.0)
    assert [e["sim_time_s"] for e in events["dropout:3:odom@4-5"]] == pytest.approx([4.0, 5.0])
    assert events["nan:2@5"][-1]["commands"] == 10
    assert events["delay:3:20"][0]["what"] == "every command published 20 ms late"
    rogue = events["rogue:2@7-8"][-1]
    assert rogue["commands"] > 0


def test_the_plant_applies_the_thruster_and_dropout_faults(many_faults):
    got = _messages(many_faults, "/sim/thrusters/applied", "/r3/lidar/odom", "/r3/imu")
    left = [(_t(m), m.effort[list(m.name).index("r3/left")]) for m in got["/sim/thrusters/applied"]]
    assert any(abs(f) > 1e-6 for t, f in left if t < 3.0 - 1e-6), "it pushed before it failed"
    assert all(f == 0.0 for t, f in left if t >= 3.0 - 1e-6)
    odom = [_t(m) for m in got["/r3/lidar/odom"]]
    assert not [t for t in odom if 4.0 - 1e-6 <= t < 5.0 - 1e-6]
    assert any(t < 4.0 for t in odom) and any(t >= 5.0 for t in odom)
    assert len(got["/r3/imu"]) >= 10 * 50 * 0.99, "the imu of the same robot keeps coming"


def test_the_bad_commands_are_rejected_and_nothing_recorded_is_non_finite(many_faults):
    """The nan fault's and the rogue's commands are rejected by the plant (by reason) and kept out
    of the bag by the recorder; the plant's output and the robots' estimates stay finite."""
    topics = ("/sim/thrusters/applied", "/sim/structure/odom", "/r1/ekf/odom", "/r2/ekf/odom", "/r3/ekf/odom",
              "/r1/wrench", "/r2/wrench", "/r3/wrench", "/r2/thrusters/command")
    got = _messages(many_faults, *topics, "/diagnostics")
    for name in topics:
        assert got[name], name
    for m in got["/sim/thrusters/applied"]:
        assert all(math.isfinite(e) for e in m.effort)
    for name in ("/sim/structure/odom", "/r1/ekf/odom", "/r2/ekf/odom", "/r3/ekf/odom"):
        assert all(math.isfinite(v) for m in got[name] for v in (m.pose.pose.position.x, m.pose.pose.position.y,
                                                                  m.twist.twist.linear.x)), name
    assert all(math.isfinite(e) and abs(e) < 1e3 for m in got["/r2/thrusters/command"] for e in m.effort)
    counts = [{kv.key: int(kv.value) for kv in s.values if kv.key.endswith("_count")}
              for m in got["/diagnostics"] for s in m.status if s.name == "/sim/plant: r2 commands"]
    assert counts[-1]["malformed_count"] >= 10 + 1, "the nan fault's 10 and the rogue's NaN commands"
    assert counts[-1]["unauthenticated_count"] >= 1, "the rogue's 1e6 N commands carry no tag"
    assert many_faults.metrics["position_rms_m"] < 0.2


def test_a_killed_robot_is_an_expected_death_and_its_respawned_nodes_rejoin(kill_respawn):
    assert_clean_exit(kill_respawn.summary)
    assert "r2" not in kill_respawn.summary.exit_codes and kill_respawn.summary.exit_codes["r2-respawn"] == 0
    kill, respawn = _events(kill_respawn)["kill:2@3"]
    assert kill["kind"] == "kill" and kill["exit"] == -9 and 3.0 <= kill["sim_time_s"] < 3.5
    assert respawn["kind"] == "respawn" and respawn["sim_time_s"] >= kill["sim_time_s"]
    got = _messages(kill_respawn, "/r2/thrusters/command", "/diagnostics", "/sim/structure/odom")
    origin = _t(got["/sim/structure/odom"][0])  # real-time stamps: the run's time counts from the first
    stamps = np.array([_t(m) for m in got["/r2/thrusters/command"]]) - origin
    after = stamps[stamps > kill["sim_time_s"] + 1e-6]
    # the new follower commands at the control rate from its first command to the end
    assert len(after) >= 30 and len(after) >= 0.8 * (stamps[-1] - after[0]) * 10
    assert stamps[-1] > 30.0 - 1.0
    statuses = [{kv.key: kv.value for kv in s.values} for m in got["/diagnostics"] for s in m.status
                if s.name == "/sim/plant: r2 commands"]
    assert any(s["watchdog_zeroed"] == "true" for s in statuses), "the plant's watchdog tripped on the dead robot"
    assert statuses[-1]["watchdog_zeroed"] == "false", "the plant takes the respawned robot's commands again"
