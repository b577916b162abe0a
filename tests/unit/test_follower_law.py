"""The consensus law's core (roboat_follower.consensus): the estimate of the structure's total
wrench, the fixed-gain law, and the analysis the documented figures come from."""

import math

import numpy as np
import pytest

from roboat_model.integrators import linear_decay_step
from roboat_model.layout import StructureDims, parse_layout
from roboat_model.structure import composite_structure_model, paper_structure_model
from roboat_model.vessel import nu_dot
from roboat_follower.consensus import (
    ConsensusLaw, disagreement_pole, euler_gain, follower_structure_model, law_rate, structure_wrench_estimate,
)
from roboat_model.consensus_mode import alpha_limit, common_pole, share_gain, steady_fraction
from roboat_follower.stability import offset_map

T = 0.1


def _law(module, n, law="paper", gain=1.0, kind="paper_verbatim", alpha=1.0):
    dims = StructureDims(n, n * module.length_a_m, module.width_b_m)
    return ConsensusLaw(follower_structure_model(module, dims, kind, alpha), n, law, T, gain)


def test_sum_estimate_inverts_the_structure_dynamics(module, rng):
    """At the centre of mass S = M nu_dot + C nu + D nu is exactly the wrench that produced nu_dot."""
    model = paper_structure_model(module, StructureDims(9, 2.7, 1.35))
    for _ in range(20):
        nu, tau = rng.normal(0, 0.5, 3), rng.normal(0, 20, 3)
        np.testing.assert_allclose(structure_wrench_estimate(model, nu, nu_dot(model, nu, tau)), tau, atol=1e-9)


def test_modules_model_sums_local_measurements_to_the_rigid_body(module, rng):
    """(1/N) sum_i H_i^T S_i = M nu_dot + D nu of the composite body (linear part), with no offsets
    known to any robot: why the 'modules' model is consistent with a composite plant."""
    layout = parse_layout("canal65")
    n, offsets = layout.robots, layout.offsets(module)
    law = ConsensusLaw(follower_structure_model(module, layout.dims(module), "modules"), n, "paper", T, 1.0)
    comp = composite_structure_model(module, layout)
    nu, rate = rng.normal(0, 1e-4, 3), rng.normal(0, 0.3, 3)  # tiny nu: Coriolis is second order
    total = sum(offset_map(r).T @ law.sum_estimate(offset_map(r) @ nu, offset_map(r) @ rate) for r in offsets) / n
    expected = np.diag([comp.m11, comp.m22, comp.m33]) @ rate + np.diag([comp.d11, comp.d22, comp.d33]) @ nu
    np.testing.assert_allclose(total, expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("n", [3, 65])
def test_paper_law_is_the_exact_solution_over_the_period(module, rng, n):
    law = _law(module, n)
    d, s = rng.normal(0, 3, 3), rng.normal(0, 50, 3)
    np.testing.assert_allclose(law.step(d, s, T), linear_decay_step(d, s, float(n), T))
    # ... which is the share update with g = 1 - exp(-N T)
    g = 1.0 - math.exp(-n * T)
    np.testing.assert_allclose(law.step(d, s, T), d + g * (s / n - d))
    # and the fine-step limit of the continuous law d' = S - N d
    x = d.copy()
    for _ in range(20000):
        x = x + (T / 20000) * law_rate(x, s, n)
    np.testing.assert_allclose(law.step(d, s, T), x, rtol=1e-3)


def test_fixed_gain_law_gain_and_its_deadbeat_case(module, rng):
    d, s = rng.normal(0, 3, 3), rng.normal(0, 50, 3)
    np.testing.assert_allclose(_law(module, 9, "fixed_gain", 1.0).step(d, s, T), s / 9)
    law = _law(module, 9, "fixed_gain", 0.3)
    np.testing.assert_allclose(law.step(d, s, T), d + 0.3 * (s / 9 - d))
    # two half steps are one full step: the gain is defined per period, whatever dt is
    np.testing.assert_allclose(law.step(law.step(d, s, T / 2), s, T / 2), law.step(d, s, T))


def test_exact_integration_is_stable_at_n65_where_explicit_euler_is_not(module, rng):
    """64 followers with an ideal measurement of the sum (alpha = 1), started apart."""
    n, lead = 65, np.array([4.0, 1.5, 0.8])
    law = _law(module, n)
    exact = rng.normal(0, 2, (n - 1, 3))
    euler = exact.copy()
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(300):
            exact = law.step(exact, lead + exact.sum(axis=0), T)
            euler = euler + T * law_rate(euler, lead + euler.sum(axis=0), n)
    np.testing.assert_allclose(exact, np.broadcast_to(lead, exact.shape), rtol=0.02)
    assert not np.all(np.abs(euler) < 1e6)  # Euler's disagreement pole 1 - N T = -5.5
    assert disagreement_pole(euler_gain(n, T)) < -1.0 < disagreement_pole(share_gain("paper", n, T, T, 1.0))


def test_documented_convergence_times(module):
    """5 % after k periods: lambda^k <= 0.05 with lambda = 1 - g / N."""
    expected = {("paper", 3): 3.4, ("fixed_gain", 3): 0.8, ("paper", 65): 19.4, ("fixed_gain", 65): 19.4}
    for (law, n), t in expected.items():
        assert _law(module, n, law).convergence_time_s() == pytest.approx(t)
    # at N = 65 the paper's law reaches 0.79 of the leader's force after 10 s (measured-facts.md)
    lam = common_pole(share_gain("paper", 65, T, T, 1.0), 65)
    assert 1.0 - lam**100 == pytest.approx(0.79, abs=0.005)


@pytest.mark.parametrize("law,gain", [("paper", 1.0), ("fixed_gain", 1.0), ("fixed_gain", 0.4)])
@pytest.mark.parametrize("n,alpha", [(3, 0.9), (3, 1.4), (9, 1.1), (65, 0.99), (65, 1.01)])
def test_analysis_matches_the_recursion_it_describes(module, law, gain, n, alpha):
    """N - 1 followers, follower model alpha x truth, ideal measurement S[k] = alpha sum_j d_j[k-1]:
    the common mode is frac (1 - lambda^k) d_L with frac = alpha / (N - alpha (N - 1))."""
    rule = _law(module, n, law, gain)
    lead, d = 4.0, np.zeros(n - 1)
    g = share_gain(law, n, T, T, gain)
    lam, frac = common_pole(g, n, alpha), steady_fraction(n, alpha)
    for k in range(1, 301):
        d = rule.step(d, alpha * (lead + d.sum()) * np.ones(n - 1), T)
        assert d[0] == pytest.approx(frac * lead * (1.0 - lam**k), rel=1e-9)
    assert alpha < alpha_limit(n) and abs(lam) < 1.0


def test_beyond_the_limit_the_followers_run_away(module):
    n = 3
    alpha = 1.05 * alpha_limit(n)
    assert common_pole(share_gain("paper", n, T, T, 1.0), n, alpha) > 1.0
    rule, d = _law(module, n), np.zeros(n - 1)
    for _ in range(300):
        d = rule.step(d, alpha * (4.0 + d.sum()) * np.ones(n - 1), T)
    assert d[0] > 100.0  # unbounded without thrust limits (the controller saturates it)


def test_unknown_choices_are_rejected(module):
    with pytest.raises(ValueError, match="unknown law"):
        _law(module, 3, "euler")
    with pytest.raises(ValueError, match="unknown follower model"):
        follower_structure_model(module, StructureDims(3, 2.7, 0.45), "composite")
