"""Process model of the EKF: a planar rigid body with constant body acceleration, driven by white jerk.

State (Fossen's eta, nu and nu_dot of the robot's own module, SI units):

  s = [x, y, psi, u, v, r, u_dot, v_dot, r_dot]
      eta = [x, y, psi] pose in the world frame ``map``                 [m, m, rad]
      nu  = [u, v, r] body velocity                                      [m/s, m/s, rad/s]
      nu_dot = rates of nu's components (the follower law's nu_dot_i,
               eq. DistributedControlLawWithLocalMeasurement)             [m/s^2, m/s^2, rad/s^2]

Continuous model: eta_dot = T(eta) nu (eq. kinematicequation), nu_dot' = w with w white jerk of
power spectral density Qc = diag(q_lin, q_lin, q_yaw). The dynamics of eq. GeneralUSVDynamics are
not used: a module does not know the structure's total wrench, and the consensus law wants the
acceleration measured, not predicted from a model it is meant to be robust to.

Discretisation over dt (exact in nu, psi; the position integral by Simpson's rule, exact for cubic
integrands and so within O(dt^5) here), with F its exact Jacobian. The linearised continuous
system A is nilpotent (A^4 = 0: jerk -> nu_dot -> nu -> psi -> position), so the process noise
Q = int_0^dt Phi(t) G Qc G^T Phi(t)^T dt with Phi(t) = sum_{i<4} A^i t^i / i! has the closed form
Q = sum_{i,j} B_i Qc B_j^T dt^(i+j+1) / (i+j+1), B_i = A^i G / i!.
"""

from __future__ import annotations

import math

import numpy as np

X, Y, PSI, U, V, R, UD, VD, RD = range(9)
DIM = 9
POSE = slice(0, 3)
VELOCITY = slice(3, 6)
ACCELERATION = slice(6, 9)

_SIMPSON_TAU = np.array([0.0, 0.5, 1.0])
_SIMPSON_W = np.array([1.0, 4.0, 1.0]) / 6.0
# H_ij = 1 / (i + j + 1): the time integrals of t^(i+j) (times dt^(i+j+1), applied per call).
_ORDERS = np.add.outer(np.arange(4), np.arange(4)) + 1.0


def wrap(angle: float) -> float:
    """Wrap to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def propagate(s: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(s(t + dt), F = d s(t + dt) / d s(t)) for the constant-acceleration model."""
    x, y, psi, u, v, r, ud, vd, rd = s
    tau = _SIMPSON_TAU * dt
    psi_t = psi + r * tau + 0.5 * rd * tau * tau
    u_t = u + ud * tau
    v_t = v + vd * tau
    c, sn = np.cos(psi_t), np.sin(psi_t)
    w = _SIMPSON_W * dt  # quadrature weights
    vx = u_t * c - v_t * sn  # world velocity at the nodes
    vy = u_t * sn + v_t * c
    out = np.array([
        x + w @ vx,
        y + w @ vy,
        wrap(psi + r * dt + 0.5 * rd * dt * dt),
        u + ud * dt,
        v + vd * dt,
        r + rd * dt,
        ud, vd, rd,
    ])
    F = np.eye(DIM)
    # d(world velocity)/d(psi_t) = [-vy, vx]; psi_t depends on psi, r (tau) and r_dot (tau^2 / 2).
    dpsi_x, dpsi_y = w * -vy, w * vx
    F[X, PSI], F[Y, PSI] = dpsi_x.sum(), dpsi_y.sum()
    F[X, R], F[Y, R] = dpsi_x @ tau, dpsi_y @ tau
    half_tau2 = 0.5 * tau * tau
    F[X, RD], F[Y, RD] = dpsi_x @ half_tau2, dpsi_y @ half_tau2
    F[X, U], F[Y, U] = w @ c, w @ sn
    F[X, V], F[Y, V] = -(w @ sn), w @ c
    F[X, UD], F[Y, UD] = (w * tau) @ c, (w * tau) @ sn
    F[X, VD], F[Y, VD] = -((w * tau) @ sn), (w * tau) @ c
    F[PSI, R], F[PSI, RD] = dt, 0.5 * dt * dt
    F[U, UD] = F[V, VD] = F[R, RD] = dt
    return out, F


def process_noise(s: np.ndarray, dt: float, q_linear: float, q_yaw: float) -> np.ndarray:
    """Q over dt for white jerk of PSD diag(q_linear, q_linear, q_yaw), linearised at ``s``."""
    _, _, psi, u, v, _, _, _, _ = s
    c, sn = math.cos(psi), math.sin(psi)
    bases = np.zeros((DIM, 12))  # [B0 B1 B2 B3], each DIM x 3 (columns: u_dot, v_dot, r_dot jerk)
    bases[UD, 0] = bases[VD, 1] = bases[RD, 2] = 1.0  # B0 = G
    bases[U, 3] = bases[V, 4] = bases[R, 5] = 1.0  # B1 = A G
    bases[X, 6], bases[Y, 6] = 0.5 * c, 0.5 * sn  # B2 = A^2 G / 2
    bases[X, 7], bases[Y, 7] = -0.5 * sn, 0.5 * c
    bases[PSI, 8] = 0.5
    bases[X, 11] = (-u * sn - v * c) / 6.0  # B3 = A^3 G / 6 (only the yaw jerk reaches this far)
    bases[Y, 11] = (u * c - v * sn) / 6.0
    weights = dt**_ORDERS / _ORDERS
    qc = np.array([q_linear, q_linear, q_yaw])
    return bases @ np.kron(weights, np.diag(qc)) @ bases.T
