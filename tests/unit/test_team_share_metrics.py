"""The team's share of the work: follower_thrust_fraction, leader_force_sd, leader_saturated_fraction
and the span they cover, on synthetic wrenches and commands whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from roboat_bringup.metrics import (CONSENSUS_FROM_S, follower_thrust_fraction, leader_force_sd,
                                    leader_saturated_fraction, team_span_from, thrust_fraction_windows)
from roboat_follower.consensus import convergence_periods
from roboat_model.consensus_mode import share_gain

PERIOD = 0.1
T = np.round(np.arange(0.0, 60.0, PERIOD), 6)  # 600 periods: windows from 10 s at 10, 20, ..., 50 s


def team(robots: int, total, follower_part: float, leader_extra=None):
    """Wrenches where the structure's total force is ``total`` (T x 2) and each follower pushes
    ``follower_part`` of it; the leader the rest (+ ``leader_extra``, T x 2)."""
    total = np.broadcast_to(np.asarray(total, dtype=float), (T.size, 2))
    follower = np.column_stack([follower_part * total, np.zeros(T.size)])
    leader = np.column_stack([(1.0 - (robots - 1) * follower_part) * total, np.zeros(T.size)])
    if leader_extra is not None:
        leader[:, :2] += leader_extra
    wrench = {1: (T.copy(), leader)}
    for k in range(2, robots + 1):
        wrench[k] = (T.copy(), follower.copy())
    return wrench


@pytest.mark.parametrize("robots", [3, 65])
def test_followers_carrying_their_consensus_share_give_n_minus_one_over_n(robots):
    wrench = team(robots, [12.0, -5.0], 1.0 / robots)
    assert follower_thrust_fraction(wrench, 10.0) == pytest.approx((robots - 1) / robots)


def test_followers_carrying_half_their_share_give_half_of_it():
    wrench = team(3, [8.0, 3.0], 0.5 / 3)
    assert follower_thrust_fraction(wrench, 10.0) == pytest.approx(1.0 / 3)


def test_the_leader_chatter_averages_out_within_a_window_but_a_tug_of_war_does_not_count():
    # the leader alternates +-6 N laterally each period: the window mean removes it
    chatter = np.column_stack([np.zeros(T.size), 6.0 * (-1.0) ** np.arange(T.size)])
    wrench = team(3, [9.0, 0.0], 1.0 / 3, leader_extra=chatter)
    assert follower_thrust_fraction(wrench, 10.0) == pytest.approx(2.0 / 3)
    # followers pushing 5 N each across the total (the leader cancels it): no help along it
    across = team(3, [9.0, 0.0], 0.0)
    for k in (2, 3):
        across[k][1][:, 1] = 5.0
    across[1][1][:, 1] = -10.0
    assert follower_thrust_fraction(across, 10.0) == pytest.approx(0.0)


def test_a_window_whose_total_is_near_zero_is_skipped():
    total = np.zeros((T.size, 2))
    total[:, 0] = 10.0
    standing = (T >= 30.0) & (T < 40.0)
    total[standing] = [0.2, 0.0]  # below the floor of 3 x 0.1 N
    wrench = team(3, total, 1.0 / 3)
    # in the standing window the followers answer something else: it must not count
    for k in (2, 3):
        wrench[k][1][standing, 0] = 2.0
    wrench[1][1][standing, 0] = 0.2 - 4.0
    windows = thrust_fraction_windows(wrench, 10.0)
    assert [start for start, _f in windows] == pytest.approx([10.0, 20.0, 30.0, 40.0, 50.0])
    assert windows[2][1] is None
    assert all(f == pytest.approx(2.0 / 3) for _s, f in windows if _s != 30.0)
    assert follower_thrust_fraction(wrench, 10.0) == pytest.approx(2.0 / 3)
    # without the floor the window counts, and is absurd
    assert thrust_fraction_windows(wrench, 10.0, floor_n_per_module=0.0)[2][1] == pytest.approx(20.0)


def test_the_median_over_windows_and_only_full_windows_after_the_start():
    total = np.tile([6.0, 0.0], (T.size, 1))
    wrench = team(3, total, 1.0 / 3)
    # followers carry nothing before 20 s and from 50 s on (windows from 15 s leave a 5 s remnant)
    for k in (2, 3):
        wrench[k][1][(T < 20.0) | (T >= 50.0), 0] = 0.0
    wrench[1][1][(T < 20.0) | (T >= 50.0), 0] = 6.0
    windows = thrust_fraction_windows(wrench, 15.0)
    assert [s for s, _f in windows] == pytest.approx([15.0, 25.0, 35.0, 45.0])  # [55, 65) is not full
    assert [f for _s, f in windows] == pytest.approx([1.0 / 3, 2.0 / 3, 2.0 / 3, 1.0 / 3])
    assert follower_thrust_fraction(wrench, 15.0) == pytest.approx(0.5)
    assert follower_thrust_fraction(wrench, 20.0) == pytest.approx(2.0 / 3)


def test_no_followers_or_no_qualifying_window_gives_none():
    alone = {1: (T.copy(), np.tile([5.0, 0.0, 0.0], (T.size, 1)))}
    assert follower_thrust_fraction(alone, 10.0) is None
    assert follower_thrust_fraction({}, 10.0) is None
    still = team(3, [0.0, 0.0], 1.0 / 3)
    assert follower_thrust_fraction(still, 10.0) is None
    assert follower_thrust_fraction(team(3, [6.0, 0.0], 1.0 / 3), 55.0) is None  # no full window
    silent = team(3, [6.0, 0.0], 1.0 / 3)
    silent[3] = (T[T < 5.0], silent[3][1][T < 5.0])  # a follower that stopped publishing
    assert follower_thrust_fraction(silent, 10.0) is None


def test_leader_force_sd_of_a_known_signal():
    rng = np.random.default_rng(3)
    t = np.round(np.arange(0.0, 200.0, PERIOD), 6)
    # x: a square wave +-2 N (sd 2), y: 4 N sines (sd 4 / sqrt 2); before 10 s a 100 N transient
    x = 2.0 * np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)
    y = 4.0 * np.sin(2 * np.pi * t / 5.0)
    w = np.column_stack([x + 3.0, y - 1.0, rng.normal(0, 50, t.size)])
    w[t < 10.0, :2] = 100.0
    sd = leader_force_sd({1: (t, w)}, 10.0)
    assert sd == pytest.approx(np.sqrt((2.0**2 + 4.0**2 / 2) / 2), rel=2e-3)
    assert leader_force_sd({1: (t, w)}, 0.0) > 10.0  # the transient counts if the span includes it
    assert leader_force_sd({1: (t, w)}, 250.0) is None
    assert leader_force_sd({}, 10.0) is None


def test_saturated_fraction_of_a_known_command_series():
    t = np.round(np.arange(0.0, 30.0, PERIOD), 6)  # 200 periods from 10 s
    thrust = np.full((t.size, 4), 1.0)
    after = np.flatnonzero(t >= 10.0)
    thrust[after[:20], 0] = 6.0          # at the limit
    thrust[after[20:30], 3] = -5.9995    # within 1e-3 of it, astern
    thrust[after[30:40], 2] = 5.99       # close but not at it
    thrust[after[40:45], :] = 6.0        # several at once: still one period
    thrust[t < 10.0, 1] = 6.0            # before the span: not counted
    assert leader_saturated_fraction(t, thrust, 10.0, 6.0) == pytest.approx(35 / 200)
    assert leader_saturated_fraction(t, thrust, 0.0, 6.0) == pytest.approx((35 + 100) / 300)
    assert leader_saturated_fraction(np.zeros(0), np.zeros((0, 4)), 10.0, 6.0) is None


def test_the_span_starts_when_the_law_has_converged_and_not_before_ten_seconds():
    g = share_gain("paper", 65, PERIOD, PERIOD, 1.0)
    expected = convergence_periods(g, 65) * PERIOD
    assert expected > CONSENSUS_FROM_S  # 65 robots: the law is slow (pole 1 - g / 65)
    assert team_span_from("paper", 65, PERIOD, 1.0) == pytest.approx(expected)
    assert team_span_from("paper", 65, PERIOD, 1.0, t_first_s=2.0) == pytest.approx(expected + 2.0)
    assert team_span_from("paper", 3, PERIOD, 1.0) == CONSENSUS_FROM_S  # converged in a few seconds
    # a small fixed gain converges slowly even at N = 3
    slow = team_span_from("fixed_gain", 3, PERIOD, 0.05)
    assert slow == pytest.approx(convergence_periods(0.05, 3) * PERIOD) and slow > 15.0
