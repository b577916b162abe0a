"""Sensor and actuation noise of the plant: presets, and the covariances the messages carry.

The paper ("Simulations") corrupts the measured velocities with N(0, 0.1 I3), the actuation with
N(0, 0.1 I3) and the accelerations with N(0, 0.03 I3). Two readings of the second argument:

* ``paper`` (default) reads it as the STANDARD DEVIATION: 0.1 m/s, 0.1 rad/s, 0.1 N, 0.1 N m and
  0.03 m/s^2. Why: the paper's Fig. 10 shows the followers' measured velocities "clearly
  different" while the 65-robot structure rotates; those differences are omega x r_i, about
  +-0.1 m/s across an 8 m structure turning at 0.03 rad/s. With a 0.316 m/s noise on every sample
  they could not be seen; with 0.1 m/s they can. 0.1 m/s for LiDAR-NDT velocities, 0.03 m/s^2 for
  a MEMS accelerometer and 0.1 N on a 6 N thruster are also what such sensors and thrusters give.
* ``paper_covariance`` reads it as the COVARIANCE (N(mu, Sigma)): standard deviations
  sqrt(0.1) = 0.316 and sqrt(0.03) = 0.173. It is kept for comparison: a run with it shows how the
  team degrades with three times the noise.

Either way the noise goes on:

  LiDAR odometry twist (u, v, r)        the measured velocities
  IMU yaw rate r                        a measured velocity too
  IMU specific force (x, y)             the accelerations
  actuation, each module's (X, Y, N)    drawn once per control period and held
  LiDAR-NDT pose (x, y, psi)            std 0.02 m, 0.02 m, 0.01 rad (not in the paper: a typical
                                        NDT accuracy)

Preset ``none`` adds no noise; its covariances carry a small positive floor (``VARIANCE_FLOOR``)
so a filter fed with them stays well-posed. Preset ``custom`` takes every standard deviation from
the ``noise_*`` parameters. The EKF's configured defaults are the ``paper`` values (it reads the
messages' covariances by default).

Covariances follow docs/interfaces.md: the planar entries carry the variances actually used, the
out-of-plane axes (z, roll, pitch; gyro x/y, accelerometer z) carry ``UNOBSERVED_VARIANCE``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

import numpy as np

from roboat_model import paper_noise
from roboat_model.errors import ConfigError, as_non_negative

VARIANCE_FLOOR = 1e-9
UNOBSERVED_VARIANCE = 1e6
PLANAR_IDX = (0, 1, 5)  # x, y, yaw in a ROS 6x6 (x y z roll pitch yaw) covariance


@dataclass(frozen=True)
class NoiseSpec:
    """Standard deviations (1 sigma) of every noise source."""

    odom_position_std_m: float
    odom_yaw_std_rad: float
    odom_linear_velocity_std_mps: float
    odom_yaw_rate_std_radps: float
    imu_yaw_rate_std_radps: float
    imu_accel_std_mps2: float
    actuation_force_std_n: float
    actuation_torque_std_nm: float

    def __post_init__(self) -> None:
        for f in fields(self):
            as_non_negative(getattr(self, f.name), f"noise.{f.name}")

    # Standard deviations as the arrays the core multiplies its standard normals with.
    @property
    def odom_std(self) -> np.ndarray:
        """x, y, psi, u, v, r."""
        p, y, lv, yr = (self.odom_position_std_m, self.odom_yaw_std_rad,
                        self.odom_linear_velocity_std_mps, self.odom_yaw_rate_std_radps)
        return np.array([p, p, y, lv, lv, yr])

    @property
    def imu_std(self) -> np.ndarray:
        """yaw rate, specific force x, y."""
        return np.array([self.imu_yaw_rate_std_radps, self.imu_accel_std_mps2, self.imu_accel_std_mps2])

    @property
    def actuation_std(self) -> np.ndarray:
        """X, Y, N."""
        return np.array([self.actuation_force_std_n, self.actuation_force_std_n, self.actuation_torque_std_nm])


def _paper(velocity_std: float, accel_std: float) -> NoiseSpec:
    return NoiseSpec(
        odom_position_std_m=paper_noise.NDT_POSITION_STD_M,
        odom_yaw_std_rad=paper_noise.NDT_YAW_STD_RAD,
        odom_linear_velocity_std_mps=velocity_std,
        odom_yaw_rate_std_radps=velocity_std,
        imu_yaw_rate_std_radps=velocity_std,
        imu_accel_std_mps2=accel_std,
        actuation_force_std_n=velocity_std,
        actuation_torque_std_nm=velocity_std,
    )


NOISE_PRESETS: dict[str, NoiseSpec] = {
    "paper": _paper(paper_noise.VELOCITY_STD, paper_noise.ACCEL_STD_MPS2),  # read as standard deviations
    "paper_covariance": _paper(paper_noise.VELOCITY_COVARIANCE_STD, paper_noise.ACCEL_COVARIANCE_STD_MPS2),
    "none": NoiseSpec(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
}


def noise_spec(preset: str, custom: Mapping[str, Any] | None = None) -> NoiseSpec:
    """The preset's spec; ``custom`` gives every field for preset ``custom``."""
    if preset in NOISE_PRESETS:
        return NOISE_PRESETS[preset]
    if preset != "custom":
        raise ConfigError("plant.noise_preset", f"must be one of {', '.join(NOISE_PRESETS)}, custom; got {preset!r}")
    custom = dict(custom or {})
    base = NOISE_PRESETS["paper"]
    unknown = sorted(set(custom) - {f.name for f in fields(NoiseSpec)})
    if unknown:
        raise ConfigError(f"noise.{unknown[0]}", "unknown noise field")
    return replace(base, **{k: float(v) for k, v in custom.items()})


def _variance(std: float) -> float:
    return max(std * std, VARIANCE_FLOOR)


def _cov6(planar_var: tuple[float, float, float]) -> list[float]:
    full = np.diag([UNOBSERVED_VARIANCE] * 6)
    for idx, var in zip(PLANAR_IDX, planar_var):
        full[idx, idx] = var
    return full.reshape(-1).tolist()


def odom_pose_covariance(spec: NoiseSpec) -> list[float]:
    p, y = _variance(spec.odom_position_std_m), _variance(spec.odom_yaw_std_rad)
    return _cov6((p, p, y))


def odom_twist_covariance(spec: NoiseSpec) -> list[float]:
    v, r = _variance(spec.odom_linear_velocity_std_mps), _variance(spec.odom_yaw_rate_std_radps)
    return _cov6((v, v, r))


def imu_angular_velocity_covariance(spec: NoiseSpec) -> list[float]:
    return np.diag([UNOBSERVED_VARIANCE, UNOBSERVED_VARIANCE, _variance(spec.imu_yaw_rate_std_radps)]).reshape(-1).tolist()


def imu_linear_acceleration_covariance(spec: NoiseSpec) -> list[float]:
    a = _variance(spec.imu_accel_std_mps2)
    return np.diag([a, a, UNOBSERVED_VARIANCE]).reshape(-1).tolist()
