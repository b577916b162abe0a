"""One follower's controller (roboat_follower.controller): law -> allocation -> achieved wrench,
decay on bad or stale estimates, anti-windup, baselines; and stamp pairing (stamp_sync)."""

import math

import numpy as np
import pytest

from roboat_model.allocation import ThrustAllocator
from roboat_follower.controller import FollowerController
from roboat_follower.follower_config import follower_config
from roboat_follower.stamp_sync import StampMatcher

T_NS = 100_000_000


def _controller(module, **values):
    return FollowerController(follower_config({"robots": 3, **values}), module)


def _push(ctrl, k, share):
    """An estimate whose sum S equals N * share (at rest: S = M nu_dot, so nu_dot = N share / M)."""
    model = ctrl.law.model
    m = np.array([model.m11, model.m22, model.m33])
    return ctrl.command(k * T_NS, np.zeros(3), ctrl.config.robots * np.asarray(share, dtype=float) / m)


def _within_limits(cmd, module):
    alloc = ThrustAllocator(module)
    assert np.all(np.isfinite(cmd.thrusts_n)) and np.all(np.abs(cmd.thrusts_n) <= module.thrust_max_n + 1e-12)
    np.testing.assert_allclose(alloc.B @ cmd.thrusts_n, cmd.wrench, atol=1e-9)


def test_law_command_is_the_allocated_law_step(module):
    ctrl = _controller(module)
    cmd = _push(ctrl, 0, [3.0, -1.0, 0.5])
    g = 1.0 - math.exp(-3 * 0.1)
    np.testing.assert_allclose(cmd.wrench, g * np.array([3.0, -1.0, 0.5]), atol=1e-9)
    assert cmd.mode == "law" and not cmd.saturated and cmd.stamp_ns == 0
    np.testing.assert_allclose(ctrl.state, cmd.wrench)
    _within_limits(cmd, module)


@pytest.mark.parametrize("bad", [
    (np.array([np.nan, 0, 0]), np.zeros(3)),
    (np.zeros(3), np.array([0, np.inf, 0])),
    (None, np.zeros(3)),
])
def test_bad_estimate_decays_the_wrench_and_the_law_resumes(module, bad):
    ctrl = _controller(module, decay_time_s=0.5)
    for k in range(40):
        held = _push(ctrl, k, [4.0, 0.0, 0.0]).wrench
    cmd = ctrl.command(40 * T_NS, *bad)
    assert cmd.mode == "decay" and cmd.reason
    np.testing.assert_allclose(cmd.wrench, held * math.exp(-0.1 / 0.5), atol=1e-9)
    _within_limits(cmd, module)
    for k in range(41, 71):  # still bad: on towards zero
        cmd = ctrl.command(k * T_NS, *bad)
    assert np.linalg.norm(cmd.wrench) < 1e-2 * np.linalg.norm(held)
    back = _push(ctrl, 71, [4.0, 0.0, 0.0])  # good again: the law resumes from the decayed state
    g = 1.0 - math.exp(-0.3)
    np.testing.assert_allclose(back.wrench, cmd.wrench + g * (np.array([4.0, 0, 0]) - cmd.wrench), atol=1e-9)
    assert back.mode == "law"


def test_stale_estimate_decays_and_a_gap_is_not_integrated_blindly(module):
    ctrl = _controller(module, estimate_timeout_s=0.5, decay_time_s=1.0)
    held = _push(ctrl, 0, [4.0, 0.0, 0.0]).wrench
    stale = ctrl.command(T_NS, np.zeros(3), np.zeros(3), stale=True)
    assert stale.mode == "decay" and stale.reason == "stale estimate"
    np.testing.assert_allclose(stale.wrench, held * math.exp(-0.1), atol=1e-12)
    gap = ctrl.decay(T_NS + 60 * 1_000_000_000, "no estimate")  # a minute later: dt capped at 0.5 s
    np.testing.assert_allclose(gap.wrench, stale.wrench * math.exp(-0.5), atol=1e-12)


def test_outputs_are_finite_and_within_limits_for_any_input(module, rng):
    ctrl = _controller(module, robots=65, structure_length_m=8.1, structure_width_m=3.6)
    junk = [np.nan, np.inf, -np.inf, 1e300, -1e300, 1e6, 0.0]
    for k in range(300):
        nu = rng.choice(junk, 3) if k % 3 == 0 else rng.normal(0, 10, 3)
        rate = rng.choice(junk, 3) if k % 5 == 0 else rng.normal(0, 10, 3)
        cmd = ctrl.command(k * T_NS, nu, rate, stale=bool(k % 7 == 0))
        _within_limits(cmd, module)
        assert np.all(np.isfinite(ctrl.state))


def test_saturated_law_holds_the_achieved_wrench_and_leaves_the_limit_at_once(module):
    """Anti-windup: the state is B f, never the unreachable request."""
    ctrl = _controller(module)
    for k in range(50):
        cmd = _push(ctrl, k, [100.0, 0.0, 0.0])
    assert cmd.saturated and cmd.wrench[0] == pytest.approx(12.0)  # two surge thrusters at 6 N
    np.testing.assert_allclose(ctrl.state, cmd.wrench)
    after = _push(ctrl, 50, [5.0, 0.0, 0.0])
    g = 1.0 - math.exp(-0.3)
    assert after.wrench[0] == pytest.approx(12.0 + g * (5.0 - 12.0))  # an integrator wound up to ~100 N
    assert not after.saturated  # would have stayed pinned at 12 N for ~8 periods


def test_baselines_passive_and_oracle(module):
    passive = _controller(module, baseline="passive")
    _push(passive, 0, [4.0, 0.0, 0.0])
    assert np.all(passive.command(T_NS, np.zeros(3), np.zeros(3)).thrusts_n == 0.0)
    oracle = _controller(module, baseline="oracle")
    cmd = oracle.command(0, np.zeros(3), np.zeros(3), oracle_wrench=np.array([3.0, 1.0, -0.5]))
    assert cmd.mode == "oracle"
    np.testing.assert_allclose(cmd.wrench, [3.0, 1.0, -0.5], atol=1e-9)
    far = oracle.command(T_NS, np.zeros(3), np.zeros(3), oracle_wrench=np.array([300.0, 0.0, 0.0]))
    assert far.saturated and far.wrench[0] == pytest.approx(12.0)
    lost = oracle.command(2 * T_NS, np.zeros(3), np.zeros(3), oracle_wrench=None)
    assert lost.mode == "decay" and lost.reason == "no leader wrench"


def test_stamps_must_increase(module):
    ctrl = _controller(module)
    _push(ctrl, 3, [1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not after"):
        _push(ctrl, 3, [1.0, 0.0, 0.0])


# -- stamp pairing ----------------------------------------------------------------------------------

def test_pairs_by_exact_stamp_in_any_order_once():
    m = StampMatcher(("odom", "accel"))
    assert m.offer("odom", 100, "o1") == []
    assert m.offer("accel", 200, "a2") == []
    (first,) = m.offer("accel", 100, "a1")
    assert (first.stamp_ns, first.values, first.complete) == (100, {"odom": "o1", "accel": "a1"}, True)
    assert m.offer("odom", 100, "again") == [] and m.counts["old"] == 1  # a stamp is handed out once
    (second,) = m.offer("odom", 200, "o2")
    assert second.stamp_ns == 200 and second.values == {"odom": "o2", "accel": "a2"}


def test_an_incomplete_stamp_is_dropped_when_a_newer_one_completes():
    m = StampMatcher(("odom", "accel"))
    m.offer("odom", 100, "o1")  # its accel is lost
    m.offer("odom", 200, "o2")
    out = m.offer("accel", 200, "a2")
    assert [x.stamp_ns for x in out] == [200] and m.counts["dropped"] == 1
    assert m.offer("accel", 100, "late") == [] and m.counts["old"] == 1


def test_optional_key_waits_for_the_grace_then_lets_go():
    m = StampMatcher(("odom", "accel", "oracle"), required=("odom", "accel"), grace_s=0.5)
    m.offer("odom", 100, "o", wall_s=10.0)
    m.offer("accel", 100, "a", wall_s=10.1)
    assert m.expire(10.5) == []  # 0.4 s since both estimates were in
    (late,) = m.expire(10.7)
    assert late.stamp_ns == 100 and not late.complete and "oracle" not in late.values
    assert m.counts["late"] == 1
    # a stamp with its estimates but no oracle goes out first when a newer complete one arrives
    m.offer("odom", 200, "o", 11.0)
    m.offer("accel", 200, "a", 11.0)
    for key in ("odom", "accel", "oracle"):
        out = m.offer(key, 300, key, 11.05)
    assert [(x.stamp_ns, x.complete) for x in out] == [(200, False), (300, True)]
