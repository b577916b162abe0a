"""Acceptance: bad input. A pose jump is gated, a dropout is survived and reported, NaN/inf is
rejected and counted and never output, a long dropout (or a jump that persists) re-initialises."""

import math
from dataclasses import replace

import numpy as np
import pytest

from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.fusion import EkfFusion
from roboat_estimation.health import statuses
from roboat_estimation.measurements import InvalidMeasurement
from roboat_estimation.process_model import wrap
from roboat_sim.noise import noise_spec
from roboat_sim.sensor_models import ImuSample, OdomSample
from roboat_testbed.sensor_data import SimSpec, arrivals, simulate, to_measurement

SEC = 1_000_000_000
T = 100_000_000
# the harsher reading of the paper's noise: a dropout then visibly drifts on the IMU alone
NOISE = noise_spec("paper_covariance")


@pytest.fixture(scope="module")
def data():
    return simulate(SimSpec(duration_s=20.0, seed=41, noise=NOISE))


def lockstep(data):
    return [s for group in arrivals(data, T) for s in group]


def run(samples, config=None, report_at=()):
    """Feed as the node does (invalid messages rejected before the fusion); an item (sample,
    covariances) is a message carrying those covariances instead of NOISE's. Returns
    (fusion, estimates by stamp, {t: {concern: Status}} taken when the boundary t is published)."""
    fusion = EkfFusion(config or ekf_config({}))
    estimates, reports = {}, {}
    for item in samples:
        sample, covariances = item if isinstance(item, tuple) else (item, {})
        try:
            m = to_measurement(sample, NOISE, fusion.config, **covariances)
        except InvalidMeasurement as err:
            fusion.reject("imu" if isinstance(sample, ImuSample) else "odometry", str(err))
            continue
        for est in fusion.add(m, 0.0):
            estimates[est.stamp_ns] = est
            if est.stamp_ns in report_at:
                reports[est.stamp_ns] = {s.concern: s for s in statuses(fusion, est.stamp_ns)}
    return fusion, estimates, reports


def error(data, est):
    err = est.x - data.truth_state(est.stamp_ns)
    err[2] = wrap(float(err[2]))
    return err


def test_a_2_m_jump_in_the_odometry_pose_is_rejected_not_fused(data):
    jump_at = {10 * SEC, 15 * SEC, 15 * SEC + T, 15 * SEC + 2 * T}  # one sample, then three in a row

    def jumped(s):
        if isinstance(s, OdomSample) and s.t_ns in jump_at:
            return replace(s, pose=s.pose + np.array([2.0, 0.0, 0.0]))
        return s

    fusion, estimates, _ = run([jumped(s) for s in lockstep(data)])
    stats = fusion.sensors["odometry"]
    assert stats.outcomes[("odom_pose", "gated")] == 4
    assert stats.outcomes[("odom_twist", "fused")] == 200  # the twist of those messages still fuses
    assert stats.last_mahalanobis["odom_pose"] < 5.0  # back to normal afterwards
    for t in sorted(jump_at):
        assert abs(error(data, estimates[t])[0]) < 0.05  # not pulled towards the jump
    assert fusion.reinitialisations == 0


def test_a_2_s_odometry_dropout_is_survived_and_reported(data):
    start, end = 8 * SEC, 10 * SEC  # no odometry in (8, 10] s
    samples = [s for s in lockstep(data) if not (isinstance(s, OdomSample) and start < s.t_ns <= end)]
    probe = (7 * SEC + 5 * T, 9 * SEC, 10 * SEC - T, 11 * SEC)
    fusion, estimates, reports = run(samples, report_at=probe)
    assert sorted(estimates) == [k * T for k in range(201)]  # every boundary, on the IMU alone meanwhile
    worst = 0.0
    for t in range(start, end + 1, T):
        est = estimates[t]
        assert np.all(np.isfinite(est.x)) and np.all(np.isfinite(est.P))
        err = error(data, est)
        position_std = math.sqrt(est.P[0, 0] + est.P[1, 1])
        assert np.hypot(err[0], err[1]) < 4.0 * position_std  # the covariance tells the truth
        worst = max(worst, float(np.hypot(err[0], err[1])))
    assert worst < 0.15  # [m] close: 2 s of IMU dead reckoning
    assert max(abs(error(data, estimates[t])[3]) for t in range(start, end + 1, T)) < 0.15  # u [m/s]
    assert math.sqrt(estimates[end].P[0, 0]) > 3 * math.sqrt(estimates[start].P[0, 0])  # it knows it is drifting
    assert reports[7 * SEC + 5 * T]["odometry"].healthy
    assert not reports[9 * SEC]["odometry"].healthy
    assert "no odometry fused for" in reports[9 * SEC]["odometry"].message
    assert not reports[10 * SEC - T]["odometry"].healthy and reports[10 * SEC - T]["imu"].healthy
    assert reports[11 * SEC]["odometry"].healthy  # recovered
    assert np.hypot(*error(data, estimates[11 * SEC])[0:2]) < 0.03
    assert fusion.reinitialisations == 0  # 2 s < reinit_after_s


def test_a_long_dropout_reinitialises_from_the_next_fix(data):
    samples = [s for s in lockstep(data) if not (isinstance(s, OdomSample) and 5 * SEC < s.t_ns <= 12 * SEC)]
    fusion, estimates, _ = run(samples)
    assert fusion.reinitialisations == 1
    assert np.hypot(*error(data, estimates[12 * SEC])[0:2]) > 0.1  # 7 s on the IMU alone
    # The first fix back (12.1 s) is fused right after boundary 12.1 s closes (fusion rule 7).
    assert np.hypot(*error(data, estimates[12 * SEC + 2 * T])[0:2]) < 0.05
    assert fusion.sensors["odometry"].outcomes[("odom_pose", "init")] == 2


def test_a_persistent_jump_is_rejected_until_reinit_after_s_then_adopted(data):
    """An NDT that relocalised for good (a new map origin): gated for reinit_after_s, then followed."""
    shift = np.array([2.0, 0.0, 0.0])

    def moved(s):
        return replace(s, pose=s.pose + shift) if isinstance(s, OdomSample) and s.t_ns >= 6 * SEC else s

    fusion, estimates, _ = run([moved(s) for s in lockstep(data)], ekf_config({"reinit_after_s": 3.0}))
    assert fusion.reinitialisations == 1
    assert abs(error(data, estimates[8 * SEC])[0]) < 0.2  # still on the old frame while gated
    assert abs(error(data, estimates[12 * SEC])[0] - 2.0) < 0.05  # then on the new one


@pytest.mark.parametrize(
    "corrupt",
    [
        lambda s: replace(s, specific_force=np.array([[np.nan, 0.0]])) if isinstance(s, ImuSample) else s,
        lambda s: replace(s, yaw_rate=np.array([np.inf])) if isinstance(s, ImuSample) else s,
        lambda s: (s, {"yaw_rate_var": np.nan}) if isinstance(s, ImuSample) else s,
        lambda s: (s, {"accel_cov": -np.eye(2)}) if isinstance(s, ImuSample) else s,
        lambda s: replace(s, pose=np.array([[np.nan, 0.0, 0.0]])) if isinstance(s, OdomSample) else s,
        lambda s: replace(s, twist=np.array([[0.0, -np.inf, 0.0]])) if isinstance(s, OdomSample) else s,
        lambda s: (s, {"pose_cov": np.full((3, 3), np.nan)}) if isinstance(s, OdomSample) else s,
        lambda s: (s, {"twist_cov": np.zeros((3, 3))}) if isinstance(s, OdomSample) else s,
    ],
    ids=["imu-accel-nan", "imu-rate-inf", "imu-var-nan", "imu-cov-negative", "odom-pose-nan",
         "odom-twist-inf", "odom-cov-nan", "odom-cov-zero"],
)
def test_non_finite_values_and_bad_covariances_are_rejected_counted_and_never_output(data, corrupt):
    bad_stamps = set(range(4 * SEC, 6 * SEC, 7 * 20_000_000))  # every 7th IMU period for 2 s
    samples = [corrupt(s) if s.t_ns in bad_stamps else s for s in lockstep(data)]
    sensor = "imu" if corrupt(data.imu[0]) is not data.imu[0] else "odometry"
    expected = sum(1 for s in lockstep(data) if s.t_ns in bad_stamps and corrupt(s) is not s)
    fusion, estimates, _ = run(samples)
    assert fusion.sensors[sensor].invalid == expected > 0
    assert fusion.sensors[sensor].rejected == expected
    report = {s.concern: s for s in statuses(fusion, 20 * SEC)}
    assert report[sensor].value("rejected_invalid_count") == str(expected)
    for est in estimates.values():
        assert np.all(np.isfinite(est.x)) and np.all(np.isfinite(est.P))
    assert len(estimates) == 201
    assert np.hypot(*error(data, estimates[20 * SEC])[0:2]) < 0.03
    assert any(sensor == source for source, _ in fusion.drain_events())


def test_absurd_but_finite_values_are_gated_and_never_output(data):
    spikes = {5 * SEC + k * 20_000_000 for k in range(0, 50, 5)}

    def spike(s):
        if isinstance(s, ImuSample) and s.t_ns in spikes:
            return replace(s, specific_force=np.array([[1e200, -1e200]]), yaw_rate=np.array([1e300]))
        return s

    fusion, estimates, _ = run([spike(s) for s in lockstep(data)])
    assert fusion.sensors["imu"].outcomes[("imu", "gated")] == len(spikes)
    assert all(np.all(np.isfinite(e.x)) for e in estimates.values())
    assert np.hypot(*error(data, estimates[7 * SEC])[0:2]) < 0.03
