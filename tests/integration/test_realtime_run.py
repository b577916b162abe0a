"""A realtime run of our plant over real topics: its figures are on the run's own (wall-clock) time
base, and the plant counts the deadlines the team kept."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader

from teamkit import assert_clean_exit, run_team
from roboat_bringup.run_data import read_run

DURATION_S = 8.0
PERIOD_S = 0.1
ROBOTS = 3


def test_a_realtime_run_is_measured_on_its_own_clock_and_counts_its_deadlines(tmp_path):
    run = run_team(tmp_path / "run", scenario="parallel3", seed=1, mode="realtime", duration_s=DURATION_S)
    assert_clean_exit(run.summary)
    m = run.metrics
    assert m["mode"] == "realtime" and m["messages_dropped"] == 0
    # the simulated span is the wall-clock span: stamps are the wall clock's
    assert abs(m["duration_s"] - DURATION_S) < 1.0
    assert 0.7 < m["rtf"] < 1.3 and m["wall_s"] > 0.7 * DURATION_S
    data = read_run(run.run_dir)
    assert data.truth_t[0] > 1e9  # epoch seconds, not a simulated clock from zero
    assert abs(float(data.reference.t[0]) - data.truth_t[0]) < 2.0  # the reference starts with the run
    # every robot commanded at about the control rate, and the counts are consistent
    periods = DURATION_S / PERIOD_S
    assert m["commands_received"] >= 0.8 * ROBOTS * periods
    # the team keeps its deadlines: the EKF closes a boundary without waiting for a LiDAR out of
    # phase with the grid (when it waited, every command came a period late: 597 of 597)
    assert 0 <= m["late_commands"] <= 0.1 * m["commands_received"]
    assert 0 <= m["missed_periods"] <= 0.1 * periods
    assert m["lockstep_timeouts"] == 0
    # the tracking figure is the bag's truth against the reference the leader used, on one clock
    ref = data.reference
    x_ref = np.interp(data.truth_t, ref.t, ref.eta[:, 0])
    y_ref = np.interp(data.truth_t, ref.t, ref.eta[:, 1])
    inside = (data.truth_t >= ref.t[0]) & (data.truth_t <= ref.t[-1])
    error = np.hypot(data.truth_eta[inside, 0] - x_ref[inside], data.truth_eta[inside, 1] - y_ref[inside])
    assert abs(float(np.sqrt(np.mean(error**2))) - m["position_rms_m"]) < 0.02
    assert m["position_rms_m"] < 0.5  # the team tracked: not a comparison of unrelated clocks
    # the bag's publish time is the sender's source timestamp, its log time the reception: on one
    # machine the reception follows within a transport's latency (read with the mcap library)
    with open(next((run.run_dir / "bag").glob("*.mcap")), "rb") as fh:
        latency_s = np.array([(msg.log_time - msg.publish_time) * 1e-9
                              for _s, _c, msg in make_reader(fh).iter_messages(topics=["/r2/thrusters/command"])])
    assert len(latency_s) >= 0.8 * periods and (latency_s >= 0).all()
    assert (latency_s > 0).mean() > 0.9 and np.median(latency_s) < 0.05
