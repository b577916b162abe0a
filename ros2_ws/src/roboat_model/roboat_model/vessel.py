"""3-DOF surface-vessel model of one Roboat module, and of any rigid body of that form.

Notation (Fossen; paper section "System Modeling"), SI units, REP-103 frames: world ENU, body
x forward, y left (port), z up. The paper draws W with z down; its equations keep their form in
these frames (a reflection y -> -y, psi -> -psi leaves M, C(nu), D and T(eta) unchanged), except
B, whose sway and yaw rows depend on the thrusters' sign convention (see ``thrust_matrix``).

  eta = [x, y, psi]          pose in the world frame              [m, m, rad]
  nu  = [u, v, r]            body velocity (surge, sway, yaw rate) [m/s, m/s, rad/s]
                             (the paper's omega is Fossen's r)
  tau = [X, Y, N]            body force and yaw torque (the paper's d = [F, tau]) [N, N, N m]
  f   = [f1, f2, f3, f4]     thruster forces left, right, anterior, rear [N]

  eta_dot = T(eta) nu                                   eq. kinematicequation
  M nu_dot + C(nu) nu + D nu = tau                      eq. GeneralUSVDynamics
  C(nu) = [[0, 0, -m22 v], [0, 0, m11 u], [m22 v, -m11 u, 0]]   eq. CoriolisMaxtrix
  D = diag(X_u, Y_v, N_omega)                           (linear drag, low speed)
  tau = B f                                             eq. AppliedForceMaxtrix
  nu_dot = M^-1 B f - M^-1 (C(nu) + D) nu               eq. MFCPredynamics

The structure of N modules has the same form with other diagonals (``roboat_model.structure``),
so one :class:`Dof3Model` serves the module, the paper's structure model and the composite body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from roboat_model.backend import NUMPY, Backend
from roboat_model.errors import as_positive
from roboat_model.params import ModuleParams


@dataclass(frozen=True)
class Dof3Model:
    """Diagonal mass/inertia M and linear drag D of a 3-DOF rigid body moving in the plane."""

    m11: float  # [kg]
    m22: float  # [kg]
    m33: float  # [kg m^2]
    d11: float  # [N s/m]
    d22: float  # [N s/m]
    d33: float  # [N m s/rad]

    def __post_init__(self) -> None:
        for name in ("m11", "m22", "m33", "d11", "d22", "d33"):
            as_positive(getattr(self, name), f"model.{name}")

    def scaled(self, alpha: float) -> "Dof3Model":
        """The same model with every coefficient times ``alpha`` (a uniform model error)."""
        alpha = as_positive(alpha, "model_scale")
        return Dof3Model(*(alpha * c for c in (self.m11, self.m22, self.m33, self.d11, self.d22, self.d33)))


def module_model(params: ModuleParams) -> Dof3Model:
    return Dof3Model(
        params.m11_kg, params.m22_kg, params.m33_kgm2,
        params.x_u_ns_per_m, params.y_v_ns_per_m, params.n_r_nms_per_rad,
    )


def mass_matrix(model: Dof3Model) -> np.ndarray:
    return np.diag([model.m11, model.m22, model.m33])


def damping_matrix(model: Dof3Model) -> np.ndarray:
    return np.diag([model.d11, model.d22, model.d33])


def coriolis_matrix(model: Dof3Model, nu: np.ndarray) -> np.ndarray:
    """C(nu) of eq. CoriolisMaxtrix (skew-symmetric: it does no work)."""
    u, v, _ = nu
    return np.array([
        [0.0, 0.0, -model.m22 * v],
        [0.0, 0.0, model.m11 * u],
        [model.m22 * v, -model.m11 * u, 0.0],
    ])


def rotation(psi: float) -> np.ndarray:
    """T(eta) of eq. kinematicequation: body velocity -> world velocity (planar rotation)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def thrust_matrix(params: ModuleParams) -> np.ndarray:
    """B of eq. AppliedForceMaxtrix in REP-103 body axes.

    Thrusters: f1 left and f2 right push along +x with moment arm a/2; f3 anterior and f4 rear push
    along +y (to port) with moment arm b/2, as in the paper's B (whose arms give the paper's limits
    16.97 N and 8.10 N m). In the paper's z-down frame f3, f4 push to starboard; in z-up axes the
    paper's yaw row therefore reads [-a/2, a/2, b/2, -b/2]: a forward push on the left side turns
    the boat clockwise seen from above, i.e. negative yaw about z-up.
    """
    a, b = params.length_a_m, params.width_b_m
    return np.array([
        [1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 1.0],
        [-a / 2.0, a / 2.0, b / 2.0, -b / 2.0],
    ])


def eta_dot(eta: Any, nu: Any, ops: Backend = NUMPY) -> Any:
    """eq. kinematicequation, component-wise so numpy and CasADi share it."""
    psi = eta[2]
    u, v, r = nu[0], nu[1], nu[2]
    c, s = ops.cos(psi), ops.sin(psi)
    return ops.stack([u * c - v * s, u * s + v * c, r])


def nu_dot(model: Dof3Model, nu: Any, tau: Any, ops: Backend = NUMPY) -> Any:
    """eq. MFCPredynamics: M^-1 (tau - C(nu) nu - D nu), written out for a diagonal M."""
    u, v, r = nu[0], nu[1], nu[2]
    return ops.stack([
        (tau[0] + model.m22 * v * r - model.d11 * u) / model.m11,
        (tau[1] - model.m11 * u * r - model.d22 * v) / model.m22,
        (tau[2] - (model.m22 - model.m11) * u * v - model.d33 * r) / model.m33,
    ])


def state_derivative(model: Dof3Model, q: Any, tau: Any, ops: Backend = NUMPY) -> Any:
    """q = [x, y, psi, u, v, r] -> q_dot (the NMPC's eq. MPCdynamics with tau given)."""
    eta, nu = q[0:3], q[3:6]
    d_eta = eta_dot(eta, nu, ops)
    d_nu = nu_dot(model, nu, tau, ops)
    return ops.stack([d_eta[0], d_eta[1], d_eta[2], d_nu[0], d_nu[1], d_nu[2]])


def state_jacobian(model: Dof3Model, q: np.ndarray) -> np.ndarray:
    """d q_dot / d q of :func:`state_derivative` (the wrench held): the implicit integrator's
    Newton matrix without finite differences."""
    _, _, psi, u, v, r = q
    c, s = np.cos(psi), np.sin(psi)
    m11, m22, m33 = model.m11, model.m22, model.m33
    jac = np.zeros((6, 6))
    jac[0, 2], jac[0, 3], jac[0, 4] = -u * s - v * c, c, -s
    jac[1, 2], jac[1, 3], jac[1, 4] = u * c - v * s, s, c
    jac[2, 5] = 1.0
    jac[3, 3:] = (-model.d11 / m11, m22 * r / m11, m22 * v / m11)
    jac[4, 3:] = (-m11 * r / m22, -model.d22 / m22, -m11 * u / m22)
    jac[5, 3:] = (-(m22 - m11) * v / m33, -(m22 - m11) * u / m33, -model.d33 / m33)
    return jac


def kinetic_energy(model: Dof3Model, nu: np.ndarray) -> float:
    return 0.5 * float(nu @ mass_matrix(model) @ nu)


def wrap_angle(angle: Any) -> Any:
    """Wrap to (-pi, pi]."""
    wrapped = np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped == -np.pi, np.pi, wrapped)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
