"""metrics.json's counters of rejected input, watchdog trips and solver failures, from a synthetic
/diagnostics list shaped like the nodes' (plant per robot, EKF per sensor, leader's nmpc)."""

from __future__ import annotations

from roboat_bringup.run_counters import counter_metrics


def plant(t, robot, rejected, trips, **more):
    return (t, f"/sim/plant: r{robot} commands", {"accepted_count": "100", "rejected_count": str(rejected),
                                                 "watchdog_trips_count": str(trips), "command_age_s": "0.1", **more})


def ekf(t, robot, sensor, rejected):
    return (t, f"/r{robot}/ekf: {sensor}", {"rejected_count": str(rejected), "rejected_gated_count": "1",
                                            "age_s": "0.05"})


def nmpc(t, failures):
    return (t, "/r1/leader: nmpc", {"failures": str(failures), "solves": "300", "solve_ms": "12.5"})


def test_totals_are_each_statuss_last_count_summed_over_robots_and_sensors():
    diagnostics = [
        plant(1.0, 1, 0, 0), plant(1.0, 2, 4, 0), plant(1.0, 3, 0, 1),
        ekf(1.0, 1, "odometry", 2), ekf(1.0, 1, "imu", 5), ekf(1.0, 2, "imu", 1),
        nmpc(1.0, 1),
        # later reports: cumulative counts grow
        plant(2.0, 2, 9, 1), plant(2.0, 3, 0, 2), ekf(2.0, 1, "imu", 7), nmpc(2.0, 3),
        # an out-of-order older report never lowers a total
        plant(1.5, 2, 6, 0),
        # the followers' own rejected estimates: listed by status, not measurements
        (2.0, "/r2/follower: estimate", {"rejected_count": "3", "rejected_nan_count": "3"}),
        (2.0, "/sim/plant: clock", {"late_commands_count": "5", "sim_time_s": "20.0"}),
    ]
    m = counter_metrics(diagnostics)
    assert m["rejected_commands"] == 9
    assert m["watchdog_trips"] == 1 + 2
    assert m["rejected_measurements"] == 2 + 7 + 1
    assert m["solver_failures"] == 3
    assert m["rejected_by_status"] == {"/r1/ekf: imu": 7, "/r1/ekf: odometry": 2, "/r2/ekf: imu": 1,
                                       "/r2/follower: estimate": 3, "/sim/plant: r2 commands": 9}


def test_a_new_rejection_reason_adds_up_through_the_total_key():
    # a plant that counts a new reason apart still reports every rejection in rejected_count
    m = counter_metrics([plant(1.0, 2, 7, 0, rejected_foreign_publisher_count="5", rejected_non_finite_count="2")])
    assert m["rejected_commands"] == 7


def test_counts_nobody_reported_are_none_not_zero():
    m = counter_metrics([ekf(1.0, 1, "imu", 0)])  # --plant none: no plant, no leader statuses here
    assert m["rejected_commands"] is None and m["watchdog_trips"] is None and m["solver_failures"] is None
    assert m["rejected_measurements"] == 0 and m["rejected_by_status"] == {}
    assert counter_metrics([])["rejected_measurements"] is None


def test_text_values_are_not_counts():
    m = counter_metrics([(1.0, "/sim/plant: r1 commands", {"rejected_count": "nan", "watchdog_trips_count": ""})])
    assert m["rejected_commands"] is None and m["watchdog_trips"] is None
