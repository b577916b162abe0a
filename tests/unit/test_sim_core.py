"""roboat_sim.plant_core without ROS: dynamics, thrusters (saturation, lag, r x F), sensors, noise
statistics and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from roboat_model import kinematics
from roboat_model.structure import composite_structure_model, paper_structure_model
from roboat_model.vessel import thrust_matrix

from roboat_sim.plant_config import plant_config
from roboat_sim.plant_core import PlantCore
from roboat_sim.sensor_models import ImuSample, OdomSample

T = 100_000_000


def make(**values) -> PlantCore:
    core = PlantCore(plant_config({"noise_preset": "none"} | values))
    core.start(0)
    return core


def run(core: PlantCore, periods: int, thrusts) -> list:
    outs = []
    f = np.broadcast_to(np.asarray(thrusts, dtype=float), (core.robots, 4))
    for _ in range(periods):
        outs.append(core.step(core.t_ns + T, f))
    return outs


def test_zero_commands_leave_the_structure_exactly_at_rest():
    core = make(layout="canal65", initial_pose=[3.0, 4.0, -1.0])
    out = run(core, 20, [0, 0, 0, 0])[-1]
    assert np.all(core.q == [3.0, 4.0, -1.0, 0.0, 0.0, 0.0])
    imu = [s for s in out.samples if isinstance(s, ImuSample)][-1]
    assert np.all(imu.yaw_rate == 0.0) and np.all(imu.specific_force == 0.0)


def test_equal_surge_commands_reach_sum_x_over_d11():
    core = make(layout="series3")
    run(core, 200, [1.0, 1.0, 0.0, 0.0])
    model = paper_structure_model(core.cfg.module, core.cfg.layout.dims(core.cfg.module))
    assert core.model == model
    assert core.truth is None, "by default the plant integrates the controllers' model itself, bit for bit"
    u_ss = 3 * 2.0 / model.d11
    assert core.q[3] == pytest.approx(u_ss * (1 - math.exp(-20.0 * model.d11 / model.m11)), rel=1e-9)
    assert core.q[3] == pytest.approx(u_ss, rel=1e-3)


def test_the_composite_model_is_the_rigid_body_sum():
    core = make(layout="parallel3", structure_model="composite")
    assert core.model == composite_structure_model(core.cfg.module, core.cfg.layout)


def test_sway_force_on_an_off_centre_module_turns_the_structure_with_r_cross_f():
    core = make(layout="series3")
    front = int(np.argmax(core.offsets[:, 0]))
    f = np.zeros((3, 4))
    f[front] = [0.0, 0.0, 2.0, 2.0]  # 4 N to port on the front module, no torque of its own
    out = core.step(T // 10, f)  # one 10 ms step from rest
    rx = core.offsets[front, 0]
    expected_r_dot = rx * 4.0 / core.model.m33  # from rest: M nu_dot = tau_g
    assert out.truth.nu_dot[2] == pytest.approx(expected_r_dot, rel=0.02)
    assert out.truth.nu_dot[2] > 0, "a push to port at the bow turns the structure counter-clockwise"


def test_saturation_clips_every_thruster_to_the_limit():
    core = make(layout="single")
    out = core.step(T, np.array([[10.0, -7.0, 3.0, 6.0]]))
    assert out.applied.efforts[0] == pytest.approx([6.0, -6.0, 3.0, 6.0])
    assert out.applied.saturated.tolist() == [True]
    out = core.step(2 * T, np.array([[1.0, 1.0, 1.0, 1.0]]))
    assert out.applied.saturated.tolist() == [False]


def test_first_order_thruster_lag_is_exact():
    tau = 0.3
    core = make(layout="single", thruster_time_constant_s=tau)
    out = core.step(T, np.array([[4.0, 4.0, 0.0, 0.0]]))
    decay = math.exp(-0.1 / tau)
    assert core.thrust[0, 0] == pytest.approx(4.0 * (1 - decay), rel=1e-12)
    assert out.applied.efforts[0, 0] == pytest.approx(4.0 * (1 - tau / 0.1 * (1 - decay)), rel=1e-12)
    run(core, 30, [4.0, 4.0, 0.0, 0.0])
    assert core.thrust[0, 0] == pytest.approx(4.0, rel=1e-4)
    no_lag = make(layout="single")
    no_lag.step(T, np.array([[4.0, 4.0, 0.0, 0.0]]))
    assert no_lag.thrust[0, 0] == 4.0
    # the lagged structure starts slower than the unlagged one
    lagged = make(layout="single", thruster_time_constant_s=tau)
    lagged.step(T, np.array([[4.0, 4.0, 0.0, 0.0]]))
    assert 0.0 < lagged.q[3] < no_lag.q[3]


def test_samples_come_in_time_order_at_exact_stamps():
    core = PlantCore(plant_config({"noise_preset": "none", "imu_rate_hz": 30.0, "odom_rate_hz": 20.0}))
    start = core.start(0)
    assert [(type(s).__name__, s.t_ns) for s in start.samples] == [("ImuSample", 0), ("OdomSample", 0)]
    out = core.step(T, np.zeros((3, 4)))
    kinds = [(type(s).__name__[0], s.t_ns) for s in out.samples]
    assert kinds == [("I", 33_333_333), ("O", 50_000_000), ("I", 66_666_666), ("I", 100_000_000), ("O", 100_000_000)]
    assert out.truth.t_ns == T and out.applied.t_ns == 0


def test_sensors_at_each_module_follow_the_rigid_body():
    core = make(layout="canal65")
    rng = np.random.default_rng(1)
    f = rng.uniform(-4, 4, (65, 4))
    out = run(core, 15, f)[-1]
    odom = [s for s in out.samples if isinstance(s, OdomSample)][-1]
    imu = [s for s in out.samples if isinstance(s, ImuSample)][-1]
    eta, nu, nu_dot = out.truth.eta, out.truth.nu, out.truth.nu_dot
    assert abs(nu[2]) > 1e-3
    for i in (0, 17, 64):
        r = core.offsets[i]
        pose = kinematics.module_pose(eta, r)
        assert odom.pose[i, :2] == pytest.approx(pose[:2], abs=1e-12)
        assert math.remainder(odom.pose[i, 2] - pose[2], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
        assert odom.twist[i] == pytest.approx(kinematics.local_velocity(nu, r), abs=1e-12)
        assert imu.specific_force[i] == pytest.approx(kinematics.local_specific_force(nu, nu_dot, r), abs=1e-12)
        assert imu.yaw_rate[i] == nu[2]
        assert out.truth.module_poses[i] == pytest.approx(pose, abs=1e-12)


def test_noise_statistics_match_the_paper_preset():
    core = PlantCore(plant_config({"layout": "canal65", "noise_preset": "paper", "seed": 3}))
    core.start(0)
    odom_res, imu_res, act_res = [], [], []
    B = thrust_matrix(core.cfg.module)
    cmd = np.tile([1.0, -1.0, 0.5, 0.5], (65, 1))
    for _ in range(40):
        out = core.step(core.t_ns + T, cmd)
        truth = out.truth
        exact_pose = np.array([kinematics.module_pose(truth.eta, r) for r in core.offsets])
        exact_vel = np.array([kinematics.local_velocity(truth.nu, r) for r in core.offsets])
        exact_acc = np.array([kinematics.local_specific_force(truth.nu, truth.nu_dot, r) for r in core.offsets])
        odom = [s for s in out.samples if isinstance(s, OdomSample)][-1]
        imu = [s for s in out.samples if isinstance(s, ImuSample)][-1]
        d = odom.pose - exact_pose
        d[:, 2] = np.remainder(d[:, 2] + np.pi, 2 * np.pi) - np.pi
        odom_res.append(np.hstack([d, odom.twist - exact_vel]))
        imu_res.append(np.column_stack([imu.yaw_rate - truth.nu[2], imu.specific_force - exact_acc]))
        act_res.append((out.applied.efforts - cmd) @ B.T)  # the wrench noise each module got
    odom_res = np.vstack(odom_res)
    imu_res = np.vstack(imu_res)
    act_res = np.vstack(act_res)
    s01, s003 = 0.1, 0.03  # the paper preset: the paper's N(0, 0.1 I3), N(0, 0.03 I3) as standard deviations
    n = len(odom_res)  # 2600 samples: the std estimate is good to ~1.4 % (1 sigma)
    assert odom_res.std(axis=0) == pytest.approx([0.02, 0.02, 0.01, s01, s01, s01], rel=0.06)
    assert imu_res.std(axis=0) == pytest.approx([s01, s003, s003], rel=0.06)
    assert act_res.std(axis=0) == pytest.approx([s01, s01, s01], rel=0.06)
    for res, std in ((odom_res, [0.02, 0.02, 0.01, s01, s01, s01]), (imu_res, [s01, s003, s003])):
        assert np.all(np.abs(res.mean(axis=0)) < 4 * np.array(std) / math.sqrt(n))
    # independent axes: correlations within sampling error
    corr = np.corrcoef(odom_res.T)
    assert np.max(np.abs(corr - np.eye(6))) < 0.1


def test_preset_none_adds_no_noise_and_custom_uses_its_values():
    quiet = make(layout="single")
    out = quiet.step(T, np.array([[1.0, 1.0, 0.0, 0.0]]))
    assert out.applied.efforts[0] == pytest.approx([1.0, 1.0, 0.0, 0.0], abs=0.0)
    core = PlantCore(plant_config({"layout": "canal65", "noise_preset": "custom", "noise_imu_accel_std_mps2": 1.0,
                                   "noise_imu_yaw_rate_std_radps": 0.0, "seed": 4}))
    core.start(0)
    acc = []
    for _ in range(10):
        out = core.step(core.t_ns + T, np.zeros((65, 4)))
        imu = [s for s in out.samples if isinstance(s, ImuSample)]
        assert np.all(imu[-1].yaw_rate == out.truth.nu[2]), "yaw-rate std 0: exact"
        acc.append(np.vstack([s.specific_force for s in imu]))
    assert np.vstack(acc).std() == pytest.approx(1.0, rel=0.06)


def _trajectory(seed: int) -> np.ndarray:
    core = PlantCore(plant_config({"layout": "series3", "noise_preset": "paper", "seed": seed}))
    core.start(0)
    rows = []
    for _ in range(20):
        out = core.step(core.t_ns + T, np.tile([2.0, 1.0, 0.5, -0.5], (3, 1)))
        rows.append(np.concatenate([out.truth.eta, out.truth.nu, out.samples[-1].twist.ravel()]))
    return np.array(rows)


def test_same_seed_gives_bit_identical_runs_and_another_seed_differs():
    a, b, c = _trajectory(9), _trajectory(9), _trajectory(10)
    assert a.tobytes() == b.tobytes()
    assert np.max(np.abs(a - c)) > 1e-3


def test_non_finite_commands_never_reach_the_state():
    core = make(layout="single")
    with pytest.raises(ValueError):
        core.step(T, np.array([[math.nan, 0.0, 0.0, 0.0]]))
    assert np.all(np.isfinite(core.q)) and core.t_ns == 0


def test_duration_finishes_and_skip_moves_time_without_integrating():
    core = make(layout="single", duration_s=0.3)
    run(core, 2, [1.0, 1.0, 0.0, 0.0])
    assert not core.finished
    run(core, 1, [1.0, 1.0, 0.0, 0.0])
    assert core.finished and core.sim_time_s == pytest.approx(0.3)
    rt = PlantCore(plant_config({"mode": "realtime", "noise_preset": "none", "layout": "single"}))
    rt.start(5_000_000_000)
    rt.step(5_100_000_000, np.ones((1, 4)))
    q = rt.q.copy()
    rt.skip_to(6_000_000_000)
    assert np.all(rt.q == q)
    out = rt.step(6_050_000_000, np.ones((1, 4)))
    assert [s.t_ns for s in out.samples] == [6_020_000_000, 6_040_000_000]


def test_the_benchmark_reports_median_and_p99_per_structure_size():
    from roboat_testbed.bench import plant as bench

    result = bench.run(quick=True)
    for key in ("plant.step_ms_n3", "plant.step_ms_n3_p99", "plant.step_ms_n65", "plant.step_ms_n65_p99",
                "plant.messages_ms_n65"):
        assert result[key] > 0.0, key
    assert result["plant.step_ms_n65_p99"] >= result["plant.step_ms_n65"]
