"""The followers on the structure (roboat_testbed.follower_loop): consensus with the leader, the
model-error sensitivity, and the yaw feedback that local measurements add (roboat_follower.stability)."""

import numpy as np
import pytest

from roboat_model.layout import parse_layout
from roboat_testbed.follower_loop import LoopSetup, constant, simulate
from roboat_follower.consensus import convergence_periods
from roboat_model.consensus_mode import common_pole, effective_alpha, followers_loop_gain, share_gain, steady_fraction
from roboat_follower.stability import closed_loop_map, spectral_radius

T = 0.1
DOCUMENTED_S = {("paper", 3): 3.4, ("fixed_gain", 3): 0.8, ("paper", 65): 19.4, ("fixed_gain", 65): 19.4}


def _documented(law, n):
    t = convergence_periods(share_gain(law, n, T, T, 1.0), n) * T
    assert t == pytest.approx(DOCUMENTED_S[(law, n)])
    return t


@pytest.mark.parametrize("law", ["paper", "fixed_gain"])
@pytest.mark.parametrize("layout_name", ["series3", "canal65"])
def test_translation_consensus_within_5_percent_from_the_documented_time(module, law, layout_name):
    """Acceptance: followers' model = plant's (the paper's); heading held, as in the paper's
    translation analysis; the paper's canal65 layout with its leader 4 m ahead of the centre."""
    layout = parse_layout(layout_name)
    t_doc = _documented(law, layout.robots)
    res = simulate(LoopSetup(layout, duration_s=t_doc + 2.0, leader_wrench=constant((4.0, 1.5, 0.0)), law=law,
                            yaw_locked=True), module)
    force, _ = res.relative_errors()
    assert np.all(force[res.t_s >= t_doc - 1e-9] <= 0.05)
    assert force[res.t_s < t_doc - 1e-9][-1] > 0.05  # and not earlier: the documented time is tight
    assert np.all(np.abs(res.followers) <= 12.0 + 1e-9)


@pytest.mark.parametrize("law", ["paper", "fixed_gain"])
@pytest.mark.parametrize("layout_name", ["series3", "13x5"])
def test_rigid_body_consensus_with_the_modules_model(module, law, layout_name):
    """Acceptance on the full 3-DOF structure: 'modules' followers on a composite plant (the pair
    whose local measurements sum exactly), leader at the centre pushing straight ahead."""
    layout = parse_layout(layout_name)
    t_doc = _documented(law, layout.robots)
    res = simulate(LoopSetup(layout, duration_s=t_doc + 2.0, leader_wrench=constant((4.0, 0.0, 0.0)), law=law,
                            model="modules", plant_model="composite"), module)
    assert res.convergence_time_s(0.05) == pytest.approx(t_doc)
    assert np.max(np.abs(res.nu[:, 2])) < 1e-9  # no rotation builds up from round-off: stable


@pytest.mark.parametrize("law", ["paper", "fixed_gain"])
@pytest.mark.parametrize("layout_name,alpha", [("series3", 0.9), ("series3", 1.3), ("3x3", 0.95), ("3x3", 1.1),
                                               ("canal65", 0.99), ("canal65", 1.01)])
def test_model_error_gives_the_analysed_steady_wrench(module, law, layout_name, alpha):
    """Followers' model alpha x the plant's: d_f -> alpha / (N - alpha (N - 1)) d_L, approached as
    1 - lambda^k (lambda = 1 - g beta / N): the whole trajectory is the analysis' to 1e-6."""
    layout = parse_layout(layout_name)
    n = layout.robots
    frac, lam = steady_fraction(n, alpha), common_pole(share_gain(law, n, T, T, 1.0), n, alpha)
    res = simulate(LoopSetup(layout, duration_s=8.0, leader_wrench=constant((1.0, 0.0, 0.0)), law=law,
                            model_scale=alpha, yaw_locked=True), module)  # 1 N: up to 5.5 N, within limits
    k = np.arange(len(res.t_s))
    predicted = frac * 1.0 * (1.0 - lam**k)
    np.testing.assert_allclose(res.followers[:, :, 0], np.repeat(predicted[:, None], n - 1, axis=1), atol=1e-6)


@pytest.mark.parametrize("layout_name", ["series3", "canal65"])
@pytest.mark.parametrize("alpha", [0.8, 0.9, 1.0, 1.1, 1.2])
def test_margin_law_share_against_its_analysis(module, layout_name, alpha):
    """Law margin: the paper's recursion with alpha -> c alpha, c = min(1, L* N / (N - 1)); its
    loop gain c alpha (N - 1) / N stays <= L* alpha, so at N = 65 the share stays finite for every
    alpha here (the paper's law diverges from alpha = 65 / 64 on)."""
    layout = parse_layout(layout_name)
    n = layout.robots
    c_alpha = effective_alpha("margin", n, 0.8, alpha)
    assert followers_loop_gain(n, c_alpha) <= 0.8 * alpha + 1e-12
    if n == 3:
        assert c_alpha == alpha  # (N - 1) / N = 2/3 < L*: the paper's law itself
    frac, lam = steady_fraction(n, c_alpha), common_pole(share_gain("margin", n, T, T, 1.0), n, c_alpha)
    assert 0.0 < lam < 1.0 and frac > 0.0
    res = simulate(LoopSetup(layout, duration_s=8.0, leader_wrench=constant((0.2, 0.0, 0.0)), law="margin",
                            loop_gain=0.8, model_scale=alpha, yaw_locked=True), module)
    k = np.arange(len(res.t_s))
    predicted = frac * 0.2 * (1.0 - lam**k)
    np.testing.assert_allclose(res.followers[:, :, 0], np.repeat(predicted[:, None], n - 1, axis=1), atol=1e-6)
    # the followers' steady thrust fraction is the loop gain: (N - 1) d_f / (d_L + (N - 1) d_f)
    steady = (n - 1) * frac / (1.0 + (n - 1) * frac)
    assert steady == pytest.approx(followers_loop_gain(n, c_alpha))


def test_at_n65_the_paper_law_runs_away_where_the_margin_law_settles(module):
    """alpha = 1.2 (a plant 1/1.2 of the followers' model): the paper's loop gain 1.18 > 1."""
    layout = parse_layout("canal65")
    runs = {law: simulate(LoopSetup(layout, duration_s=30.0, leader_wrench=constant((0.2, 0.0, 0.0)), law=law,
                                    model_scale=1.2, yaw_locked=True), module) for law in ("paper", "margin")}
    assert np.max(np.abs(runs["paper"].followers[-1, :, 0])) == pytest.approx(12.0)  # pinned at the limit
    c_alpha = effective_alpha("margin", 65, 0.8, 1.2)
    np.testing.assert_allclose(runs["margin"].followers[-1, :, 0], steady_fraction(65, c_alpha) * 0.2, rtol=1e-3)


def test_model_error_steady_state_is_reached(module):
    layout = parse_layout("series3")
    res = simulate(LoopSetup(layout, duration_s=15.0, leader_wrench=constant((2.0, 0.0, 0.0)), law="fixed_gain",
                            model_scale=1.3, yaw_locked=True), module)
    np.testing.assert_allclose(res.followers[-1, :, 0] / 2.0, steady_fraction(3, 1.3), rtol=1e-4)  # 3.25 x


def test_beyond_the_stable_range_the_followers_saturate(module):
    res = simulate(LoopSetup(parse_layout("series3"), duration_s=20.0, leader_wrench=constant((1.0, 0.0, 0.0)),
                            model_scale=1.6, yaw_locked=True), module)  # alpha >= N/(N-1) = 1.5
    np.testing.assert_allclose(res.followers[-1, :, 0], 12.0)  # pinned at the surge limit, not beyond


@pytest.mark.parametrize("layout_name", ["series3", "3x3", "canal65"])
def test_paper_pairing_is_yaw_unstable_and_modules_pairing_is_stable(module, layout_name):
    """A follower's force rows answer omega x r_i; the moment of those forces is a second yaw
    feedback. Documented finding: with the paper's model the team's linear map has a radius > 1."""
    layout = parse_layout(layout_name)
    for law in ("paper", "fixed_gain"):
        assert spectral_radius(closed_loop_map(module, layout, "paper", "paper_verbatim", law)) > 1.01
        assert spectral_radius(closed_loop_map(module, layout, "composite", "paper_verbatim", law)) > 1.0
        assert spectral_radius(closed_loop_map(module, layout, "composite", "modules", law)) < 1.0


def test_linear_analysis_predicts_the_nonlinear_yaw_growth(module):
    layout = parse_layout("3x3")
    radius = spectral_radius(closed_loop_map(module, layout, "paper", "paper_verbatim", "paper"))
    res = simulate(LoopSetup(layout, duration_s=4.0, leader_wrench=constant((0.0, 0.0, 1e-6))), module)
    yaw_rate = np.abs(res.nu[:, 2])
    assert yaw_rate[-1] / yaw_rate[-11] == pytest.approx(radius**10, rel=0.02)
