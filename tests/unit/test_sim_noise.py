"""roboat_sim.noise: the presets (the paper's N(0, Sigma) read as covariances) and the covariances
the sensor messages carry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roboat_model.errors import ConfigError

from roboat_sim import noise
from roboat_sim.noise import NOISE_PRESETS, noise_spec


@pytest.mark.parametrize("preset, to_sigma", [("paper", lambda s: s), ("paper_covariance", math.sqrt)])
def test_the_paper_presets_read_the_second_argument_as_sigma_or_covariance(preset, to_sigma):
    paper = NOISE_PRESETS[preset]
    assert paper.odom_linear_velocity_std_mps == pytest.approx(to_sigma(0.1))
    assert paper.odom_yaw_rate_std_radps == pytest.approx(to_sigma(0.1))
    assert paper.imu_yaw_rate_std_radps == pytest.approx(to_sigma(0.1))
    assert paper.imu_accel_std_mps2 == pytest.approx(to_sigma(0.03))
    assert paper.actuation_force_std_n == pytest.approx(to_sigma(0.1))
    assert paper.actuation_torque_std_nm == pytest.approx(to_sigma(0.1))
    assert (paper.odom_position_std_m, paper.odom_yaw_std_rad) == (0.02, 0.01)
    assert "STANDARD DEVIATION" in noise.__doc__ and "COVARIANCE" in noise.__doc__


def test_covariances_carry_the_variances_used_and_unobserved_axes_1e6():
    paper = NOISE_PRESETS["paper_covariance"]  # variances 0.1 and 0.03: easy to read below
    pose = np.array(noise.odom_pose_covariance(paper)).reshape(6, 6)
    twist = np.array(noise.odom_twist_covariance(paper)).reshape(6, 6)
    assert np.diag(pose).tolist() == pytest.approx([4e-4, 4e-4, 1e6, 1e6, 1e6, 1e-4])
    assert np.diag(twist).tolist() == pytest.approx([0.1, 0.1, 1e6, 1e6, 1e6, 0.1])
    assert np.count_nonzero(pose - np.diag(np.diag(pose))) == 0
    gyro = np.array(noise.imu_angular_velocity_covariance(paper)).reshape(3, 3)
    accel = np.array(noise.imu_linear_acceleration_covariance(paper)).reshape(3, 3)
    assert np.diag(gyro).tolist() == pytest.approx([1e6, 1e6, 0.1])
    assert np.diag(accel).tolist() == pytest.approx([0.03, 0.03, 1e6])


def test_preset_none_keeps_a_positive_floor_so_filters_stay_well_posed():
    none = NOISE_PRESETS["none"]
    assert np.all(none.odom_std == 0.0) and np.all(none.imu_std == 0.0) and np.all(none.actuation_std == 0.0)
    pose = np.array(noise.odom_pose_covariance(none)).reshape(6, 6)
    assert pose[0, 0] == noise.VARIANCE_FLOOR > 0.0
    assert np.array(noise.imu_linear_acceleration_covariance(none))[0] == noise.VARIANCE_FLOOR


def test_custom_overrides_fields_and_rejects_bad_ones():
    spec = noise_spec("custom", {"imu_accel_std_mps2": 0.5})
    assert spec.imu_accel_std_mps2 == 0.5
    assert spec.odom_position_std_m == NOISE_PRESETS["paper"].odom_position_std_m
    with pytest.raises(ConfigError, match=r"^noise\.imu_accel_std_mps2: must be >= 0"):
        noise_spec("custom", {"imu_accel_std_mps2": -1.0})
    with pytest.raises(ConfigError, match=r"^noise\.gps_std_m: unknown"):
        noise_spec("custom", {"gps_std_m": 1.0})
    assert math.isclose(noise_spec("paper").imu_std[1], 0.03)
