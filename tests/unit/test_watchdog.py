"""The tracking watchdog that ends a run whose structure has left its reference."""

from __future__ import annotations

import math

import pytest

from roboat_bringup.team_plan import RunOptions, build_team_plan
from roboat_bringup.watchdog import TrackingWatchdog
from roboat_model.errors import ConfigError
from roboat_model.trajectory import TrajectoryBuilder

# at rest at (1, 2) for 2 s, then 4 m along x in 10 s
REFERENCE = TrajectoryBuilder((1.0, 2.0, 0.0)).hold(2.0).move(4.0, 0.0, 0.0, 10.0).build()


def test_a_pose_within_the_bound_passes_and_one_beyond_it_ends_the_run():
    dog = TrackingWatchdog(REFERENCE, max_position_error_m=0.5)
    assert dog.check(1.0, [1.0, 2.4, 0.3]) is None
    reason = dog.check(1.0, [1.0, 2.6, 0.0])
    assert reason is not None and "0.60 m" in reason and "t = 1.0 s" in reason and "--max-error 0.5" in reason


def test_the_error_is_measured_against_the_reference_at_the_poses_time():
    dog = TrackingWatchdog(REFERENCE, max_position_error_m=0.5)
    end = REFERENCE.sample(12.0).eta
    assert dog.position_error_m(12.0, end) == pytest.approx(0.0, abs=1e-9)
    assert dog.check(12.0, end) is None
    assert dog.check(0.0, end) is not None  # the same pose 4 m ahead of the start


def test_a_non_finite_pose_ends_the_run_even_with_the_bound_off():
    dog = TrackingWatchdog(REFERENCE, max_position_error_m=0.0)
    assert not dog.enabled
    assert dog.check(5.0, [100.0, 100.0, 0.0]) is None
    assert "not finite" in dog.check(5.0, [math.nan, 2.0, 0.0])


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_a_bad_bound_stops_the_plan(tmp_path, bad):
    with pytest.raises(ConfigError, match="max_error"):
        build_team_plan(RunOptions(max_position_error_m=bad), tmp_path)


def test_the_last_error_checked_is_kept_for_the_progress_line():
    dog = TrackingWatchdog(REFERENCE, max_position_error_m=0.0)
    assert dog.last_error_m is None
    dog.check(1.0, [1.0, 2.3, 0.0])
    assert dog.last_error_m == pytest.approx(0.3)
    dog.check(1.0, [math.nan, 2.0, 0.0])  # a non-finite pose leaves the last good figure
    assert dog.last_error_m == pytest.approx(0.3)


def test_after_an_identification_manoeuvre_the_reference_starts_later():
    """start_s: the reference's t = 0 on the run's clock (the team plan's mission start)."""
    dog = TrackingWatchdog(REFERENCE, max_position_error_m=0.5, start_s=15.4)
    end = REFERENCE.sample(12.0).eta
    assert dog.position_error_m(15.4 + 12.0, end) == pytest.approx(0.0, abs=1e-9)
    assert dog.check(10.0, REFERENCE.sample(0.0).eta) is None  # during the manoeuvre: the first pose
