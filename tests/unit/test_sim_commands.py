"""Thrust command checks, the per-period command buffer and its watchdog, and the diagnostics report."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from roboat_runtime.diagnostics import OK, WARN
from roboat_runtime.ros.convert import stamp_to_ns
from roboat_sim.command_buffer import CommandBuffer
from roboat_sim.plant_diagnostics import ClockStats, clock_status, robot_statuses
from roboat_sim.thrust_command import BadCommand, parse_thrusts

T = 100_000_000
TIMEOUT = 500_000_000
NAMES = ["left", "right", "anterior", "rear"]


def test_names_in_any_order_map_to_left_right_anterior_rear():
    f = parse_thrusts(["rear", "left", "anterior", "right"], [4.0, 1.0, 3.0, 2.0])
    assert f.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert stamp_to_ns(Time(sec=3, nanosec=5)) == 3_000_000_005


@pytest.mark.parametrize("names, efforts, reason", [
    (NAMES, [math.nan, 0.0, 0.0, 0.0], "not finite"),
    (NAMES, [0.0, math.inf, 0.0, 0.0], "not finite"),
    (NAMES, [0.0, 0.0, -math.inf, 0.0], "not finite"),
    (["left", "right", "anterior", "bow"], [0.0] * 4, "unknown thruster name 'bow'"),
    (["left", "right", "anterior"], [0.0] * 3, "expected 4 names"),
    (NAMES + ["rear"], [0.0] * 5, "expected 4 names"),
    (["left", "left", "anterior", "rear"], [0.0] * 4, "named twice"),
    (NAMES, [0.0, 0.0], "effort has 2 values for 4 names"),
    (NAMES, [], "effort has 0 values"),
])
def test_malformed_commands_are_rejected_with_a_reason(names, efforts, reason):
    with pytest.raises(BadCommand, match=reason):
        parse_thrusts(names, efforts)


def cmd(v: float) -> np.ndarray:
    return np.full(4, v)


def test_lockstep_uses_the_command_stamped_exactly_at_the_period_start():
    buf = CommandBuffer(2, TIMEOUT, T)
    buf.start(0)
    assert buf.missing(0) == [0, 1]
    assert buf.offer_stamped(0, 0, cmd(1.0)) is None
    # stamped for a period the plant has not reached: no controller has its samples yet
    assert buf.offer_stamped(0, T, cmd(9.0)) == "future"
    assert buf.missing(0) == [1]
    buf.offer_stamped(1, 0, cmd(2.0))
    assert buf.missing(0) == []
    assert buf.take_period(0)[:, 0].tolist() == [1.0, 2.0]
    assert buf.due_ns == T and buf.missing(T) == [0, 1]
    # A command for a period already run is stale: counted, not used.
    assert buf.offer_stamped(1, 0, cmd(5.0)) == "stale"
    assert buf.offer_stamped(0, T, cmd(9.0)) is None
    assert buf.take_period(T)[:, 0].tolist() == [9.0, 2.0]
    assert buf.stats[1].held == 1 and buf.stats[0].held == 0
    assert (buf.stats[0].future, buf.stats[1].stale, buf.stats[0].rejected, buf.stats[1].rejected) == (1, 1, 1, 1)
    assert buf.rejected_commands == 2 and buf.rejected_by_reason()["future"] == 1


def test_realtime_rejects_a_command_out_of_order_or_more_than_a_period_ahead():
    buf = CommandBuffer(1, TIMEOUT, T)
    buf.start(0)
    assert buf.offer_latest(0, 5 * T, cmd(1.0), 5 * T) is None
    assert buf.offer_latest(0, 5 * T + 1, cmd(2.0), 5 * T) is None, "the same stamp again is not out of order"
    assert buf.offer_latest(0, 5 * T + 2, cmd(3.0), 4 * T) == "out_of_order"
    assert buf.offer_latest(0, 5 * T + 3, cmd(4.0), 6 * T + 4) == "future"
    assert buf.offer_latest(0, 5 * T + 3, cmd(5.0), 6 * T + 3) is None, "exactly one period ahead is accepted"
    assert buf.take_latest(5 * T + 4)[0, 0] == 5.0
    assert (buf.stats[0].accepted, buf.stats[0].out_of_order, buf.stats[0].future) == (3, 1, 1)


def test_the_callers_rejections_are_counted_by_reason():
    buf = CommandBuffer(2, TIMEOUT, T)
    buf.reject(1, "unauthenticated")
    buf.reject(1, "malformed")
    with pytest.raises(ValueError, match="unknown reason"):
        buf.reject(0, "rude")
    assert buf.stats[1].rejected == 2 and buf.stats[0].rejected == 0
    assert buf.rejected_by_reason() == {"malformed": 1, "unauthenticated": 1, "stale": 0, "future": 0,
                                        "out_of_order": 0}


def test_the_watchdog_holds_the_last_command_until_it_is_older_than_the_timeout():
    buf = CommandBuffer(1, TIMEOUT, T)
    buf.start(0)
    buf.offer_stamped(0, 0, cmd(3.0))
    held = [buf.take_period(k * T)[0, 0] for k in range(8)]
    # age 0 .. 0.5 s holds (not older than 0.5 s); 0.6 s is older: zero
    assert held == [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 0.0, 0.0]
    assert buf.stats[0].zeroed and buf.stats[0].watchdog_trips == 1
    assert not buf.live(0, 6 * T) and buf.missing(6 * T) == [], "a tripped robot is not waited for"
    buf.offer_stamped(0, 8 * T, cmd(1.0))
    assert buf.take_period(8 * T)[0, 0] == 1.0 and not buf.stats[0].zeroed
    assert buf.age_s(0, 9 * T) == pytest.approx(0.1)


def test_a_robot_that_never_commanded_is_waited_for_until_the_timeout_from_the_start():
    buf = CommandBuffer(2, TIMEOUT, T)
    buf.start(10 * T)
    assert buf.missing(10 * T) == [0, 1]
    assert buf.missing(15 * T) == [0, 1]
    assert buf.missing(16 * T) == []
    assert buf.take_period(16 * T).tolist() == [[0.0] * 4, [0.0] * 4]
    assert not buf.stats[0].zeroed, "never commanded is not a watchdog trip"


def test_realtime_keeps_the_latest_command_and_zeroes_it_after_the_timeout():
    buf = CommandBuffer(1, TIMEOUT, T)
    buf.start(0)
    buf.offer_latest(0, 1_000_000_000, cmd(1.0), 1_000_000_000)
    buf.offer_latest(0, 1_050_000_000, cmd(2.0), 1_000_000_000)
    assert buf.take_latest(1_500_000_000)[0, 0] == 2.0
    assert buf.take_latest(1_550_000_000)[0, 0] == 2.0
    assert buf.take_latest(1_550_000_001)[0, 0] == 0.0
    assert buf.stats[0].watchdog_trips == 1 and buf.stats[0].accepted == 2


def test_statuses_name_each_concern_with_units_in_the_keys():
    buf = CommandBuffer(2, TIMEOUT, T)
    buf.start(0)
    buf.offer_stamped(0, 0, cmd(1.0))
    buf.take_period(0)
    for k in range(1, 8):
        buf.take_period(k * T)
    for _ in range(4):
        buf.reject(1, "unauthenticated")
    statuses = robot_statuses(buf, [0, 3], 7 * T)
    assert [s.concern for s in statuses] == ["r1 commands", "r2 commands"]
    assert [s.hardware_id for s in statuses] == ["r1", "r2"]
    r1, r2 = statuses
    assert r1.level == WARN and r1.value("watchdog_zeroed") == "true"
    assert float(r1.value("command_age_s")) == pytest.approx(0.7)
    assert r2.value("command_age_s") == "", "r2 never commanded: no age"
    assert r2.value("rejected_count") == "4" and r2.value("saturated_count") == "3" and r2.level == OK
    assert r2.value("unauthenticated_count") == "4" and r2.value("stale_count") == "0"
    clock = clock_status(ClockStats("lockstep", started=True, finished=True, lockstep_timeouts=2))
    assert clock.message == "finished" and clock.level == WARN and clock.value("lockstep_timeouts_count") == "2"
    assert clock.hardware_id == "sim"
    rejecting = clock_status(ClockStats("lockstep", commands_authenticated=True,
                                        rejected_by_reason=buf.rejected_by_reason()))
    assert rejecting.value("rejected_commands_count") == "4"
    assert rejecting.value("rejected_unauthenticated_count") == "4" and rejecting.value("rejected_future_count") == "0"
    assert rejecting.value("commands_authenticated") == "true"
    assert clock_status(ClockStats("lockstep", clock_backward_ignored=3)).value("clock_backward_ignored_count") == "3"
    quiet = clock_status(ClockStats("lockstep", started=True, lockstep_timeouts=2, lockstep_timeouts_reported=2))
    assert quiet.level == OK and quiet.message == "running"


def test_realtime_counts_a_command_late_when_a_step_after_the_one_it_was_due_for_has_run():
    buf = CommandBuffer(2, TIMEOUT, T)
    buf.start(0)
    buf.stepped(0)
    buf.stepped(T + 7)  # realtime steps end anywhere: the samples are stamped there
    # stamped at the boundary T, the estimate closed with the samples of the step ending at T + 7:
    # due before the next step, which has not run yet
    buf.offer_latest(0, T + 50, cmd(1.0), T)
    buf.stepped(2 * T + 3)
    buf.offer_latest(1, 2 * T + 60, cmd(1.0), T)  # the same answer after the next step ran: late
    assert (buf.stats[0].late, buf.stats[1].late) == (0, 1)
    assert buf.late_commands == 1 and buf.commands_received == 2
    # the step starting at 2 T + 3 wants answers to the samples published then
    assert buf.behind(T + 7) == [] and buf.behind(2 * T + 3) == [0, 1]
    buf.offer_latest(0, 2 * T + 70, cmd(1.0), 2 * T)
    assert buf.behind(2 * T + 3) == [1]
