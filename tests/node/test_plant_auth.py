"""Who may command a boat: a plant given the run's key obeys only commands tagged with it, over
real topics (docs/security.md). A foreign publisher on r2's command topic (untagged 1e6 N, a tag
made with another key, r1's genuine command replayed on r2's topic, a genuine command for a later
period) is rejected, counted by reason, and never takes r2's slot."""

from __future__ import annotations

import numpy as np
import pytest

from roboat_runtime import command_auth as auth
from roboat_runtime.contract import topic, topic_name
from roboat_runtime.ros.qos import message_class, qos_profile

from test_plant_lockstep import LOAD_SAFE_TIMEOUT_S, applied_by_period, plant_status
from test_plant_support import T_NS, command, run_lockstep

KEY = bytes(range(7, 39))
OWN = [1.0, 1.0, 0.5, 0.5]


def tagged(efforts, robot: int, t_ns: int, key: bytes = KEY):
    msg = command(efforts)
    msg.header.frame_id = auth.tagged_frame(
        f"r{robot}/base_link", auth.tag(key, f"r{robot}", t_ns, auth.thrust_bytes(efforts)))
    return msg


def test_a_foreign_publisher_on_a_command_topic_is_rejected_before_it_takes_the_slot(ros, monkeypatch):
    monkeypatch.setenv(auth.COMMAND_KEY_ENV, KEY.hex())
    rogue_node = ros.node("rogue")
    spec = topic("thrust_command")
    rogue = rogue_node.create_publisher(message_class(spec.msg_type), topic_name("thrust_command", 2),
                                        qos_profile(spec.qos))

    def policy(k, t, odom):
        if k == 2:
            for msg, stamp in ((command([1e6, 1e6, 0.0, 0.0]), t),  # untagged, finite, huge
                               (tagged([6.0, -6.0, 6.0, -6.0], 2, t, key=bytes(32)), t),  # another key
                               (tagged(OWN, 1, t), t),  # r1's tag replayed on r2's topic
                               (tagged([6.0, 6.0, 6.0, 6.0], 2, t + T_NS), t + T_NS)):  # a later period
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                rogue.publish(msg)
        return tagged(OWN, k, t)

    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "none", "lockstep_timeout_s": LOAD_SAFE_TIMEOUT_S},
                       policy, robots=3, duration_s=1.0, diagnostics=True)
    for robot in (1, 2, 3):
        applied = applied_by_period(run, robot)
        for period in range(10):
            assert applied[period * T_NS] == pytest.approx(OWN, abs=0.0), (robot, period)
    ros.spin_until(lambda: int(plant_status(run, 2)["unauthenticated_count"]) >= 27, 5.0)
    r2 = plant_status(run, 2)
    # each period's three forgeries arrive before or after the plant stepped: all are refused
    clock = plant_status(run)
    timeouts = int(clock["lockstep_timeouts_count"])  # a loaded machine: r2's own command came late
    assert int(r2["unauthenticated_count"]) >= 27
    assert 10 - timeouts <= int(r2["accepted_count"]) <= 10, "only r2's own commands took its slot"
    assert int(r2["future_count"]) + int(r2["stale_count"]) >= 9, r2
    assert plant_status(run, 1)["rejected_count"] == "0"
    assert clock["commands_authenticated"] == "true"
    assert int(clock["rejected_commands_count"]) == int(r2["rejected_count"])
    assert np.isfinite(float(clock["sim_time_s"]))
