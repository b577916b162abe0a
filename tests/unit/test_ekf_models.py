"""EKF core: process and measurement models, the gated Joseph update, covariance upkeep."""

import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter
from scipy.linalg import expm

from roboat_model.integrators import rk4_step
from roboat_model.kinematics import specific_force
from roboat_estimation.ekf_core import FUSED, GATED, NUMERICAL, PlanarEkf
from roboat_estimation.measurement_models import MODELS, imu_h, imu_jacobian
from roboat_estimation.measurements import Block
from roboat_estimation.process_model import process_noise, propagate, wrap


def random_state(rng: np.random.Generator) -> np.ndarray:
    s = rng.normal(0.0, 1.0, 9)
    s[2] = rng.uniform(-math.pi, math.pi)
    return s


def continuous_jacobian(s: np.ndarray) -> np.ndarray:
    _, _, psi, u, v, _, _, _, _ = s
    c, sn = math.cos(psi), math.sin(psi)
    A = np.zeros((9, 9))
    A[0, 2], A[0, 3], A[0, 4] = -u * sn - v * c, c, -sn
    A[1, 2], A[1, 3], A[1, 4] = u * c - v * sn, sn, c
    A[2, 5] = A[3, 6] = A[4, 7] = A[5, 8] = 1.0
    return A


def test_wrap_is_half_open_at_minus_pi():
    assert wrap(math.pi) == pytest.approx(math.pi)
    assert wrap(-math.pi) == pytest.approx(math.pi)
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


def test_propagation_matches_the_continuous_model(rng):
    def rhs(_t, z):
        _, _, psi, u, v, r, ud, vd, rd = z
        return np.array([u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi),
                         r, ud, vd, rd, 0.0, 0.0, 0.0])

    s = random_state(rng)
    out, _ = propagate(s, 0.1)
    z = s.copy()
    for _ in range(200):
        z = rk4_step(rhs, 0.0, z, 0.1 / 200)
    z[2] = wrap(z[2])
    np.testing.assert_allclose(out, z, atol=1e-8)


def test_transition_jacobian_is_the_derivative_of_the_propagation(rng):
    s = random_state(rng)
    _, F = propagate(s, 0.08)
    numeric = np.zeros((9, 9))
    for k in range(9):
        e = np.zeros(9)
        e[k] = 1e-6
        diff = propagate(s + e, 0.08)[0] - propagate(s - e, 0.08)[0]
        diff[2] = wrap(diff[2])
        numeric[:, k] = diff / 2e-6
    np.testing.assert_allclose(F, numeric, atol=1e-8)


def test_process_noise_equals_van_loan_of_the_linearised_model(rng):
    s = random_state(rng)
    dt, q_lin, q_yaw = 0.1, 0.3, 0.2
    A = continuous_jacobian(s)
    G = np.zeros((9, 3))
    G[6, 0] = G[7, 1] = G[8, 2] = 1.0
    M = np.zeros((18, 18))
    M[:9, :9] = -A
    M[:9, 9:] = G @ np.diag([q_lin, q_lin, q_yaw]) @ G.T
    M[9:, 9:] = A.T
    E = expm(M * dt)
    expected = E[9:, 9:].T @ E[:9, 9:]
    Q = process_noise(s, dt, q_lin, q_yaw)
    np.testing.assert_allclose(Q, expected, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(Q) > -1e-15)


def test_imu_model_is_the_specific_force_and_its_jacobian(rng):
    s = random_state(rng)
    h = imu_h(s)
    assert h[0] == s[5]
    np.testing.assert_allclose(h[1:], specific_force(s[3:6], s[6:9]))
    numeric = np.zeros((3, 9))
    for k in range(9):
        e = np.zeros(9)
        e[k] = 1e-6
        numeric[:, k] = (imu_h(s + e) - imu_h(s - e)) / 2e-6
    np.testing.assert_allclose(imu_jacobian(s), numeric, atol=1e-8)


def _filter(rng: np.random.Generator) -> PlanarEkf:
    ekf = PlanarEkf(0.003, 0.002)
    L = rng.normal(0.0, 0.3, (9, 9))
    ekf.initialise(0, random_state(rng), L @ L.T + 0.01 * np.eye(9))
    return ekf


@pytest.mark.parametrize("kind", ["imu", "odom_pose", "odom_twist"])
def test_update_equals_filterpys_extended_kalman_filter(rng, kind):
    ekf = _filter(rng)
    x0, P0 = ekf.x, ekf.P
    h, jacobian, residual = MODELS[kind]
    z = h(x0) + rng.normal(0.0, 0.1, 3)
    cov = np.diag([0.05, 0.04, 0.03])
    result = ekf.update(Block(kind, z, cov), gate=0.0)
    assert result.outcome == FUSED

    ref = ExtendedKalmanFilter(dim_x=9, dim_z=3)
    ref.x, ref.P = x0.reshape(9, 1), P0
    ref.update(z.reshape(3, 1), HJacobian=lambda x: jacobian(x[:, 0]), Hx=lambda x: h(x[:, 0]).reshape(3, 1),
               R=cov, residual=lambda a, b: residual(a[:, 0], b[:, 0]).reshape(3, 1))
    expected_x = ref.x[:, 0].copy()
    expected_x[2] = wrap(expected_x[2])
    np.testing.assert_allclose(ekf.x, expected_x, atol=1e-12)
    np.testing.assert_allclose(ekf.P, 0.5 * (ref.P + ref.P.T), atol=1e-12)


def test_gate_uses_the_innovation_before_the_update(rng):
    ekf = _filter(rng)
    x0, P0 = ekf.x, ekf.P
    cov = np.eye(3) * 0.01
    z = x0[0:3] + np.array([0.3, -0.2, 0.1])
    H = MODELS["odom_pose"][1](x0)
    y = z - x0[0:3]
    prior_distance = math.sqrt(y @ np.linalg.solve(H @ P0 @ H.T + cov, y))
    gated = ekf.update(Block("odom_pose", z, cov), gate=0.999 * prior_distance)
    assert gated.outcome == GATED
    assert gated.mahalanobis == pytest.approx(prior_distance)
    np.testing.assert_array_equal(ekf.x, x0)  # nothing fused
    np.testing.assert_array_equal(ekf.P, P0)
    fused = ekf.update(Block("odom_pose", z, cov), gate=1.001 * prior_distance)
    assert fused.outcome == FUSED and fused.mahalanobis == pytest.approx(prior_distance)


def test_yaw_residual_is_wrapped_across_pi(rng):
    ekf = PlanarEkf(0.003, 0.002)
    x0 = np.zeros(9)
    x0[2] = math.pi - 0.01
    ekf.initialise(0, x0, np.eye(9) * 0.01)
    result = ekf.update(Block("odom_pose", np.array([0.0, 0.0, -math.pi + 0.01]), np.eye(3) * 0.01), gate=5.0)
    assert result.outcome == FUSED  # a 0.02 rad residual, not 2 pi - 0.02
    assert result.mahalanobis < 1.0
    assert abs(abs(ekf.x[2]) - math.pi) < 0.011
    assert -math.pi < ekf.x[2] <= math.pi


def test_non_finite_results_are_undone(rng):
    ekf = _filter(rng)
    x0, P0 = ekf.x, ekf.P
    result = ekf.update(Block("imu", np.array([1e300, 1e300, 1e300]), np.eye(3) * 1e300), gate=0.0)
    assert result.outcome == NUMERICAL
    np.testing.assert_array_equal(ekf.x, x0)
    np.testing.assert_array_equal(ekf.P, P0)


def test_a_covariance_that_lost_definiteness_is_repaired(rng):
    ekf = _filter(rng)
    P = ekf.P
    w, V = np.linalg.eigh(P)
    w[0] = -1e-6  # what round-off can do to a near-singular P
    ekf._kf.P = (V * w) @ V.T
    ekf.ensure_positive_definite()
    assert ekf.covariance_repairs == 1
    np.linalg.cholesky(ekf.P)
    np.testing.assert_allclose(ekf.P, ekf.P.T)


def test_prediction_substeps_long_intervals_and_grows_the_covariance(rng):
    ekf = _filter(rng)
    x0, P0 = ekf.x, ekf.P
    assert ekf.predict_to(2_000_000_000)
    assert ekf.t_ns == 2_000_000_000
    assert np.all(np.diag(ekf.P) >= np.diag(P0) - 1e-12)
    # 40 substeps of 0.05 s stay on the continuous model over a 2 s gap (a dropout of both sensors).
    z = x0.copy()
    for _ in range(40):
        z, _ = propagate(z, 0.05)
    np.testing.assert_allclose(ekf.x, z, atol=1e-12)
    reference = x0.copy()
    for _ in range(2000):
        reference, _ = propagate(reference, 0.001)
    np.testing.assert_allclose(ekf.x[0:2], reference[0:2], atol=1e-4)
