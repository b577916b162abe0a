"""Acceptance: consistency (NEES) and accuracy (RMS) on simulated data with known truth.

Scenario (``roboat_testbed.sensor_data``): the series3 structure maneuvering (surge 0.3-0.8 m/s,
sway, turning at up to ~0.3 rad/s) under a wrench held per control period, the sensors on R2 at
0.9 m from the centre of mass (so its own velocity differs from the structure's by r x offset),
the plant's paper noise, IMU 50 Hz, odometry 10 Hz, the EKF's default configuration.
"""

import numpy as np
import pytest
from scipy.stats import chi2

from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.fusion import EkfFusion
from roboat_estimation.process_model import wrap
from roboat_sim.noise import noise_spec
from roboat_testbed.sensor_data import SimSpec, arrivals, feed, simulate

SEED = 20260101
RUNS = 6
DURATION_S = 30.0
BURN_IN_NS = 5_000_000_000
SPACING = 10  # boundaries between NEES samples (1 s)
PAPER_NOISE = noise_spec("paper")  # SimSpec's default noise


@pytest.fixture(scope="module")
def runs():
    """(truth, estimates) of RUNS independent noise realisations and maneuvers."""
    config = ekf_config({})
    out = []
    for k in range(RUNS):
        data = simulate(SimSpec(duration_s=DURATION_S, seed=SEED + k))
        samples = [s for group in arrivals(data, config.period_ns) for s in group]
        out.append((data, feed(EkfFusion(config), samples, data.spec.noise)))
    return out


def errors(data, estimates, spacing=1):
    """(error, covariance) at every ``spacing``-th boundary after the burn-in."""
    for est in estimates:
        if est.stamp_ns < BURN_IN_NS or (est.stamp_ns // 100_000_000) % spacing:
            continue
        err = est.x - data.truth_state(est.stamp_ns)
        err[2] = wrap(float(err[2]))
        yield err, est.P


def mean_nees(runs, idx):
    values = [err[idx] @ np.linalg.solve(P[np.ix_(idx, idx)], err[idx])
              for data, estimates in runs for err, P in errors(data, estimates, SPACING)]
    return float(np.mean(values)), len(values)


def test_time_averaged_nees_is_within_the_95_percent_chi_square_bounds(runs):
    """NEES eps = e^T P^-1 e of pose and velocity (x, y, psi, u, v, r; n = 6).

    Samples are taken 1 s apart: the NEES sequence decorrelates within ~0.5 s (integrated
    autocorrelation time, measured on this scenario), so the K samples of all runs are close to
    independent and K * mean(eps) ~ chi2(K n). Pose and velocity are tested two-sided: these are
    the states the model describes exactly (kinematics). The accelerations are tested one-sided:
    the true acceleration steps once per control period with the commanded wrench, which the
    white-jerk model spreads out as diffusion, so their covariance is tuned slightly conservative
    (NEES per dof ~0.8-1.0); what must not happen is that the filter is over-confident about them.
    """
    idx = [0, 1, 2, 3, 4, 5]
    mean, k = mean_nees(runs, idx)
    lo, hi = chi2.ppf([0.025, 0.975], k * len(idx)) / k
    assert k >= 150
    assert lo <= mean <= hi, f"pose+velocity NEES {mean:.2f} outside [{lo:.2f}, {hi:.2f}] (K = {k})"

    acc = [6, 7, 8]
    mean_acc, k = mean_nees(runs, acc)
    hi_acc = chi2.ppf(0.975, k * len(acc)) / k
    assert mean_acc <= hi_acc, f"acceleration NEES {mean_acc:.2f} above {hi_acc:.2f}: over-confident"
    assert mean_acc >= 0.5 * len(acc), f"acceleration NEES {mean_acc:.2f}: uselessly pessimistic"


def test_rms_errors_of_velocity_and_acceleration_are_at_most_half_the_raw_noise(runs):
    errs = np.array([err for data, estimates in runs for err, _ in errors(data, estimates)])
    rms = np.sqrt(np.mean(errs**2, axis=0))
    velocity_noise = PAPER_NOISE.odom_linear_velocity_std_mps  # 0.1, also the gyro's
    accel_noise = PAPER_NOISE.imu_accel_std_mps2  # 0.03
    assert np.all(rms[3:6] <= 0.5 * velocity_noise), f"RMS u, v, r = {rms[3:6]}"
    assert np.all(rms[6:8] <= 0.5 * accel_noise), f"RMS u_dot, v_dot = {rms[6:8]}"
    # The pose is the NDT's, filtered: not worse than the raw 0.02 m / 0.01 rad.
    assert np.all(rms[0:2] <= PAPER_NOISE.odom_position_std_m) and rms[2] <= PAPER_NOISE.odom_yaw_std_rad


def test_the_scenario_really_maneuvers(runs):
    """Guards the two tests above against a scenario too gentle to mean anything."""
    data, _ = runs[0]
    assert np.max(np.abs(data.nu[:, 2])) > 0.2  # turning [rad/s]
    assert np.max(np.abs(data.nu[:, 1])) > 0.15  # the module's own sway: r x offset and the sway force
    assert np.ptp(data.nu_dot[:, 0]) > 0.3  # surge acceleration changes [m/s^2]
    assert np.linalg.norm(data.offset) == pytest.approx(0.9)


def test_without_the_odometry_twist_velocity_comes_from_pose_and_imu():
    """A driver that serves no twist: u, v, r are then observed only through the pose and the IMU."""
    config = ekf_config({"use_odom_twist": False})
    data = simulate(SimSpec(duration_s=20.0, seed=SEED + 100))
    samples = [s for group in arrivals(data, config.period_ns) for s in group]
    estimates = feed(EkfFusion(config), samples, data.spec.noise)
    errs = np.array([err for err, _ in errors(data, estimates)])
    rms = np.sqrt(np.mean(errs**2, axis=0))
    assert np.all(rms[3:6] <= 0.5 * PAPER_NOISE.odom_linear_velocity_std_mps), f"RMS u, v, r = {rms[3:6]}"
    assert np.all(rms[6:8] <= 0.5 * PAPER_NOISE.imu_accel_std_mps2), f"RMS u_dot, v_dot = {rms[6:8]}"
