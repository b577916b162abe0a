"""CasADi version of the structure dynamics, generated from the same model code as numpy's.

``roboat_model.vessel.state_derivative`` is evaluated on CasADi symbols, so the NMPC optimises the
very model the plant integrates (a test checks both agree to 1e-9).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from roboat_model.backend import casadi_backend
from roboat_model.vessel import Dof3Model, state_derivative


def structure_ode(model: Dof3Model) -> ca.Function:
    """``q_dot = f(q, tau)`` with q = [x, y, psi, u, v, r] and tau = [X, Y, N] on the structure."""
    q = ca.SX.sym("q", 6)
    tau = ca.SX.sym("tau", 3)
    q_dot = state_derivative(model, q, tau, casadi_backend())
    return ca.Function("structure_ode", [q, tau], [q_dot], ["q", "tau"], ["q_dot"])


def thrust_ode(model: Dof3Model, input_matrix: np.ndarray) -> ca.Function:
    """``q_dot = f(q, f)`` where the structure's wrench is ``input_matrix @ f`` (3 x n_f): e.g. B for
    the leader alone, N B when the leader assumes every robot applies its wrench."""
    ode = structure_ode(model)
    q = ca.SX.sym("q", 6)
    f = ca.SX.sym("f", input_matrix.shape[1])
    return ca.Function("thrust_ode", [q, f], [ode(q, ca.DM(input_matrix) @ f)], ["q", "f"], ["q_dot"])


def rk4_map(ode: ca.Function, dt: float, substeps: int = 1) -> ca.Function:
    """Discrete map q_next = F(q, u) by RK4 with ``substeps`` steps over dt (u held)."""
    q = ca.SX.sym("q", ode.size1_in(0))
    u = ca.SX.sym("u", ode.size1_in(1))
    h = dt / substeps
    x = q
    for _ in range(substeps):
        k1 = ode(x, u)
        k2 = ode(x + h / 2 * k1, u)
        k3 = ode(x + h / 2 * k2, u)
        k4 = ode(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("rk4_map", [q, u], [x], ["q", "u"], ["q_next"])
