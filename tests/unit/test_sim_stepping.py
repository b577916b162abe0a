"""The plant's stepping policy without ROS: who blocks a lockstep period, the wall-clock timeout,
and the realtime catch-up limit."""

from __future__ import annotations

import numpy as np
import pytest

from roboat_sim.command_buffer import CommandBuffer
from roboat_sim.stepping import REALTIME_MAX_CATCH_UP_PERIODS, SteppingPolicy

T = 100_000_000  # control period [ns]
WATCHDOG = 500_000_000  # command_timeout [ns]
WAIT = 2.0  # lockstep_timeout_s


def cmd(value: float) -> np.ndarray:
    return np.full(4, value)


def policy(robots: int = 3) -> SteppingPolicy:
    buf = CommandBuffer(robots, WATCHDOG, T)
    buf.start(0)
    return SteppingPolicy(buf, T, WAIT)


def test_a_live_robot_without_its_command_blocks_the_period():
    p = policy()
    p.commands.offer_stamped(0, 0, cmd(1.0))
    assert p.after_command(0) is None
    p.commands.offer_stamped(2, 0, cmd(3.0))
    assert p.after_command(0) is None, "r2 is live and has not commanded t = 0"
    assert p.lockstep_tick(0, waited_s=WAIT) is None, "a wait of exactly the timeout is still waiting"
    p.commands.offer_stamped(1, 0, cmd(2.0))
    step = p.after_command(0)
    assert step is not None and step.t_end_ns == T and not step.timed_out and step.skip_to_ns is None
    assert step.commands[:, 0].tolist() == [1.0, 2.0, 3.0]
    assert p.lockstep_timeouts == 0


def test_the_tick_steps_a_complete_period_without_waiting():
    p = policy(robots=1)
    p.commands.offer_stamped(0, 0, cmd(1.0))
    step = p.lockstep_tick(0, waited_s=0.0)
    assert step is not None and step.t_end_ns == T and step.commands[0, 0] == 1.0


def test_the_timeout_steps_on_held_commands_and_names_who_was_missing():
    p = policy()
    for robot in range(3):
        p.commands.offer_stamped(robot, 0, cmd(robot + 1.0))
    assert p.after_command(0) is not None
    p.commands.offer_stamped(0, T, cmd(5.0))
    step = p.lockstep_tick(T, waited_s=WAIT + 0.01)
    assert step is not None and step.timed_out and step.missing == (1, 2)
    assert step.t_end_ns == 2 * T
    assert step.commands[:, 0].tolist() == [5.0, 2.0, 3.0], "the missing robots hold their last valid command"
    assert p.lockstep_timeouts == 1
    assert p.commands.stats[1].held == 1 and p.commands.stats[2].held == 1


def test_a_robot_whose_watchdog_tripped_is_not_waited_for():
    p = policy(robots=2)
    p.commands.offer_stamped(0, 0, cmd(1.0))
    p.commands.offer_stamped(1, 0, cmd(2.0))
    assert p.after_command(0) is not None
    t = T
    while t <= WATCHDOG:  # r2 is silent from t = T on: live while its command (t = 0) is within the watchdog
        p.commands.offer_stamped(0, t, cmd(1.0))
        assert p.after_command(t) is None, t
        step = p.lockstep_tick(t, waited_s=WAIT + 1.0)
        assert step.missing == (1,)
        t = step.t_end_ns
    p.commands.offer_stamped(0, t, cmd(1.0))
    step = p.after_command(t)
    assert step is not None and not step.timed_out, "r2's watchdog has tripped: r1 alone completes the period"
    assert step.commands[1].tolist() == [0.0] * 4
    assert p.lockstep_timeouts == WATCHDOG // T


def test_realtime_steps_to_now_and_skips_beyond_the_catch_up_limit():
    p = SteppingPolicy(CommandBuffer(1, WATCHDOG, T), T, WAIT)
    p.commands.start(0)
    p.commands.offer_latest(0, 0, cmd(2.0), 0)
    assert p.realtime_tick(10 * T, 10 * T) is None and p.realtime_tick(10 * T, 10 * T - 1) is None
    near = p.realtime_tick(0, REALTIME_MAX_CATCH_UP_PERIODS * T)
    assert near.t_end_ns == REALTIME_MAX_CATCH_UP_PERIODS * T and near.skip_to_ns is None
    assert near.commands[0, 0] == 2.0 and p.realtime_skipped_s == 0.0
    now = (REALTIME_MAX_CATCH_UP_PERIODS + 3) * T
    far = p.realtime_tick(0, now)
    assert far.skip_to_ns == now - T and far.t_end_ns == now
    assert p.realtime_skipped_s == pytest.approx((now - T) * 1e-9)


def test_realtime_commands_are_the_watchdogs_at_the_time_the_step_starts():
    p = SteppingPolicy(CommandBuffer(1, WATCHDOG, T), T, WAIT)
    p.commands.start(0)
    p.commands.offer_latest(0, 0, cmd(2.0), 0)
    # Far behind: the step starts one period before now, past the command's watchdog: zero thrust.
    far = p.realtime_tick(0, WATCHDOG + 2 * T)
    assert far.skip_to_ns == WATCHDOG + T and far.commands[0].tolist() == [0.0] * 4
    # Within the limit, from t = 0: the command is fresh at the step's start.
    p2 = SteppingPolicy(CommandBuffer(1, WATCHDOG, T), T, WAIT)
    p2.commands.start(0)
    p2.commands.offer_latest(0, 0, cmd(2.0), 0)
    assert p2.realtime_tick(0, 3 * T).commands[0, 0] == 2.0


def test_a_realtime_step_while_a_robot_has_missed_a_period_is_a_missed_period():
    p = SteppingPolicy(CommandBuffer(2, WATCHDOG, T), T, WAIT)
    p.commands.start(0)
    p.commands.stepped(0)  # the plant's first samples
    for robot in (0, 1):
        p.commands.offer_latest(robot, T // 2, cmd(1.0), 0)
    p.realtime_tick(0, T)
    for robot in (0, 1):
        p.commands.offer_latest(robot, T + T // 2, cmd(1.0), T)
    p.realtime_tick(T, 2 * T)  # both answered the samples of the step before
    assert p.missed_periods == 0 and p.commands.late_commands == 0
    p.commands.offer_latest(0, 2 * T + 1, cmd(1.0), 2 * T)  # robot 1 stays silent
    p.realtime_tick(2 * T, 3 * T)
    assert p.missed_periods == 1 and p.lockstep_timeouts == 0
    p.commands.offer_latest(1, 3 * T + 1, cmd(1.0), 2 * T)  # its answer to the samples at 2 T, too late
    assert p.commands.late_commands == 1
