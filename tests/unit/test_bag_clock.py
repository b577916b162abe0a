"""The bag's log and publish times from the middleware's wall-clock timestamps (roboat_bringup.bag_clock)."""

from __future__ import annotations

import struct

from roboat_bringup.bag_clock import BagClock, leading_stamp_ns

S = 1_000_000_000


def lockstep_clock() -> BagClock:
    clock = BagClock(sim_time=True, period_ns=S // 10)
    # the plant sent /clock = 0, 0.1 s, 0.2 s at wall 1000 s, 1003 s, 1004 s (a slow period first)
    for wall_s, sim_ns in ((1000, 0), (1003, S // 10), (1004, 2 * S // 10)):
        clock.on_clock(wall_s * S, sim_ns)
    return clock


def test_realtime_the_times_are_the_timestamps():
    clock = BagClock(sim_time=False)
    assert clock.times(5 * S, 5 * S + 300) == (5 * S + 300, 5 * S)


def test_sim_time_maps_a_wall_time_to_the_last_clock_sent_by_then():
    clock = lockstep_clock()
    assert clock.at(999 * S) == 0  # before the first /clock
    assert clock.at(1002 * S) == 0
    assert clock.at(1003 * S) == S // 10
    assert clock.at(1010 * S) == 2 * S // 10
    # sent in the first period, received two periods later: a recorder behind writes when it arrived
    assert clock.times(1001 * S, 1004 * S + 5) == (2 * S // 10, 0)


def test_the_stamp_floors_the_publish_time_and_reception_never_precedes_sending():
    clock = lockstep_clock()
    # the plant's samples of the period ending at 0.1 s go out just before its /clock = 0.1 s
    assert clock.times(1003 * S - 10, 1003 * S - 5, stamp_ns=S // 10) == (S // 10, S // 10)
    # a reception stamped before the sending (another machine's clock) is taken as the sending
    assert clock.times(1004 * S, 1003 * S, stamp_ns=None) == (2 * S // 10, 2 * S // 10)
    # a stamp more than a step ahead is the sender's claim (a wall-clock stamp in a simulated run)
    assert clock.times(1004 * S + 1, 1004 * S + 2, stamp_ns=1_797_000_000 * S) == (2 * S // 10, 2 * S // 10)
    assert clock.times(1003 * S + 1, 1003 * S + 2, stamp_ns=3 * S // 10) == (3 * S // 10, 3 * S // 10)  # 2 ahead
    assert clock.times(1003 * S + 1, 1003 * S + 2, stamp_ns=3 * S // 10 + 1) == (S // 10, S // 10)
    # a realtime bag keeps the source timestamp whatever the stamp says
    assert BagClock(sim_time=False).times(7 * S, 8 * S, stamp_ns=3 * S) == (8 * S, 7 * S)


def test_a_clock_that_goes_back_in_either_time_changes_nothing():
    clock = lockstep_clock()
    clock.on_clock(1005 * S, S // 10)  # a foreign /clock behind the plant's
    clock.on_clock(1002 * S, 5 * S)  # one sent earlier than the last taken
    assert clock.at(1010 * S) == 2 * S // 10


def test_the_leading_stamp_of_a_little_endian_cdr_message():
    data = b"\x00\x01\x00\x00" + struct.pack("<iI", 12, 345) + b"frame"
    assert leading_stamp_ns(data) == 12 * S + 345
    assert leading_stamp_ns(b"\x00\x00\x00\x00" + data[4:]) is None  # big endian: not read here
    assert leading_stamp_ns(data[:10]) is None
    assert leading_stamp_ns(b"\x00\x01\x00\x00" + struct.pack("<iI", 1, 2 * S)) is None  # nanosec out of range
