import casadi as ca
import numpy as np

from roboat_model.casadi_model import rk4_map, structure_ode, thrust_ode
from roboat_model.integrators import rk4_step
from roboat_model.layout import parse_layout
from roboat_model.structure import composite_structure_model, paper_structure_model
from roboat_model.vessel import module_model, state_derivative, thrust_matrix


def _models(module):
    lay = parse_layout("canal65")
    return [module_model(module), paper_structure_model(module, lay.dims(module)), composite_structure_model(module, lay)]


def test_numpy_and_casadi_dynamics_agree(module, rng):
    for model in _models(module):
        ode = structure_ode(model)
        for _ in range(50):
            q, tau = rng.normal(size=6) * [5, 5, 3, 1, 1, 1], rng.normal(size=3) * [10, 10, 5]
            expected = state_derivative(model, q, tau)
            got = np.asarray(ode(q, tau)).ravel()
            np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)


def test_casadi_thrust_input_and_rk4_map_agree_with_numpy(module, rng):
    model = module_model(module)
    B = thrust_matrix(module)
    step = rk4_map(thrust_ode(model, B), 0.1, substeps=2)
    for _ in range(10):
        q, f = rng.normal(size=6), rng.uniform(-6, 6, size=4)
        y = q
        for k in range(2):
            y = rk4_step(lambda _t, s: state_derivative(model, s, B @ f), 0.0, y, 0.05)
        np.testing.assert_allclose(np.asarray(step(q, f)).ravel(), y, rtol=1e-9, atol=1e-12)


def test_casadi_input_jacobian_is_the_inverse_mass_matrix(module):
    model = module_model(module)
    q, tau = ca.SX.sym("q", 6), ca.SX.sym("tau", 3)
    jac = ca.Function("j", [q, tau], [ca.jacobian(structure_ode(model)(q, tau), tau)])
    got = np.asarray(jac(np.ones(6), np.zeros(3)))
    np.testing.assert_allclose(got[:3], 0.0)
    np.testing.assert_allclose(got[3:], np.diag([1 / model.m11, 1 / model.m22, 1 / model.m33]), rtol=1e-12)
