import math

import numpy as np
import pytest

from roboat_model.integrators import gauss_legendre2_step, linear_decay_step, rk4_step
from roboat_model.vessel import module_model, state_derivative


def _integrate(step, f, y0, t_end, h):
    y = np.array(y0, dtype=float)
    for k in range(int(round(t_end / h))):
        y = step(f, k * h, y, h)
    return y


def _vessel_rhs(module):
    model = module_model(module)
    tau = np.array([6.0, 2.0, 1.5])
    return lambda _t, q: state_derivative(model, q, tau)


def test_gauss_legendre_converges_with_order_four(module):
    f = _vessel_rhs(module)
    y0 = [0.0, 0.0, 0.2, 0.5, -0.2, 0.8]
    ref = _integrate(rk4_step, f, y0, 4.0, 1e-3)
    errors = [np.max(np.abs(_integrate(gauss_legendre2_step, f, y0, 4.0, h) - ref)) for h in (0.4, 0.2, 0.1)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(3.6 < p < 4.4 for p in orders), orders


def test_gauss_legendre_preserves_the_energy_of_an_oscillator():
    """GL2 is symplectic: on x'' = -x the quadratic invariant stays to round-off."""
    f = lambda _t, y: np.array([y[1], -y[0]])  # noqa: E731
    y = np.array([1.0, 0.0])
    for k in range(1000):
        y = gauss_legendre2_step(f, k * 0.3, y, 0.3)
    assert y @ y == pytest.approx(1.0, abs=1e-10)


def test_rk4_converges_with_order_four():
    f = lambda _t, y: np.array([y[1], -y[0]])  # noqa: E731
    errs = [abs(_integrate(rk4_step, f, [1.0, 0.0], 4.0, h)[0] - math.cos(4.0)) for h in (0.1, 0.05)]
    assert 14 < errs[0] / errs[1] < 18


def test_linear_decay_step_is_exact_and_stable_when_stiff():
    x0, g, k = np.array([2.0, -1.0]), np.array([3.0, 0.5]), 65.0
    x = x0
    for _ in range(10):
        x = linear_decay_step(x, g, k, 0.1)  # k dt = 6.5: explicit Euler would blow up
    np.testing.assert_allclose(x, g / k + (x0 - g / k) * math.exp(-k * 1.0), rtol=1e-12)
    np.testing.assert_allclose(linear_decay_step(x0, g, 0.0, 0.5), x0 + 0.5 * g)
