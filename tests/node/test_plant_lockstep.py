"""The plant over real topics in lockstep: physics, sensors at the modules' offsets, determinism,
bad commands and the watchdog (issue 3's acceptance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roboat_model import kinematics
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params
from roboat_runtime.ros.convert import pose_to_eta, quaternion_to_yaw, twist_to_nu
from roboat_model.structure import paper_structure_model

from test_plant_support import T_NS, command, run_lockstep, stamp_of

MODULE = load_module_params()
G = 9.80665
# Wall wait before the plant steps without a command. The tests count timeouts they cause on
# purpose; on a loaded machine a 50 ms wait also timed out on late but good commands (8 for 5).
LOAD_SAFE_TIMEOUT_S = 0.3


def offsets(layout: str) -> np.ndarray:
    return parse_layout(layout).offsets(MODULE)


def applied_by_period(run, robot: int) -> dict[int, np.ndarray]:
    """stamp -> the four efforts applied to robot r<robot> in the period starting there."""
    return {t: np.array(m.effort[4 * (robot - 1): 4 * robot]) for t, m in run.recorder.by_stamp("truth_thrust").items()}


def plant_status(run, robot: int | None = None) -> dict[str, str]:
    """Key/values of the plant's newest diagnostics status for the clock or robot r<robot>."""
    concern = "clock" if robot is None else f"r{robot} commands"
    for array in reversed(run.recorder.msgs["diagnostics"]):
        for status in array.status:
            if status.name == f"/sim/plant: {concern}":
                return {kv.key: kv.value for kv in status.values}
    raise AssertionError(f"no diagnostics for {concern}")


def test_zero_commands_keep_the_structure_at_rest(ros):
    pose0 = [1.0, -2.0, 0.5]
    run = run_lockstep(ros, {"layout": "parallel3", "noise_preset": "none", "initial_pose": pose0},
                       lambda k, t, odom: [0.0, 0.0, 0.0, 0.0], robots=3, duration_s=2.0)
    for m in run.recorder.msgs["truth_structure"]:
        assert pose_to_eta(m.pose.pose) == pytest.approx(pose0, abs=1e-12)
        assert np.all(twist_to_nu(m.twist.twist) == 0.0)
    r = offsets("parallel3")
    for k in (1, 2, 3):
        expected = kinematics.module_pose(np.array(pose0), r[k - 1])
        for m in run.recorder.msgs[f"lidar_odom{k}"]:
            assert pose_to_eta(m.pose.pose) == pytest.approx(expected, abs=1e-12)
            assert np.all(twist_to_nu(m.twist.twist) == 0.0)
        for m in run.recorder.msgs[f"imu{k}"]:
            acc = m.linear_acceleration
            assert (m.angular_velocity.z, acc.x, acc.y, acc.z) == (0.0, 0.0, 0.0, G)
    assert all(not any(m.effort) for m in run.recorder.msgs["truth_thrust"])


def test_equal_constant_commands_reach_the_analytic_steady_speed(ros):
    thrust = 1.5  # N on each surge thruster of every module: X = 3 N per module
    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "none"},
                       lambda k, t, odom: [thrust, thrust, 0.0, 0.0], robots=3, duration_s=12.0)
    layout = parse_layout("series3")
    model = paper_structure_model(MODULE, layout.dims(MODULE))
    u_ss = layout.robots * 2 * thrust / model.d11  # sum X / D_g11
    rows = run.truth_rows()
    t_s, u = rows[:, 0] * 1e-9, rows[:, 5]
    assert abs(u[-1] - u_ss) < 0.01 * u_ss, (u[-1], u_ss)
    # Pure surge is linear (m u' = X - d u): the whole run is the analytic first-order response.
    analytic = u_ss * (1.0 - np.exp(-t_s * model.d11 / model.m11))
    assert np.max(np.abs(u - analytic)) < 1e-6
    assert np.max(np.abs(rows[:, 6:8])) < 1e-12, "no sway or yaw from symmetric surge commands"


def _spin_policy(k, t, odom):
    return [-2.0, 2.0, 0.0, 0.0]  # pure yaw torque (a * 2 N per module), no net force


def test_a_module_off_centre_measures_omega_cross_r_exactly_without_noise(ros):
    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "none"}, _spin_policy, robots=3, duration_s=3.0)
    truth = run.recorder.by_stamp("truth_structure")
    accel = run.recorder.by_stamp("truth_structure_accel")
    r = offsets("series3")
    assert abs(twist_to_nu(truth[30 * T_NS].twist.twist)[2]) > 0.1, "the structure should be turning"
    front = int(np.argmax(r[:, 0]))
    assert r[front, 0] > 0.8
    for k in (1, 2, 3):
        for m in run.recorder.msgs[f"lidar_odom{k}"]:
            nu = twist_to_nu(truth[stamp_of(m)].twist.twist)
            assert twist_to_nu(m.twist.twist) == pytest.approx(kinematics.local_velocity(nu, r[k - 1]), abs=1e-12)
        for m in run.recorder.msgs[f"imu{k}"]:
            t = stamp_of(m)
            if t not in truth:  # between boundaries there is no truth to compare with
                continue
            nu = twist_to_nu(truth[t].twist.twist)
            a = accel[t].accel
            nu_dot = np.array([a.linear.x, a.linear.y, a.angular.z])
            expected = kinematics.local_specific_force(nu, nu_dot, r[k - 1])
            assert [m.linear_acceleration.x, m.linear_acceleration.y] == pytest.approx(expected, abs=1e-12)
            assert m.angular_velocity.z == pytest.approx(nu[2], abs=1e-15)
    # The front module sees v = r * rx and the centripetal pull -r^2 rx toward the centre.
    last = run.recorder.by_stamp(f"lidar_odom{front + 1}")[30 * T_NS]
    r_z = twist_to_nu(truth[30 * T_NS].twist.twist)[2]
    assert last.twist.twist.linear.y == pytest.approx(r_z * r[front, 0], rel=1e-9)
    imu_last = run.recorder.by_stamp(f"imu{front + 1}")[30 * T_NS]
    assert imu_last.linear_acceleration.x < -0.5 * r_z**2 * r[front, 0]


def test_a_module_off_centre_measures_omega_cross_r_within_the_paper_noise(ros):
    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "paper", "seed": 11}, _spin_policy, robots=3,
                       duration_s=3.0)
    truth = run.recorder.by_stamp("truth_structure")
    r = offsets("series3")
    residuals, pose_res = [], []
    for k in (1, 2, 3):
        for m in run.recorder.msgs[f"lidar_odom{k}"]:
            t = stamp_of(m)
            eta = pose_to_eta(truth[t].pose.pose)
            nu = twist_to_nu(truth[t].twist.twist)
            residuals.append(twist_to_nu(m.twist.twist) - kinematics.local_velocity(nu, r[k - 1]))
            expected_pose = kinematics.module_pose(eta, r[k - 1])
            d = pose_to_eta(m.pose.pose) - expected_pose
            d[2] = math.remainder(d[2], 2 * math.pi)
            pose_res.append(d)
    res = np.array(residuals)
    n = len(res)
    std = 0.1  # the paper preset's velocity noise (standard deviation)
    assert np.all(np.abs(res.mean(axis=0)) < 4 * std / math.sqrt(n))
    assert np.all(np.abs(res.std(axis=0) / std - 1.0) < 0.25)
    pose_std = np.array(pose_res).std(axis=0)
    assert pose_std == pytest.approx([0.02, 0.02, 0.01], rel=0.25)


def _feedback_policy(k, t, odom):
    """A controller whose thrust depends on its noisy measurement, so sensor noise reaches the truth."""
    u = odom.twist.twist.linear.x
    yaw_rate = odom.twist.twist.angular.z
    return [2.0 - 2.0 * u - yaw_rate, 2.0 - 2.0 * u + yaw_rate, 0.3 * k, -0.1]


def _truth_and_thrust(ros, seed: int):
    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "paper", "seed": seed}, _feedback_policy,
                       robots=3, duration_s=2.0)
    thrust = np.array([m.effort for _, m in sorted(run.recorder.by_stamp("truth_thrust").items())])
    quat = [quaternion_to_yaw(m.pose.pose.orientation) for m in run.recorder.msgs["truth_structure"]]
    assert len(quat) == 21
    rows = run.truth_rows()
    run.close(ros)
    return rows, thrust


def test_two_lockstep_runs_with_the_same_seed_give_identical_ground_truth(ros):
    truth_a, thrust_a = _truth_and_thrust(ros, seed=5)
    truth_b, thrust_b = _truth_and_thrust(ros, seed=5)
    truth_c, _ = _truth_and_thrust(ros, seed=6)
    assert truth_a.tobytes() == truth_b.tobytes(), "same seed: bit-identical ground truth"
    assert thrust_a.tobytes() == thrust_b.tobytes()
    assert np.max(np.abs(truth_a[1:, 1:] - truth_c[1:, 1:])) > 1e-4, "a different seed gives a different run"


def test_nan_and_malformed_commands_are_rejected_counted_and_the_last_valid_command_holds(ros):
    bad = {
        5: command([math.nan, 1.0, 0.0, 0.0]),
        6: command([1.0, 1.0, 0.0, 0.0], names=["left", "right", "anterior", "bow"]),
        7: command([1.0, 1.0, 0.0]),  # wrong length: three names and efforts
        8: command([1.0, math.inf, 0.0, 0.0]),
    }
    mismatched = command([1.0, 1.0, 0.0, 0.0])
    mismatched.effort = [1.0, 1.0]  # four names, two efforts
    bad[9] = mismatched

    def policy(k, t, odom):
        if k == 2 and t // T_NS in bad:
            return bad[t // T_NS]
        return [1.0, 1.0, 0.5, 0.5]

    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "none", "lockstep_timeout_s": LOAD_SAFE_TIMEOUT_S}, policy,
                       robots=3, duration_s=1.5, diagnostics=True)
    applied = applied_by_period(run, 2)
    for period in range(15):
        assert applied[period * T_NS] == pytest.approx([1.0, 1.0, 0.5, 0.5], abs=0.0), period
    for m in run.recorder.msgs["truth_structure"]:
        assert np.all(np.isfinite(pose_to_eta(m.pose.pose))) and np.all(np.isfinite(twist_to_nu(m.twist.twist)))
    status = plant_status(run, 2)
    assert status["rejected_count"] == "5"
    assert status["held_count"] == "5"
    assert plant_status(run, 1)["rejected_count"] == "0"
    assert plant_status(run)["lockstep_timeouts_count"] == "5"


def test_the_watchdog_zeroes_a_silent_robot_after_command_timeout(ros):
    def policy(k, t, odom):
        if k == 3 and t >= 10 * T_NS:
            return None  # r3's controller stops after its command for t = 0.9 s
        return [1.0, 1.0, 0.0, 0.0]

    run = run_lockstep(
        ros, {"layout": "series3", "noise_preset": "none", "lockstep_timeout_s": LOAD_SAFE_TIMEOUT_S, "command_timeout_s": 0.5},
        policy, robots=3, duration_s=2.5, diagnostics=True,
    )
    applied = applied_by_period(run, 3)
    for period in range(25):
        # Last valid command stamped 0.9 s: held while its age <= 0.5 s (periods 1.0 .. 1.4), then zero.
        expected = [1.0, 1.0, 0.0, 0.0] if period <= 14 else [0.0, 0.0, 0.0, 0.0]
        assert applied[period * T_NS] == pytest.approx(expected, abs=0.0), period
    assert all(applied_by_period(run, 1)[p * T_NS][0] == 1.0 for p in range(25))
    status = plant_status(run, 3)
    assert status["watchdog_zeroed"] == "true"
    assert status["watchdog_trips_count"] == "1"
    assert status["held_count"] == "5"
    # The plant waited (and timed out) only while r3's watchdog had not tripped.
    assert plant_status(run)["lockstep_timeouts_count"] == "5"
    assert plant_status(run)["finished"] == "true"
