"""Checked measurements: what the EKF fuses, built from plain arrays (the node converts messages).

A measurement is rejected here, with a one-line reason, if any value is NaN/inf, or if the
covariance it would be fused with is not a finite, symmetric, positive-definite matrix (a driver
that publishes zeros or -1 is told to switch ``covariance_source`` to ``config``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roboat_estimation.ekf_config import EkfConfig

ODOMETRY = "odometry"
IMU = "imu"
SENSORS = (ODOMETRY, IMU)  # also the fusion order of measurements with equal stamps


class InvalidMeasurement(ValueError):
    """A measurement that must not be fused; ``str(err)`` says why."""


@dataclass(frozen=True)
class Block:
    kind: str  # a key of measurement_models.MODELS
    z: np.ndarray  # (3,)
    cov: np.ndarray  # (3, 3)


@dataclass
class Measurement:
    sensor: str
    stamp_ns: int
    blocks: tuple[Block, ...]
    seq: int = 0  # arrival order, set by the fusion (the last tie-breaker)
    outcomes: list[str] = field(default_factory=list)  # per block, set when fused

    def sort_key(self) -> tuple[int, int, int]:
        return (self.stamp_ns, SENSORS.index(self.sensor), self.seq)


def imu_measurement(
    stamp_ns: int, yaw_rate: float, accel_xy: np.ndarray, yaw_rate_var: float, accel_cov: np.ndarray,
    config: EkfConfig,
) -> Measurement:
    """Gyro z [rad/s] and accelerometer x, y [m/s^2] with their message (co)variances."""
    z = _finite_vector([yaw_rate, *np.asarray(accel_xy, dtype=float).reshape(-1)], 3, "imu values")
    if config.use_message_covariance:
        cov = np.zeros((3, 3))
        cov[0, 0] = yaw_rate_var
        cov[1:, 1:] = np.asarray(accel_cov, dtype=float).reshape(2, 2)
        cov = checked_covariance(cov, "imu covariance")
    else:
        cov = np.diag([config.imu_yaw_rate_std_radps**2] + [config.imu_accel_std_mps2**2] * 2)
    return Measurement(IMU, _stamp(stamp_ns), (Block("imu", z, cov),))


def odometry_measurement(
    stamp_ns: int, eta: np.ndarray, nu: np.ndarray, pose_cov: np.ndarray, twist_cov: np.ndarray,
    config: EkfConfig,
) -> Measurement:
    """Pose [m, m, rad] in map and body twist [m/s, m/s, rad/s] with their planar 3x3 covariances."""
    pose = _finite_vector(eta, 3, "odometry pose")
    if config.use_message_covariance:
        p_cov = checked_covariance(pose_cov, "odometry pose covariance")
    else:
        p, y = config.odom_position_std_m**2, config.odom_yaw_std_rad**2
        p_cov = np.diag([p, p, y])
    blocks = [Block("odom_pose", pose, p_cov)]
    if config.use_odom_twist:
        twist = _finite_vector(nu, 3, "odometry twist")
        if config.use_message_covariance:
            t_cov = checked_covariance(twist_cov, "odometry twist covariance")
        else:
            lv, yr = config.odom_linear_velocity_std_mps**2, config.odom_yaw_rate_std_radps**2
            t_cov = np.diag([lv, lv, yr])
        blocks.append(Block("odom_twist", twist, t_cov))
    return Measurement(ODOMETRY, _stamp(stamp_ns), tuple(blocks))


def checked_covariance(cov: np.ndarray, what: str) -> np.ndarray:
    """``cov`` if it is a finite, symmetric, positive-definite 3x3 matrix; else InvalidMeasurement.
    Scalar math (Sylvester's criterion): numpy's checks cost ~100 us at this size, per message."""
    cov = np.asarray(cov, dtype=float)
    if cov.shape != (3, 3):
        raise InvalidMeasurement(f"{what}: expected 3x3, got shape {cov.shape}")
    (a, b, c), (d, e, f), (g, h, i) = cov.tolist()
    if not math.isfinite(a + b + c + d + e + f + g + h + i):
        raise InvalidMeasurement(f"{what}: not finite")
    scale = max(abs(a), abs(e), abs(i), 1e-300)
    if max(abs(b - d), abs(c - g), abs(f - h)) > 1e-9 * scale:
        raise InvalidMeasurement(f"{what}: not symmetric")
    minor2 = a * e - b * d
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if not (a > 0.0 and minor2 > 0.0 and det > 0.0):
        raise InvalidMeasurement(
            f"{what}: not positive definite (diagonal {a:g}, {e:g}, {i:g}); if the driver's "
            "covariances are placeholders, set covariance_source: config"
        )
    return cov


def _finite_vector(values: object, size: int, what: str) -> np.ndarray:
    try:
        vec = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidMeasurement(f"{what}: not numbers") from None
    if vec.size != size:
        raise InvalidMeasurement(f"{what}: expected {size} values, got {vec.size}")
    if not math.isfinite(float(vec.sum())):
        raise InvalidMeasurement(f"{what}: not finite ({', '.join(f'{v:g}' for v in vec)})")
    return vec


def _stamp(stamp_ns: int) -> int:
    if isinstance(stamp_ns, bool) or not isinstance(stamp_ns, (int, np.integer)) or stamp_ns < 0:
        raise InvalidMeasurement(f"stamp: expected a non-negative integer of nanoseconds, got {stamp_ns!r}")
    return int(stamp_ns)
