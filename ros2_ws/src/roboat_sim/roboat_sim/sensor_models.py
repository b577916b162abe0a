"""What every module's own sensors measure, for all modules at once.

The structure's centre-of-mass state (eta, nu) and its rate nu_dot are mapped to each module's
offset r_i with roboat_model.kinematics (module_pose, local_velocity, local_specific_force): the
kinematics functions unpack their arguments by component, so passing components as length-N rows
evaluates every module in one call.

  IMU       yaw rate r (gyro z) and the planar specific force a_i in the module's body frame
  odometry  the module's pose eta_i in map and its body twist nu_i = nu + omega x r_i

Noise is added by the caller's standard normals times the spec's standard deviations, so the
random stream's order is the core's business, not this module's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboat_model import kinematics
from roboat_model.vessel import wrap_angle


@dataclass(frozen=True)
class ImuSample:
    t_ns: int
    yaw_rate: np.ndarray  # (N,) [rad/s]
    specific_force: np.ndarray  # (N, 2) [m/s^2], body frame


@dataclass(frozen=True)
class OdomSample:
    t_ns: int
    pose: np.ndarray  # (N, 3) [m, m, rad] in map
    twist: np.ndarray  # (N, 3) [m/s, m/s, rad/s] in the module's body frame


def _rows(vec: np.ndarray, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(vec, dtype=float)[:, None], (len(vec), n))


def module_poses(eta: np.ndarray, offsets_t: np.ndarray) -> np.ndarray:
    """(N, 3) poses of the modules; ``offsets_t`` is the 2 x N transpose of Layout.offsets."""
    return kinematics.module_pose(_rows(eta, offsets_t.shape[1]), offsets_t).T


def module_velocities(nu: np.ndarray, offsets_t: np.ndarray) -> np.ndarray:
    """(N, 3) body twists nu_i of the modules."""
    return kinematics.local_velocity(_rows(nu, offsets_t.shape[1]), offsets_t).T


def module_specific_forces(nu: np.ndarray, nu_dot: np.ndarray, offsets_t: np.ndarray) -> np.ndarray:
    """(N, 2) planar specific forces of the modules (omega x r and centripetal terms included)."""
    n = offsets_t.shape[1]
    return kinematics.local_specific_force(_rows(nu, n), _rows(nu_dot, n), offsets_t).T


def imu_sample(
    t_ns: int, nu: np.ndarray, nu_dot: np.ndarray, offsets_t: np.ndarray, noise: np.ndarray
) -> ImuSample:
    """``noise`` (N, 3): yaw rate, a_x, a_y noise, already scaled to the spec."""
    force = module_specific_forces(nu, nu_dot, offsets_t) + noise[:, 1:3]
    yaw_rate = np.full(offsets_t.shape[1], float(nu[2])) + noise[:, 0]
    return ImuSample(t_ns, yaw_rate, force)


def odom_sample(t_ns: int, eta: np.ndarray, nu: np.ndarray, offsets_t: np.ndarray, noise: np.ndarray) -> OdomSample:
    """``noise`` (N, 6): x, y, psi (map), u, v, r (body), already scaled to the spec."""
    pose = module_poses(eta, offsets_t) + noise[:, 0:3]
    pose[:, 2] = wrap_angle(pose[:, 2])
    twist = module_velocities(nu, offsets_t) + noise[:, 3:6]
    return OdomSample(t_ns, pose, twist)
