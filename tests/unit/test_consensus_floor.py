"""The consensus floor: the consensus errors of an ideal run (roboat_bringup.consensus_floor)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roboat_bringup.consensus_floor import FLOOR_KEYS, floor_metrics, ideal_run, ideal_wrenches, leader_remainder
from roboat_bringup.metrics import PHASES, per_period_errors
from roboat_bringup.team_plan import team_facts
from roboat_follower.consensus import follower_structure_model, structure_wrench_estimate
from roboat_follower.stability import plant_structure_model
from roboat_model.kinematics import local_velocity, local_velocity_rate
from roboat_model.layout import parse_layout
from roboat_model.structure import structure_wrench
from roboat_model.trajectory import TrajectoryBuilder
from roboat_model.vessel import coriolis_matrix, damping_matrix, mass_matrix

PERIOD_S = 0.1


def follower_values(layout, module, **overrides):
    """The follower parameters the orchestrator derives from a layout (Assumption 1)."""
    return team_facts(layout, module) | overrides


def straight_run():
    """2 s at rest, 10 m forward at 0.4 m/s with 3 s ramps (28 s at speed), 2 s at rest."""
    return TrajectoryBuilder((0.0, 0.0, 0.0)).hold(2.0).path((("line", 12.4, 0.0),), speed=0.4, ramp_s=3.0) \
        .hold(2.0).build()


def periods(ref):
    return np.round(np.arange(0.0, ref.duration_s, PERIOD_S), 6)


def ideal_errors(ref, layout, module, **overrides):
    """(t, force error, torque error) per period of the ideal run, as metrics computes a run's."""
    plant = plant_structure_model(module, layout, "paper")
    run = ideal_run(ref, periods(ref), layout, module, follower_values(layout, module, **overrides), plant)
    return per_period_errors(run, t_from=float("-inf"))


def test_the_leader_supplies_exactly_the_rest_of_the_wrench(rng):
    offsets = rng.normal(size=(5, 2))
    wrenches = rng.normal(size=(5, 3))
    tau = structure_wrench(offsets, wrenches)
    lead = leader_remainder(tau, offsets[0], offsets[1:], wrenches[1:])
    np.testing.assert_allclose(lead, wrenches[0], atol=1e-12)


def test_an_ideal_run_sums_to_the_wrench_the_reference_needs(module):
    layout = parse_layout("series3")
    ref = TrajectoryBuilder((0.0, 0.0, 0.0)).hold(1.0).path(
        (("line", 3.0, 0.0), ("arc", 2.0, math.pi / 2)), speed=0.4, ramp_s=3.0).build()
    plant = plant_structure_model(module, layout, "paper")
    times = periods(ref)
    run = ideal_wrenches(ref, times, layout, module, follower_values(layout, module), plant)
    _, nu, nu_dot = ref.sample_many(times)
    offsets = layout.offsets(module)
    for k in (0, 25, 50, 80, len(times) - 1):
        modules = np.array([run[robot][1][k] for robot in range(1, 4)])
        tau_r = mass_matrix(plant) @ nu_dot[k] + (coriolis_matrix(plant, nu[k]) + damping_matrix(plant)) @ nu[k]
        np.testing.assert_allclose(structure_wrench(offsets, modules), tau_r, atol=1e-9)


def test_the_law_agrees_at_cruise_and_lags_in_the_ramps(module):
    layout = parse_layout("parallel3")
    ref = straight_run()
    t, force, _ = ideal_errors(ref, layout, module)
    cruise = (t > 12.0) & (t < 30.0)  # 7 s and more after the ramp up, before the ramp down
    assert force[cruise].max() < 1e-3  # exact sensing: the paper's law converges to the leader
    ramp_up = (t > 2.0) & (t < 5.0)
    assert force[ramp_up].max() > 0.2  # its 1 s common mode lags the wrench the ramp needs
    _, deadbeat, _ = ideal_errors(ref, layout, module, law="fixed_gain", share_gain=1.0)
    assert deadbeat[ramp_up].max() < 0.5 * force[ramp_up].max()  # the faster law lags less


def test_in_a_steady_turn_each_follower_answers_its_own_local_motion(module):
    layout = parse_layout("series3")
    ref = TrajectoryBuilder((0.0, 0.0, 0.0)).path(
        (("line", 1.0, 0.0), ("arc", 3.0, 1.6 * math.pi), ("line", 1.0, 0.0)), speed=0.3, ramp_s=2.0).build()
    plant = plant_structure_model(module, layout, "paper")
    times = periods(ref)
    run = ideal_wrenches(ref, times, layout, module, follower_values(layout, module), plant)
    k = int(np.searchsorted(times, ref.duration_s / 2))  # mid-arc: constant speed and yaw rate for > 10 s
    _, nu, nu_dot = ref.sample_many(times[k:k + 1])
    believed = follower_structure_model(module, layout.dims(module), "paper_corrected", 1.0)
    offsets = layout.offsets(module)
    for robot in (2, 3):
        s_i = structure_wrench_estimate(believed, local_velocity(nu[0], offsets[robot - 1]),
                                        local_velocity_rate(nu_dot[0], offsets[robot - 1]))
        np.testing.assert_allclose(run[robot][1][k], s_i / layout.robots, atol=1e-4)  # the law's fixed point
    # omega x r_i: the followers, 0.9 m ahead and astern, push sideways differently; so the floor
    # of a turn is not zero even with exact sensing
    assert abs(run[2][1][k][1] - run[3][1][k][1]) > 0.1
    _, force, _ = ideal_errors(ref, layout, module)
    assert force[k] > 0.05
    floor = floor_metrics(ideal_run(ref, times, layout, module, follower_values(layout, module), plant), ref)
    assert floor["consensus_force_rel_error_floor_by_phase"]["turning"] > 0.05


def test_the_floor_is_the_median_of_the_ideal_run_like_a_runs_own(module):
    layout = parse_layout("parallel3")
    ref = straight_run()
    plant = plant_structure_model(module, layout, "paper")
    times = periods(ref)
    floor = floor_metrics(ideal_run(ref, times, layout, module, follower_values(layout, module), plant), ref)
    t, force, torque = ideal_errors(ref, layout, module)
    assert floor["consensus_force_rel_error_floor"] == pytest.approx(float(np.median(force[t >= 10.0])))
    assert floor["consensus_torque_rel_error_floor"] == pytest.approx(float(np.median(torque[t >= 10.0])))
    assert floor["consensus_force_rel_error_floor"] < 0.05  # mostly cruise: converged
    assert floor["consensus_force_rel_error_floor_by_phase"]["cruise"] < 1e-3


def test_no_floor_without_the_law_a_reference_followers_or_periods(module):
    layout = parse_layout("parallel3")
    ref = straight_run()
    plant = plant_structure_model(module, layout, "paper")
    times = periods(ref)
    values = follower_values(layout, module)
    assert ideal_run(ref, times, layout, module, follower_values(layout, module, baseline="oracle"), plant) is None
    assert ideal_run(None, times, layout, module, values, plant) is None
    single = parse_layout("1x1")
    assert ideal_run(ref, times, single, module, follower_values(single, module), plant) is None
    nothing = {FLOOR_KEYS[0]: None, FLOOR_KEYS[1]: None, FLOOR_KEYS[2]: {p: None for p in PHASES}}
    assert floor_metrics(None, ref) == nothing
    early = ideal_run(ref, times[times < 5.0], layout, module, values, plant)
    assert floor_metrics(early, ref)[FLOOR_KEYS[0]] is None  # nothing at t >= 10 s to compare


def test_a_report_of_a_run_whose_follower_parameters_this_version_does_not_know_has_no_floor(module):
    from roboat_bringup.report import _ideal_run
    from roboat_bringup.run_data import RunData

    layout = parse_layout("parallel3")
    ref = straight_run()
    times = periods(ref)
    wrench = {robot: (times, np.zeros((times.size, 3))) for robot in (1, 2, 3)}
    data = RunData(times, np.zeros((times.size, 3)), np.zeros((times.size, 3)), times,
                   np.zeros((times.size, 3, 3)), wrench, {}, ref, 0, {}, [])
    manifest = {"module_params": module.as_dict(), "layout": {"rows": layout.to_text()},
                "parameters": {"plant": {"structure_model": "paper"}, "follower": follower_values(layout, module)}}
    assert _ideal_run(manifest, data) is not None
    manifest["parameters"]["follower"]["retired_parameter"] = 1.0
    assert _ideal_run(manifest, data) is None  # the rest of the report is still made
