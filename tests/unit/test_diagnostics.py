"""The one diagnostics type every node reports with, its value texts, and its message converter."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from roboat_runtime.diagnostics import ERROR, OK, STALE, WARN, Level, Status, publish_phase_s, value_text
from roboat_runtime.ros.diagnostics import diagnostic_array


def test_levels_are_the_numeric_levels_of_diagnostic_status():
    assert [bytes([int(level)]) for level in (OK, WARN, ERROR, STALE)] == [
        DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE]


@pytest.mark.parametrize("value, text", [
    (True, "true"), (False, "false"), (np.bool_(True), "true"),
    (0.1234567891, "0.123457"), (1234567.0, "1.23457e+06"), (2.5, "2.5"), (np.float32(0.5), "0.5"),
    (float("nan"), "nan"), (float("inf"), "inf"),
    (np.array([1.0, -0.25]), "[1, -0.25]"), (np.array([[1.0], [2.0]]), "[1, 2]"), (np.array([], float), "[]"),
    (None, ""), (3, "3"), (np.int64(7), "7"), ("paper", "paper"),
])
def test_value_text_writes_every_kind_of_value_one_way(value, text):
    assert value_text(value) == text


def test_from_values_keeps_the_order_and_formats_each_value():
    status = Status.from_values("clock", WARN, "running", {"started": True, "sim_time_s": 1 / 3, "periods_count": 4})
    assert status.values == (("started", "true"), ("sim_time_s", "0.333333"), ("periods_count", "4"))
    assert status.keys() == ("started", "sim_time_s", "periods_count")
    assert status.value("sim_time_s") == "0.333333" and status.level is Level.WARN
    with pytest.raises(KeyError):
        status.value("missing")


def test_only_ok_is_healthy_and_a_status_is_frozen():
    assert Status("a", OK, "ok").healthy
    assert not any(Status("a", level, "x").healthy for level in (WARN, ERROR, STALE))
    with pytest.raises(dataclasses.FrozenInstanceError):
        Status("a", OK, "ok").level = ERROR


def test_the_converter_names_each_status_after_its_node_and_concern():
    statuses = [
        Status.from_values("nmpc", ERROR, "last solve: hold", {"solve_ms": 2.5, "safe_holds": 1}),
        Status.from_values("r2 commands", OK, "commanded", {"watchdog_zeroed": False}, hardware_id="r2"),
    ]
    array = diagnostic_array(statuses, "/r1/leader", "r1", 3_250_000_000)
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (3, 250_000_000)
    nmpc, robot = array.status
    assert nmpc.name == "/r1/leader: nmpc" and nmpc.level == DiagnosticStatus.ERROR
    assert nmpc.message == "last solve: hold" and nmpc.hardware_id == "r1"
    assert [(kv.key, kv.value) for kv in nmpc.values] == [("solve_ms", "2.5"), ("safe_holds", "1")]
    assert robot.name == "/r1/leader: r2 commands" and robot.level == DiagnosticStatus.OK
    assert robot.hardware_id == "r2", "a status naming its own hardware keeps it"


def test_a_large_teams_nodes_publish_their_diagnostics_spread_over_the_period():
    # the canal's 65 robots: an ekf each, the leader and 64 followers; lockstep steps 0.1 s, so a
    # node's report goes out in the step its phase falls in
    names = [f"/r{k}/ekf" for k in range(1, 66)] + ["/r1/leader"] + [f"/r{k}/follower" for k in range(2, 66)]
    phases = [publish_phase_s(name, 1.0) for name in names]
    assert all(0.0 <= p < 1.0 for p in phases)
    assert phases == [publish_phase_s(name, 1.0) for name in names]  # the same from run to run
    per_step = np.bincount([int(p / 0.1) for p in phases], minlength=10)
    assert per_step.max() <= 25, per_step  # all 131 at once is what lost reports
    assert publish_phase_s("/r1/ekf", 2.0) == pytest.approx(2.0 * publish_phase_s("/r1/ekf", 1.0))
