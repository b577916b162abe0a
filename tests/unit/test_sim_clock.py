"""A use_sim_time node's time only moves forward: a /clock going back is ignored and counted."""

from __future__ import annotations

from roboat_runtime.ros.sim_clock import MonotonicTime


def test_a_time_before_the_newest_is_ignored_and_counted_a_repeat_is_not():
    clock = MonotonicTime()
    offered = [0, 100, 100, 200, -1_000_000_000, 150, 300, 299]
    accepted = [clock.offer(t) for t in offered]
    assert accepted == [True, True, True, True, False, False, True, False]
    assert clock.now_ns == 300 and clock.backward_steps == 3
