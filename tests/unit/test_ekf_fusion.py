"""The publishing rule of the EKF (lockstep determinism), late and out-of-order measurements."""

from dataclasses import replace

import numpy as np
import pytest

from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.fusion import EkfFusion
from roboat_estimation.health import statuses
from roboat_sim.sensor_models import ImuSample, OdomSample
from roboat_testbed.sensor_data import SimSpec, arrivals, feed, simulate, to_measurement

T = 100_000_000  # ns
SEC = 1_000_000_000


@pytest.fixture(scope="module")
def data():
    return simulate(SimSpec(duration_s=6.0, seed=31))


def lockstep(data, rng=None):
    return [s for group in arrivals(data, T, rng) for s in group]


def test_boundaries_are_stamped_k_T_and_wait_for_both_sensors(data):
    fusion = EkfFusion(ekf_config({}))
    newest = {"imu": -1, "odometry": -1}
    stamps = []
    for sample in lockstep(data):
        newest["imu" if isinstance(sample, ImuSample) else "odometry"] = sample.t_ns
        for est in fusion.add(to_measurement(sample, data.spec.noise, fusion.config), 0.0):
            assert min(newest.values()) >= est.stamp_ns  # both sensors had reached the boundary
            stamps.append(est.stamp_ns)
    assert stamps == [k * T for k in range(len(stamps))]
    assert len(stamps) == 61  # 0 .. 6 s
    assert fusion.stats.late_publishes == 0 and fusion.buffered == 0


def test_arrival_order_within_a_period_does_not_change_a_bit(data):
    reference = feed(EkfFusion(ekf_config({})), lockstep(data), data.spec.noise)
    shuffled = feed(EkfFusion(ekf_config({})), lockstep(data, np.random.default_rng(5)), data.spec.noise)
    assert [e.stamp_ns for e in shuffled] == [e.stamp_ns for e in reference]
    for a, b in zip(reference, shuffled):
        assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P)


def test_grace_closes_a_boundary_then_the_late_sample_is_reprocessed(data):
    samples = lockstep(data)
    late = next(s for s in samples if isinstance(s, OdomSample) and s.t_ns == 3 * SEC)
    held_back = [s for s in samples if s is not late]
    in_time = feed(EkfFusion(ekf_config({})), samples, data.spec.noise)

    fusion = EkfFusion(ekf_config({"sync_grace_s": 0.25}))
    out = []
    for sample in held_back:
        if sample.t_ns > 3 * SEC + 20_000_000:  # the plant would not go on; a lost-then-found sample
            break
        out += fusion.add(to_measurement(sample, data.spec.noise, fusion.config), wall_now_s=10.0)
    assert out[-1].stamp_ns == 3 * SEC - T  # boundary 3 s waits for the live odometry
    assert fusion.poll(wall_now_s=10.2) == []  # ... within the grace
    closed = fusion.poll(wall_now_s=10.3)
    assert [e.stamp_ns for e in closed] == [3 * SEC]
    assert fusion.stats.late_publishes == 1 and fusion.stats.late_publishes_by_sensor["odometry"] == 1
    assert not np.array_equal(closed[0].x, in_time[30].x)  # published without the odometry sample

    out = feed(fusion, [late], data.spec.noise, wall_now_s=10.3)  # it turns up after all: re-processed
    assert fusion.sensors["odometry"].reprocessed == 1
    rest = [s for s in held_back if s.t_ns > 3 * SEC + 20_000_000]
    out += feed(fusion, rest, data.spec.noise, wall_now_s=10.3)
    by_stamp = {e.stamp_ns: e for e in in_time}
    assert [e.stamp_ns for e in out] == [k * T for k in range(31, 61)]
    for est in out:  # identical to the run where the sample came in time
        assert np.array_equal(est.x, by_stamp[est.stamp_ns].x)
        assert np.array_equal(est.P, by_stamp[est.stamp_ns].P)


def test_a_timed_out_sensor_is_not_waited_for(data):
    samples = [s for s in lockstep(data) if not (isinstance(s, ImuSample) and s.t_ns > 2 * SEC)]
    fusion = EkfFusion(ekf_config({}))
    stamps = [e.stamp_ns for e in feed(fusion, samples, data.spec.noise)]
    assert stamps == [k * T for k in range(61)]  # every boundary, the IMU's stamp timeout decides
    assert fusion.stats.late_publishes == 0
    report = {s.concern: s for s in statuses(fusion, 6 * SEC)}
    assert not report["imu"].healthy and report["odometry"].healthy


def test_too_old_and_duplicate_measurements_are_rejected_and_counted(data):
    samples = lockstep(data)
    fusion = EkfFusion(ekf_config({"history_s": 1.0}))
    feed(fusion, [s for s in samples if s.t_ns <= 4 * SEC], data.spec.noise)
    before = fusion.ekf.x
    old = next(s for s in data.odom if s.t_ns == 2 * SEC)
    fusion.add(to_measurement(replace(old, t_ns=2 * SEC + 50_000_000), data.spec.noise, fusion.config), 0.0)
    dup = next(s for s in data.imu if s.t_ns == 4 * SEC)
    fusion.add(to_measurement(dup, data.spec.noise, fusion.config), 0.0)
    assert fusion.sensors["odometry"].too_old == 1
    assert fusion.sensors["imu"].duplicate == 1
    assert np.array_equal(fusion.ekf.x, before)
    report = {s.concern: s for s in statuses(fusion, 4 * SEC)}
    assert report["odometry"].value("rejected_too_old_count") == "1"
    assert report["imu"].value("rejected_duplicate_count") == "1"
    assert [reason for _, reason in fusion.drain_events()][0].startswith("stamp 2.050 s is older")


def test_nothing_is_published_before_the_first_odometry_fix(data):
    samples = [s for s in lockstep(data) if not (isinstance(s, OdomSample) and s.t_ns < 1 * SEC)]
    fusion = EkfFusion(ekf_config({}))
    early = feed(fusion, [s for s in samples if s.t_ns < SEC], data.spec.noise)
    assert early == []
    assert {s.concern: s for s in statuses(fusion, SEC)}["filter"].message == "waiting for the first odometry fix"
    rest = feed(fusion, [s for s in samples if s.t_ns >= SEC], data.spec.noise)
    assert rest[0].stamp_ns >= SEC and fusion.initialised
    assert fusion.reinitialisations == 0


def test_a_stall_skips_to_the_newest_boundaries():
    data = simulate(SimSpec(duration_s=12.0, seed=3))
    samples = [s for s in lockstep(data) if s.t_ns <= SEC or s.t_ns > 10 * SEC]
    fusion = EkfFusion(ekf_config({}))
    out = feed(fusion, samples, data.spec.noise)
    stamps = [e.stamp_ns for e in out]
    assert stamps[:11] == [k * T for k in range(11)]
    assert fusion.stats.skipped_boundaries > 0
    assert stamps[-1] == 12 * SEC
    assert len(stamps) < 11 + 25  # not 90 stale estimates in a burst


@pytest.mark.parametrize("odometry_first", [False, True])
def test_a_sensor_back_from_a_timeout_gives_the_same_estimates_in_either_arrival_order(data, odometry_first):
    gap = (2 * SEC, 3 * SEC)  # no odometry in (2, 3] s: it times out, then comes back at 3.1 s
    kept = [s for s in lockstep(data) if not (isinstance(s, OdomSample) and gap[0] < s.t_ns <= gap[1])]
    reference = feed(EkfFusion(ekf_config({})), kept, data.spec.noise)

    def order(s):  # the period's odometry sample before, or after, all its IMU samples
        return (-(-s.t_ns // T), 0 if isinstance(s, OdomSample) == odometry_first else 1)

    reordered = sorted(kept, key=order)  # sort is stable: each topic keeps its own order
    out = feed(EkfFusion(ekf_config({})), reordered, data.spec.noise)
    assert [e.stamp_ns for e in out] == [k * T for k in range(61)]
    for a, b in zip(reference, out):
        assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P), a.stamp_ns * 1e-9


def test_without_a_grace_a_boundary_waits_for_a_late_sample_and_publishes_what_it_would_have(data):
    import math

    samples = lockstep(data)
    late = next(s for s in samples if isinstance(s, OdomSample) and s.t_ns == 3 * SEC)
    in_time = feed(EkfFusion(ekf_config({})), samples, data.spec.noise)
    fusion = EkfFusion(ekf_config({}), grace_s=math.inf)  # lockstep
    out = []
    held_back = [s for s in samples if s is not late and s.t_ns <= 3 * SEC + 20_000_000]
    for sample in held_back:
        out += fusion.add(to_measurement(sample, data.spec.noise, fusion.config), wall_now_s=10.0)
    assert out[-1].stamp_ns == 3 * SEC - T and fusion.poll(wall_now_s=1e9) == []  # it waits, however long
    out = feed(fusion, [late], data.spec.noise, wall_now_s=1e9)
    assert [e.stamp_ns for e in out] == [3 * SEC]
    assert np.array_equal(out[0].x, in_time[30].x) and np.array_equal(out[0].P, in_time[30].P)
    assert fusion.stats.late_publishes == 0


def _out_of_phase(data, imu_ns: int, odom_ns: int) -> list:
    """The samples shifted off the control grid (a real IMU and LiDAR started at any instant), in
    the order of their stamps, as a realtime plant or driver sends them."""
    shifted = [replace(s, t_ns=s.t_ns + (imu_ns if isinstance(s, ImuSample) else odom_ns))
               for s in [*data.imu, *data.odom]]
    return sorted(shifted, key=lambda s: (s.t_ns, isinstance(s, OdomSample)))


PHASES_NS = {  # (IMU at 50 Hz, LiDAR at 10 Hz): the stamps' offset from the 0.1 s grid
    "after the grid": (14_300_000, 54_300_000),
    "just before it": (15_400_000, 95_400_000),
    "LiDAR just after it": (10_000_000, 10_000_000),
}


def _closer(t_k: int, offsets: tuple[int, int], margin: float) -> tuple[str, int]:
    """The sample whose arrival completes boundary t_k in realtime: of each sensor, its last sample
    stamped at or before t_k, or, when its next one is due within (1 - margin) of its interval
    after it (not told apart from jitter), that next one; the latest of them (odometry after the
    IMU at equal stamps, as the samples are sorted)."""
    due = []
    for sensor, offset, interval in (("imu", offsets[0], 20_000_000), ("odometry", offsets[1], T)):
        last = t_k - interval + offset
        due.append((last if last + margin * interval > t_k else last + interval, sensor == "odometry", sensor))
    stamp, _, sensor = max(due)
    return sensor, stamp


@pytest.mark.parametrize("phase", PHASES_NS)
@pytest.mark.parametrize("grace_s", [0.25, float("inf")], ids=["realtime", "lockstep"])
def test_realtime_does_not_wait_for_samples_out_of_phase_with_the_grid(data, grace_s, phase):
    from roboat_estimation.fusion import PHASE_MARGIN

    offsets = PHASES_NS[phase]
    fusion = EkfFusion(ekf_config({}), grace_s=grace_s)
    closed_by = {}  # boundary -> (sensor, stamp) of the sample whose arrival closed it
    for sample in _out_of_phase(data, *offsets):
        for est in fusion.add(to_measurement(sample, data.spec.noise, fusion.config), 0.0):
            closed_by[est.stamp_ns] = ("imu" if isinstance(sample, ImuSample) else "odometry", sample.t_ns)
    steady = {t: by for t, by in closed_by.items() if SEC <= t <= 5 * SEC}  # once the intervals are known
    assert len(steady) == 41
    if grace_s == 0.25:  # as soon as nothing more is due by t_k
        assert all(by == _closer(t, offsets, PHASE_MARGIN) for t, by in steady.items())
        assert fusion.sensors["odometry"].reprocessed == 0 and fusion.sensors["imu"].reprocessed == 0
    else:  # lockstep's rule: every live sensor past t_k, the LiDAR last
        assert all(by == ("odometry", t + offsets[1]) for t, by in steady.items())
    assert fusion.stats.late_publishes == 0
