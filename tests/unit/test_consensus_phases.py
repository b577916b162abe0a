"""The consensus error per phase of the reference (roboat_bringup.metrics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roboat_bringup.metrics import PHASES, consensus_errors, reference_phases
from roboat_bringup.scenarios import get_scenario
from roboat_model.trajectory import TrajectoryBuilder


def _lap():
    """0-2 s hold, a ramped straight run with a left turn in the middle, 2 s hold."""
    pieces = (("line", 4.0, 0.0), ("arc", 2.0, math.pi / 2), ("line", 4.0, 0.0))
    return TrajectoryBuilder((0.0, 0.0, 0.0)).hold(2.0).path(pieces, speed=0.5, ramp_s=3.0).hold(2.0).build()


def test_phases_follow_the_reference():
    ref = _lap()
    t = np.arange(0.0, ref.duration_s, 0.1)
    phase = reference_phases(t, ref)
    _, nu, _ = ref.sample_many(t)
    assert set(phase) == set(PHASES)
    assert (phase[t < 2.0] == "transition").all()  # at rest
    assert (phase[(t > 2.2) & (t < 4.8)] == "transition").all()  # the speed ramp
    assert (phase[np.abs(nu[:, 2]) > 0.2] == "turning").all()  # the arc: 0.5 m/s / 2 m
    assert (phase[(t > 5.5) & (t < 6.5)] == "cruise").all()  # the first straight at 0.5 m/s
    assert (phase[t > ref.duration_s - 1.0] == "transition").all()


def test_errors_by_phase_separate_what_the_overall_median_mixes():
    ref = _lap()
    t = np.round(np.arange(0.0, ref.duration_s, 0.1), 1)
    lead = np.tile([2.0, 0.0, 0.5], (len(t), 1))
    phase = reference_phases(t, ref)
    follower = lead.copy()
    follower[phase == "turning", 1] = 1.5  # off by 1.5 N sideways in the turn only
    follower[phase == "transition", 0] = 1.7  # 0.3 N short in ramps and holds
    wrench = {1: (t, lead), 2: (t, follower)}
    by_phase = consensus_errors(wrench, t_from=0.0, ref=ref)
    errors = by_phase["consensus_force_rel_error_by_phase"]
    assert errors["cruise"] == pytest.approx(0.0)
    assert errors["turning"] == pytest.approx(1.5 / 3.0)
    assert errors["transition"] == pytest.approx(0.3 / 3.0)
    assert by_phase["consensus_torque_rel_error_by_phase"]["turning"] == pytest.approx(0.0)
    share = by_phase["consensus_phase_share"]
    assert sum(share.values()) == pytest.approx(1.0)
    for p in PHASES:
        assert share[p] == pytest.approx(np.mean(phase == p))
    # the overall median is whichever phase holds the middle sample
    overall = consensus_errors(wrench, t_from=0.0)["consensus_force_rel_error"]
    assert any(overall == pytest.approx(errors[p]) for p in PHASES)


def test_without_followers_every_phase_is_none():
    ref = _lap()
    t = np.arange(0.0, 5.0, 0.1)
    out = consensus_errors({1: (t, np.zeros((len(t), 3)))}, ref=ref)
    assert all(v is None for v in out["consensus_force_rel_error_by_phase"].values())


def test_the_pool_scenario_has_steady_legs_and_a_turn():
    ref = get_scenario("parallel3").trajectory()
    t = np.arange(10.0, ref.duration_s, 0.1)
    share = {p: float(np.mean(reference_phases(t, ref) == p)) for p in PHASES}
    assert share["cruise"] > 0.4 and share["turning"] > 0.15

