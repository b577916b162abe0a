"""Rigid-body kinematics at a module's offset: what that module's own sensors see.

For the structure's centre-of-mass state (eta, nu, nu_dot) and a module at body offset
r = (rx, ry) (headings aligned, paper Fig. 2):

  pose      p_i   = p + R(psi) r,  psi_i = psi
  velocity  nu_i  = [u - r_z ry, v + r_z rx, r_z]                 (nu + omega x r)
  rate      nu_dot_i = [u_dot - r_dot ry, v_dot + r_dot rx, r_dot] (time derivative of nu_i's components)
  specific force (what an IMU's accelerometer reads in the plane, gravity aside)
            a_i = [u_dot_i - r_z v_i, v_dot_i + r_z u_i]
              = nu_dot + omega_dot x r + omega x (omega x r) in body axes (centripetal term -r_z^2 r)

(r_z is the yaw rate, nu[2].) The follower law uses nu_i and nu_dot_i (eq.
DistributedControlLawWithLocalMeasurement); the EKF's IMU model is a_i.
"""

from __future__ import annotations

import numpy as np


def module_pose(eta: np.ndarray, offset: np.ndarray) -> np.ndarray:
    x, y, psi = eta
    c, s = np.cos(psi), np.sin(psi)
    rx, ry = offset
    return np.array([x + c * rx - s * ry, y + s * rx + c * ry, psi])


def local_velocity(nu: np.ndarray, offset: np.ndarray) -> np.ndarray:
    u, v, r = nu
    rx, ry = offset
    return np.array([u - r * ry, v + r * rx, r])


def local_velocity_rate(nu_dot: np.ndarray, offset: np.ndarray) -> np.ndarray:
    du, dv, dr = nu_dot
    rx, ry = offset
    return np.array([du - dr * ry, dv + dr * rx, dr])


def specific_force(nu: np.ndarray, nu_dot: np.ndarray) -> np.ndarray:
    """Planar accelerometer reading of a point with body velocity nu and its rate nu_dot."""
    u, v, r = nu
    du, dv, _ = nu_dot
    return np.array([du - r * v, dv + r * u])


def local_specific_force(nu: np.ndarray, nu_dot: np.ndarray, offset: np.ndarray) -> np.ndarray:
    return specific_force(local_velocity(nu, offset), local_velocity_rate(nu_dot, offset))


def structure_velocity_from_local(nu_i: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Inverse of :func:`local_velocity` (the leader refers its estimate to the centre of mass)."""
    return local_velocity(nu_i, -np.asarray(offset, dtype=float))


def structure_pose_from_module(eta_i: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Inverse of :func:`module_pose`."""
    x, y, psi = eta_i
    c, s = np.cos(psi), np.sin(psi)
    rx, ry = offset
    return np.array([x - (c * rx - s * ry), y - (s * rx + c * ry), psi])
