"""EKF parameters: defaults matched to the plant's paper preset, the YAML, validation, measurements."""

import math
import re

import numpy as np
import pytest

from roboat_model.errors import ConfigError
from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.measurements import InvalidMeasurement, imu_measurement, odometry_measurement



def test_defaults_are_the_paper_noise_preset():
    cfg = ekf_config({})
    # The paper's N(0, 0.1 I3) and N(0, 0.03 I3) read as covariances.
    assert cfg.odom_linear_velocity_std_mps == pytest.approx(0.1)
    assert cfg.odom_yaw_rate_std_radps == pytest.approx(0.1)
    assert cfg.imu_yaw_rate_std_radps == pytest.approx(0.1)
    assert cfg.imu_accel_std_mps2 == pytest.approx(0.03)
    assert (cfg.odom_position_std_m, cfg.odom_yaw_std_rad) == (0.02, 0.01)
    assert cfg.period_ns == 100_000_000
    assert cfg.covariance_source == "message" and cfg.sensor_qos == "reliable"


@pytest.mark.parametrize(
    "values, field",
    [
        ({"odom_timeout_s": 0.1}, "ekf.odom_timeout_s"),  # not longer than the control period
        ({"imu_timeout_s": 0.05}, "ekf.imu_timeout_s"),
        ({"reinit_after_s": 0.2}, "ekf.reinit_after_s"),
        ({"covariance_source": "driver"}, "ekf.covariance_source"),
        ({"sensor_qos": "fast"}, "ekf.sensor_qos"),
        ({"imu_gate": -1.0}, "ekf.imu_gate"),
        ({"jerk_psd_linear": float("nan")}, "ekf.jerk_psd_linear"),
        ({"no_such_parameter": 1}, "ekf.no_such_parameter"),
    ],
)
def test_bad_values_raise_a_config_error_naming_the_field(values, field):
    with pytest.raises(ConfigError) as err:
        ekf_config(values)
    assert err.value.field == field
    assert "\n" not in str(err.value)


CFG = ekf_config({})
POSE_COV = np.diag([4e-4, 4e-4, 1e-4])
TWIST_COV = np.eye(3) * 0.1


@pytest.mark.parametrize(
    "eta, nu, pose_cov, twist_cov, reason",
    [
        ([np.nan, 0, 0], [0, 0, 0], POSE_COV, TWIST_COV, "pose: not finite"),
        ([0, 0, 0], [0, np.inf, 0], POSE_COV, TWIST_COV, "twist: not finite"),
        ([0, 0, 0], [0, 0, 0], np.diag([np.nan, 1, 1]), TWIST_COV, "pose covariance: not finite"),
        ([0, 0, 0], [0, 0, 0], np.diag([-4e-4, 4e-4, 1e-4]), TWIST_COV, "not positive definite"),
        ([0, 0, 0], [0, 0, 0], np.zeros((3, 3)), TWIST_COV, "covariance_source: config"),
        ([0, 0, 0], [0, 0, 0], POSE_COV + np.array([[0, 1e-4, 0], [0, 0, 0], [0, 0, 0]]), TWIST_COV,
         "not symmetric"),
        ([0, 0, 0], [0, 0, 0], POSE_COV, np.diag([0.1, 0.1, -1.0]), "twist covariance: not positive definite"),
    ],
)
def test_invalid_odometry_is_rejected_with_a_reason(eta, nu, pose_cov, twist_cov, reason):
    with pytest.raises(InvalidMeasurement, match=re.escape(reason)):
        odometry_measurement(0, np.array(eta, float), np.array(nu, float), pose_cov, twist_cov, CFG)


@pytest.mark.parametrize(
    "rate, accel, rate_var, accel_cov",
    [
        (np.nan, [0, 0], 0.1, np.eye(2) * 0.03),
        (0.0, [0, -np.inf], 0.1, np.eye(2) * 0.03),
        (0.0, [0, 0], np.nan, np.eye(2) * 0.03),
        (0.0, [0, 0], -0.1, np.eye(2) * 0.03),
        (0.0, [0, 0], 0.1, np.zeros((2, 2))),
    ],
)
def test_invalid_imu_is_rejected(rate, accel, rate_var, accel_cov):
    with pytest.raises(InvalidMeasurement):
        imu_measurement(0, rate, np.array(accel, float), rate_var, accel_cov, CFG)


def test_config_covariances_replace_bogus_message_covariances():
    cfg = ekf_config({"covariance_source": "config", "imu_accel_std_mps2": 0.5})
    m = imu_measurement(5, 0.1, np.array([0.2, 0.3]), -1.0, np.zeros((2, 2)), cfg)
    np.testing.assert_allclose(np.diag(m.blocks[0].cov), [cfg.imu_yaw_rate_std_radps**2, 0.25, 0.25])
    with pytest.raises(InvalidMeasurement):  # values are still checked
        imu_measurement(5, math.nan, np.array([0.2, 0.3]), -1.0, np.zeros((2, 2)), cfg)


def test_odometry_twist_is_optional():
    cfg = ekf_config({"use_odom_twist": False})
    m = odometry_measurement(0, np.zeros(3), np.full(3, np.nan), POSE_COV, np.full((3, 3), np.nan), cfg)
    assert [b.kind for b in m.blocks] == ["odom_pose"]


def test_stamps_must_be_integer_nanoseconds():
    with pytest.raises(InvalidMeasurement, match="stamp"):
        imu_measurement(0.5, 0.0, np.zeros(2), 0.1, np.eye(2) * 0.03, CFG)
