"""Measurement models h(s), their Jacobians H and residuals, for the state of ``process_model``.

* ``imu``: z = [r, a_x, a_y], the gyro's yaw rate and the accelerometer's planar specific force of
  a point moving with body velocity nu and component rates nu_dot (``roboat_model.kinematics``):
      a_x = u_dot - r v,   a_y = v_dot + r u.
  The IMU sits at the module's origin, so these are the module's own nu and nu_dot.
* ``odom_pose``: z = [x, y, psi], the NDT pose of the module in ``map``; yaw residual wrapped.
* ``odom_twist``: z = [u, v, r], the NDT twist in the module's body frame.

Each block is 3-dimensional; odometry pose and twist are separate blocks (their message
covariances are independent), so a pose jump is gated without discarding the twist.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from roboat_model.kinematics import specific_force
from roboat_estimation.process_model import DIM, PSI, R, U, UD, V, VD, X, Y, wrap

BLOCK_KINDS = ("odom_pose", "odom_twist", "imu")

_POSE_H = np.zeros((3, DIM))
_POSE_H[0, X] = _POSE_H[1, Y] = _POSE_H[2, PSI] = 1.0
_TWIST_H = np.zeros((3, DIM))
_TWIST_H[0, U] = _TWIST_H[1, V] = _TWIST_H[2, R] = 1.0


# The state's entries are read as Python floats (``tolist``): indexing a numpy array element by
# element and computing with numpy scalars costs several times more at this size; the values
# are the same.


def imu_h(s: np.ndarray) -> np.ndarray:
    values = s.tolist()
    a_x, a_y = specific_force(values[3:6], values[6:9])
    return np.array([values[R], a_x, a_y])


def imu_jacobian(s: np.ndarray) -> np.ndarray:
    values = s.tolist()
    u, v, r = values[U], values[V], values[R]
    H = np.zeros((3, DIM))
    H[0, R] = 1.0
    H[1, UD], H[1, R], H[1, V] = 1.0, -v, -r
    H[2, VD], H[2, R], H[2, U] = 1.0, u, r
    return H


def pose_h(s: np.ndarray) -> np.ndarray:
    return s[0:3].copy()


def pose_jacobian(_s: np.ndarray) -> np.ndarray:
    return _POSE_H


def twist_h(s: np.ndarray) -> np.ndarray:
    return s[3:6].copy()


def twist_jacobian(_s: np.ndarray) -> np.ndarray:
    return _TWIST_H


def plain_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    return z - hx


def pose_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    y = z - hx
    y[2] = wrap(float(y[2]))
    return y


Model = tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray],
              Callable[[np.ndarray, np.ndarray], np.ndarray]]

MODELS: dict[str, Model] = {
    "imu": (imu_h, imu_jacobian, plain_residual),
    "odom_pose": (pose_h, pose_jacobian, pose_residual),
    "odom_twist": (twist_h, twist_jacobian, plain_residual),
}
