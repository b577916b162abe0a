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
from functools import lru_cache

import numpy as np

X, Y, PSI, U, V, R, UD, VD, RD = range(9)
DIM = 9
POSE = slice(0, 3)
VELOCITY = slice(3, 6)
ACCELERATION = slice(6, 9)

_ORDERS = np.add.outer(np.arange(4), np.arange(4)) + 1.0


def wrap(angle: float) -> float:
    """Wrap to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def propagate(s: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(s(t + dt), F = d s(t + dt) / d s(t)) for the constant-acceleration model."""
    x, y, psi, u, v, r, ud, vd, rd = (float(value) for value in s)
    # Simpson's rule over the nodes 0, dt/2, dt (scalar math: numpy is slower on 3-vectors).
    sx = sy = 0.0  # integrals of the world velocity
    gx = gy = 0.0  # ... of d(world velocity)/d(psi_t) = [-vy, vx]
    gx_t = gy_t = gx_t2 = gy_t2 = 0.0  # ... times tau and tau^2 / 2 (psi_t's derivatives in r, r_dot)
    cu = su = cu_t = su_t = 0.0  # integrals of cos, sin and tau cos, tau sin (derivatives in u, u_dot, v, v_dot)
    for frac, weight in ((0.0, 1.0 / 6.0), (0.5, 4.0 / 6.0), (1.0, 1.0 / 6.0)):
        tau = frac * dt
        w = weight * dt
        psi_t = psi + r * tau + 0.5 * rd * tau * tau
        c, sn = math.cos(psi_t), math.sin(psi_t)
        u_t, v_t = u + ud * tau, v + vd * tau
        vx, vy = u_t * c - v_t * sn, u_t * sn + v_t * c
        sx += w * vx
        sy += w * vy
        gx -= w * vy
        gy += w * vx
        gx_t -= w * vy * tau
        gy_t += w * vx * tau
        gx_t2 -= w * vy * 0.5 * tau * tau
        gy_t2 += w * vx * 0.5 * tau * tau
        cu += w * c
        su += w * sn
        cu_t += w * tau * c
        su_t += w * tau * sn
    out = np.array([
        x + sx, y + sy, wrap(psi + r * dt + 0.5 * rd * dt * dt),
        u + ud * dt, v + vd * dt, r + rd * dt, ud, vd, rd,
    ])
    F = np.eye(DIM)
    F[X, PSI], F[Y, PSI] = gx, gy
    F[X, R], F[Y, R] = gx_t, gy_t
    F[X, RD], F[Y, RD] = gx_t2, gy_t2
    F[X, U], F[Y, U] = cu, su
    F[X, V], F[Y, V] = -su, cu
    F[X, UD], F[Y, UD] = cu_t, su_t
    F[X, VD], F[Y, VD] = -su_t, cu_t
    F[PSI, R], F[PSI, RD] = dt, 0.5 * dt * dt
    F[U, UD] = F[V, VD] = F[R, RD] = dt
    return out, F


@lru_cache(maxsize=64)
def _noise_weights(dt: float, q_linear: float, q_yaw: float) -> np.ndarray:
    """kron(H(dt), Qc), H_ij = dt^(i+j+1) / (i+j+1): the time integrals of t^(i+j)."""
    weights = dt**_ORDERS / _ORDERS
    return np.kron(weights, np.diag([q_linear, q_linear, q_yaw]))


def process_noise(s: np.ndarray, dt: float, q_linear: float, q_yaw: float) -> np.ndarray:
    """Q over dt for white jerk of PSD diag(q_linear, q_linear, q_yaw), linearised at ``s``."""
    psi, u, v = float(s[PSI]), float(s[U]), float(s[V])
    c, sn = math.cos(psi), math.sin(psi)
    bases = np.zeros((DIM, 12))  # [B0 B1 B2 B3], each DIM x 3 (columns: u_dot, v_dot, r_dot jerk)
    bases[UD, 0] = bases[VD, 1] = bases[RD, 2] = 1.0  # B0 = G
    bases[U, 3] = bases[V, 4] = bases[R, 5] = 1.0  # B1 = A G
    bases[X, 6], bases[Y, 6] = 0.5 * c, 0.5 * sn  # B2 = A^2 G / 2
    bases[X, 7], bases[Y, 7] = -0.5 * sn, 0.5 * c
    bases[PSI, 8] = 0.5
    bases[X, 11] = (-u * sn - v * c) / 6.0  # B3 = A^3 G / 6 (only the yaw jerk reaches this far)
    bases[Y, 11] = (u * c - v * sn) / 6.0
    return bases @ _noise_weights(dt, q_linear, q_yaw) @ bases.T
