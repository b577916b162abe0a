import numpy as np
import pytest

from roboat_model.integrators import rk4_step
from roboat_model.vessel import (
    coriolis_matrix, eta_dot, kinetic_energy, module_model, nu_dot, rotation, state_derivative, wrap_angle,
)


def _simulate(model, q0, tau, duration, dt=0.01):
    q = np.asarray(q0, dtype=float)
    for _ in range(int(round(duration / dt))):
        q = rk4_step(lambda _t, y: state_derivative(model, y, tau), 0.0, q, dt)
    return q


def test_steady_surge_speed_is_force_over_drag(module):
    model = module_model(module)
    q = _simulate(model, np.zeros(6), np.array([4.0, 0.0, 0.0]), 40.0)
    assert q[3] == pytest.approx(4.0 / module.x_u_ns_per_m, rel=1e-6)
    assert abs(q[4]) < 1e-9 and abs(q[5]) < 1e-9


def test_steady_sway_and_yaw_rates_are_input_over_drag(module):
    model = module_model(module)
    assert _simulate(model, np.zeros(6), np.array([0.0, 3.0, 0.0]), 40.0)[4] == pytest.approx(3.0 / 14.0, rel=1e-6)
    assert _simulate(model, np.zeros(6), np.array([0.0, 0.0, 0.6]), 40.0)[5] == pytest.approx(0.6 / 1.2, rel=1e-6)


def test_kinetic_energy_decays_without_input(module):
    model = module_model(module)
    q = np.array([0.0, 0.0, 0.0, 0.8, -0.3, 0.5])
    energies = [kinetic_energy(model, q[3:])]
    for _ in range(200):
        q = rk4_step(lambda _t, y: state_derivative(model, y, np.zeros(3)), 0.0, q, 0.05)
        energies.append(kinetic_energy(model, q[3:]))
    assert np.all(np.diff(energies) < 0)
    assert energies[-1] < 1e-3 * energies[0]


def test_energy_rate_is_minus_drag_power(module, rng):
    """dE/dt = nu' tau - nu' D nu: only drag and input change the energy (C does no work)."""
    model = module_model(module)
    for _ in range(20):
        nu, tau = rng.normal(size=3), rng.normal(size=3)
        e_dot = nu @ np.diag([model.m11, model.m22, model.m33]) @ nu_dot(model, nu, tau)
        assert e_dot == pytest.approx(nu @ tau - nu @ np.diag([model.d11, model.d22, model.d33]) @ nu, abs=1e-12)


def test_coriolis_matrix_is_skew_symmetric_and_does_no_work(module, rng):
    model = module_model(module)
    for _ in range(20):
        nu = rng.normal(size=3)
        C = coriolis_matrix(model, nu)
        np.testing.assert_allclose(C, -C.T, atol=0)
        assert nu @ C @ nu == pytest.approx(0.0, abs=1e-12)


def test_coriolis_terms_have_the_papers_signs(module):
    """Turning left (r > 0) while surging pushes the hull to starboard (v_dot < 0): -m11 u r / m22."""
    model = module_model(module)
    acc = nu_dot(model, np.array([1.0, 0.0, 0.5]), np.zeros(3))
    assert acc[1] == pytest.approx(-module.m11_kg * 1.0 * 0.5 / module.m22_kg)
    acc = nu_dot(model, np.array([0.0, 1.0, 0.5]), np.zeros(3))
    assert acc[0] == pytest.approx((module.m22_kg * 1.0 * 0.5) / module.m11_kg)
    acc = nu_dot(model, np.array([1.0, 1.0, 0.0]), np.zeros(3))
    assert acc[2] == pytest.approx(-(module.m22_kg - module.m11_kg) / module.m33_kgm2)


def test_kinematics_rotates_body_velocity_into_the_world(module):
    d = eta_dot(np.array([0.0, 0.0, np.pi / 2]), np.array([1.0, 0.5, 0.2]))
    np.testing.assert_allclose(d, [-0.5, 1.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(rotation(0.3) @ [1.0, 0.5, 0.2], eta_dot(np.array([0, 0, 0.3]), np.array([1.0, 0.5, 0.2])))


def test_wrap_angle_lands_in_minus_pi_pi():
    assert wrap_angle(3 * np.pi) == pytest.approx(np.pi)
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)
    assert wrap_angle(-3 * np.pi / 2) == pytest.approx(np.pi / 2)


def test_analytic_jacobian_matches_finite_differences(module, rng):
    from roboat_model.integrators import numerical_jacobian
    from roboat_model.vessel import state_jacobian

    model = module_model(module)
    for _ in range(10):
        q, tau = rng.normal(size=6), rng.normal(size=3)
        num = numerical_jacobian(lambda _t, y: state_derivative(model, y, tau), 0.0, q, eps=1e-7)
        np.testing.assert_allclose(state_jacobian(model, q), num, atol=1e-5)
