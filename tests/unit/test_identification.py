"""The team's identification manoeuvre (roboat_model.identification) and the followers that run it
(roboat_follower.controller, on the closed loop of roboat_testbed.follower_loop)."""

import numpy as np
import pytest

from roboat_follower import controller as controller_module
from roboat_model.consensus_mode import effective_alpha, steady_fraction
from roboat_model.identification import DOUBLET, EXCITED, PRIOR_SD, Manoeuvre, ScaleEstimator, combine
from roboat_model.layout import parse_layout
from roboat_testbed import follower_loop
from roboat_testbed.follower_loop import LoopSetup, constant, simulate

T = 0.1


def test_the_schedule_is_a_doublet_per_translation_after_the_settling():
    m = Manoeuvre()
    assert EXCITED == (0, 1)  # surge and sway; yaw takes their scale
    assert m.end_s == pytest.approx(m.settle_s + len(EXCITED) * len(DOUBLET) * m.segment_s)
    assert np.all(m.wrench_at(0.5 * m.settle_s) == 0.0)
    for k, axis in enumerate(EXCITED):
        t0 = m.settle_s + k * m.axis_s
        for seg, sign in enumerate(DOUBLET):
            w = m.wrench_at(t0 + (seg + 0.5) * m.segment_s)
            expected = np.zeros(3)
            expected[axis] = sign * m.amplitude[k]
            np.testing.assert_array_equal(w, expected)
    assert np.all(m.wrench_at(m.end_s) == 0.0) and not m.active(m.end_s) and m.active(m.end_s - T)
    # the doublet's net impulse is zero: the structure ends near where it started
    assert sum(DOUBLET) == 0


def test_samples_right_after_a_switch_are_left_out():
    m = Manoeuvre()
    t_switch = m.settle_s + m.segment_s  # surge: + -> -
    assert m.sample_axis(t_switch + T, T) is None  # describes [switch, switch + T): 0 s after it
    assert m.sample_axis(t_switch + T + m.skip_s, T) == 0
    assert m.sample_axis(t_switch + 2 * m.segment_s - 1e-3, T) == 0  # the middle segments share a sign
    assert m.sample_axis(0.5, T) is None  # settling: nothing pushed


def _estimate(m, robots, alpha, b, noise, rng):
    """The estimate of a structure whose truth is the model / alpha (S = alpha (N w + b)), with a
    constant unmodelled wrench b and white noise on S."""
    est = ScaleEstimator(m, robots, T)
    for k in range(int(m.end_s / T) + 1):
        t = k * T
        est.add(t, alpha * (robots * m.wrench_at(t - T) + b) + noise * rng.normal(size=3))
    return est.result()


@pytest.mark.parametrize("alpha", [0.8, 1.0, 1.25])
def test_the_slope_is_the_scale_and_a_constant_wrench_does_not_bias_it(alpha, rng):
    res = _estimate(Manoeuvre(), 3, alpha, np.array([5.0, -3.0, 1.0]), 0.0, rng)
    np.testing.assert_allclose(res.alpha, alpha, rtol=1e-9)  # yaw: the translations' scale
    np.testing.assert_allclose(res.offset[:2], alpha * np.array([5.0, -3.0]), rtol=1e-9)
    assert res.complete and np.isnan(res.fit[2])


def test_a_noisy_fit_moves_the_model_only_part_of_the_way(rng):
    """65 robots: 2 N per robot is 130 N in total; 40 N of noise per sample leaves the surge
    slope's standard error near the prior's, so the estimate lands between the two."""
    res = _estimate(Manoeuvre(), 65, 0.8, np.zeros(3), np.array([0.5, 600.0, 0.0]), rng)
    assert res.alpha[0] == pytest.approx(0.8, rel=0.01)  # a clean fit: taken as it is
    sway_fit, sway_se = res.fit[1], res.relative_se[1] * res.fit[1]
    assert sway_se > 0.5 * PRIOR_SD
    assert res.alpha[1] == pytest.approx(combine(1.0, PRIOR_SD, sway_fit, sway_se)[0])
    assert min(1.0, sway_fit) < res.alpha[1] < max(1.0, sway_fit)
    assert res.alpha[2] == pytest.approx(0.5 * (res.alpha[0] + res.alpha[1]))
    # the weights are the inverse variances
    assert combine(1.0, PRIOR_SD, 0.8, PRIOR_SD) == pytest.approx((0.9, PRIOR_SD / np.sqrt(2.0)))
    assert combine(1.0, PRIOR_SD, 0.8, 1e-9)[0] == pytest.approx(0.8)


def test_without_samples_the_model_is_kept():
    res = ScaleEstimator(Manoeuvre(), 3, T).result()
    assert res.ok == (False, False, False) and np.isnan(res.fit).all()
    np.testing.assert_array_equal(res.alpha, np.ones(3))


def _followers_of(setup, module, monkeypatch):
    made = []

    class Recording(controller_module.FollowerController):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(follower_loop, "FollowerController", Recording)
    return simulate(setup, module), made


@pytest.mark.parametrize("layout_name", ["series3", "canal65"])
@pytest.mark.parametrize("alpha", [0.8, 1.25])
def test_followers_identify_their_model_error_and_then_share_as_with_the_true_model(module, monkeypatch,
                                                                                    layout_name, alpha):
    """The whole closed loop (the leader applies the manoeuvre too, then a constant wrench): every
    follower finds alpha on every axis, and the team then shares the push as the same team with the
    exact model and no manoeuvre does (law margin, L* = 0.95)."""
    layout = parse_layout(layout_name)
    # straight ahead: no moment from canal65's leader 4 m ahead of the centre, so both runs settle
    common = dict(leader_wrench=constant((1.0, 0.0, 0.0)), law="margin", loop_gain=0.95, model="paper_corrected",
                  layout_moments=True)
    end_s = Manoeuvre().end_s
    res, followers = _followers_of(LoopSetup(layout, duration_s=end_s + 25.0, model_scale=alpha,
                                             identification="manoeuvre", **common), module, monkeypatch)
    for f in followers:
        np.testing.assert_allclose(f.identified.alpha, alpha, rtol=2e-3)
        assert f.counts["identify"] == round(end_s / T)
    exact, _ = _followers_of(LoopSetup(layout, duration_s=25.0, **common), module, monkeypatch)
    # their share of the push (the manoeuvre's last sway and yaw still die out slowly on canal65)
    np.testing.assert_allclose(res.followers[-1, :, 0], exact.followers[-1, :, 0], rtol=0.02)


def test_without_the_manoeuvre_the_same_model_error_moves_the_share(module, monkeypatch):
    """The counter-check of the test above: alpha = 0.8 unidentified leaves the followers at
    alpha's share, far from the exact model's."""
    layout = parse_layout("canal65")
    setup = LoopSetup(layout, duration_s=40.0, leader_wrench=constant((1.0, 0.3, 0.2)), law="margin",
                      loop_gain=0.95, model="paper_corrected", layout_moments=True, model_scale=0.8)
    res, _ = _followers_of(setup, module, monkeypatch)
    exact = steady_fraction(65, effective_alpha("margin", 65, 0.95, 1.0))
    assert res.followers[-1, :, 0].mean() < 0.5 * exact
