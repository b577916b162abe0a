import numpy as np

from roboat_model.kinematics import (
    local_specific_force, local_velocity, local_velocity_rate, module_pose,
    structure_pose_from_module, structure_velocity_from_local,
)
from roboat_model.vessel import rotation


def test_velocity_at_an_offset_adds_omega_cross_r():
    nu = np.array([0.3, 0.1, 0.5])
    np.testing.assert_allclose(local_velocity(nu, np.array([0.9, 0.0])), [0.3, 0.1 + 0.45, 0.5])
    np.testing.assert_allclose(local_velocity(nu, np.array([0.0, 0.45])), [0.3 - 0.225, 0.1, 0.5])


def test_pure_rotation_gives_a_centripetal_specific_force():
    nu, nu_dot = np.array([0.0, 0.0, 0.4]), np.zeros(3)
    a = local_specific_force(nu, nu_dot, np.array([1.8, 0.0]))
    np.testing.assert_allclose(a, [-0.4**2 * 1.8, 0.0], atol=1e-12)


def test_specific_force_is_the_world_acceleration_of_the_point_in_body_axes(rng):
    """Differentiate the world velocity of the module's point numerically and compare."""
    offset = np.array([1.2, -0.7])
    for _ in range(5):
        eta0, nu0, nu_dot = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)

        def world_velocity(t):
            nu = nu0 + nu_dot * t
            psi = eta0[2] + nu0[2] * t + 0.5 * nu_dot[2] * t * t
            return (rotation(psi) @ local_velocity(nu, offset))[:2], psi

        h = 1e-6
        (v_plus, _), (v_minus, _), (_, psi0) = world_velocity(h), world_velocity(-h), world_velocity(0.0)
        acc_world = (v_plus - v_minus) / (2 * h)
        acc_body = rotation(psi0)[:2, :2].T @ acc_world
        np.testing.assert_allclose(local_specific_force(nu0, nu_dot, offset), acc_body, atol=1e-6)


def test_velocity_rate_at_an_offset():
    np.testing.assert_allclose(local_velocity_rate(np.array([0.1, 0.2, 0.3]), np.array([2.0, 1.0])), [-0.2, 0.8, 0.3])


def test_pose_and_velocity_round_trips(rng):
    for _ in range(5):
        eta, nu, r = rng.normal(size=3), rng.normal(size=3), rng.normal(size=2)
        np.testing.assert_allclose(structure_pose_from_module(module_pose(eta, r), r), eta, atol=1e-12)
        np.testing.assert_allclose(structure_velocity_from_local(local_velocity(nu, r), r), nu, atol=1e-12)
    p = module_pose(np.array([1.0, 2.0, np.pi / 2]), np.array([0.9, 0.0]))
    np.testing.assert_allclose(p, [1.0, 2.9, np.pi / 2], atol=1e-12)
