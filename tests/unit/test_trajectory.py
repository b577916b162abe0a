import math

import numpy as np
import pytest

from roboat_model.errors import ConfigError
from roboat_model.trajectory import Trajectory, TrajectoryBuilder
from roboat_model.vessel import rotation


def _body_velocity_by_differences(traj: Trajectory) -> np.ndarray:
    d_eta = np.gradient(traj.eta, traj.t, axis=0)
    return np.array([rotation(p).T @ d for p, d in zip(traj.eta[:, 2], d_eta)])


def test_move_velocities_are_the_derivatives_of_the_poses():
    traj = TrajectoryBuilder((1.0, 2.0, 0.3)).move(4.0, -1.0, math.pi / 2, 20.0).hold(2.0).build()
    np.testing.assert_allclose(traj.eta[-1], [5.0, 1.0, 0.3 + math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(_body_velocity_by_differences(traj)[5:-5], traj.nu[5:-5], atol=2e-4)
    assert np.all(np.abs(traj.nu[[0, -1]]) < 1e-12)  # rest to rest


def test_path_follows_lines_and_arcs_with_tangent_heading():
    pieces = [("line", 10.0, 0.0), ("arc", 5.0, math.pi / 2), ("line", 6.0, 0.0)]
    sharp = TrajectoryBuilder((0.0, 0.0, 0.0)).path(pieces, speed=0.5, ramp_s=4.0, blend_m=0.0).build()
    np.testing.assert_allclose(sharp.eta[-1], [15.0, 11.0, math.pi / 2], atol=2e-3)
    traj = TrajectoryBuilder((0.0, 0.0, 0.0)).path(pieces, speed=0.5, ramp_s=4.0).build()
    # the blended junctions cut the corners by millimetres and keep the total turn exact
    np.testing.assert_allclose(traj.eta[-1], [15.0, 11.0, math.pi / 2], atol=1e-2)
    assert traj.eta[-1][2] == pytest.approx(math.pi / 2, abs=1e-6)
    # with blended curvature the yaw rate has no step: the velocities are the poses' derivatives
    # everywhere, and the yaw acceleration stays bounded: 1.875 speed^2 / (R blend) = 0.094 rad/s^2
    np.testing.assert_allclose(_body_velocity_by_differences(traj)[5:-5], traj.nu[5:-5], atol=2e-4)
    assert np.max(np.abs(np.gradient(traj.nu[:, 2], traj.t))) < 0.1
    assert np.max(np.abs(np.gradient(sharp.nu[:, 2], sharp.t))) > 5.0  # the unblended step
    cruise = traj.nu[np.argmin(np.abs(traj.t - traj.duration_s / 2))]
    assert cruise[0] == pytest.approx(0.5) and abs(cruise[1]) < 1e-9


def test_sampling_interpolates_and_holds_at_the_end():
    traj = TrajectoryBuilder().move(2.0, 0.0, 0.0, 10.0).build()
    mid = traj.sample(5.0)
    assert mid.eta[0] == pytest.approx(1.0) and mid.nu[0] == pytest.approx(1.875 * 2.0 / 10.0)
    end = traj.sample(50.0)
    np.testing.assert_allclose(end.eta, [2.0, 0.0, 0.0]) and np.testing.assert_allclose(end.nu, 0.0)
    eta, nu, _ = traj.sample_many(np.array([5.0, 50.0]))
    np.testing.assert_allclose(eta[0], mid.eta) and np.testing.assert_allclose(nu[1], 0.0)


def test_invalid_trajectories_are_rejected():
    with pytest.raises(ConfigError, match="trajectory.t"):
        Trajectory(np.array([0.0, 0.0]), np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ConfigError, match="shorter than its two ramps"):
        TrajectoryBuilder().path([("line", 1.0, 0.0)], speed=1.0, ramp_s=4.0)
    with pytest.raises(ConfigError, match="non-finite"):
        Trajectory(np.array([0.0, 1.0]), np.array([[0, 0, 0], [np.nan, 0, 0]]), np.zeros((2, 3)))


def test_csv_round_trip(tmp_path):
    from roboat_model.trajectory_io import load_csv, save_csv

    traj = TrajectoryBuilder((1.0, -2.0, 0.5)).move(3.0, 1.0, -1.0, 8.0).build().resampled(0.1)
    save_csv(traj, tmp_path / "ref.csv")
    back = load_csv(tmp_path / "ref.csv")
    np.testing.assert_allclose(back.eta, traj.eta, atol=1e-8)
    np.testing.assert_allclose(back.nu, traj.nu, atol=1e-8)
    (tmp_path / "bad.csv").write_text("time,x\n0,1\n")
    with pytest.raises(ConfigError, match="^reference_file: .*header must be"):
        load_csv(tmp_path / "bad.csv")
