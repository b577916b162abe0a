"""Acceptance: the leader's NMPC tracks a reference in closed loop on the structure model, for
N = 1, 3 and 65 with the same Q_m, R_m, Q_Nm (the paper's), without ROS.

The plant is the paper's structure model (roboat_testbed.leader_loop.SimulatedTeam); the leader
sees its own module's pose and twist at its layout offset (canal65: the leader sits at the front,
so the estimate -> centre-of-mass conversion is exercised).

Thresholds:
* default configuration (team model "consensus") on a team whose followers run the paper's
  consensus law at 10 Hz: position RMS < 5 cm for every N; heading RMS < 0.02 rad (1.1 deg) for
  N = 1 and 3, < 0.17 rad for N = 65, whose followers take ~6.5 s to take up the leader's torque
  (a pi/8 turn in 9 s is then mostly the leader's own torque: 8.1 N m on 8,000 kg m^2);
* team model "instant" (followers on the oracle baseline) on the team it assumes (every robot
  applies the leader's wrench at once): the model is the plant, so position RMS < 1 cm and heading
  RMS < 0.005 rad.
"""

import math

import numpy as np
import pytest

from roboat_testbed.bench.nmpc import team_config
from roboat_testbed.leader_loop import run_closed_loop
from roboat_leader.leader_config import PAPER_Q_M, PAPER_R_M
from roboat_model.trajectory import TrajectoryBuilder


def reference(robots: int):
    if robots == 65:  # a 8 x 9 m structure: a shorter move and a gentler turn
        return TrajectoryBuilder().hold(1.0).move(1.5, 0.5, 0.0, 10.0).move(0.0, 0.0, math.pi / 8, 9.0).build()
    return TrajectoryBuilder().hold(1.0).move(2.0, 1.0, 0.0, 10.0).move(0.0, 0.0, math.pi / 2, 10.0).build()


# N = 65: the leader sits 4 m ahead of the centre, so its lateral force turns the structure too
# (r_1 x F_1, modelled by the NMPC and the simulated plant alike) while the followers take up its
# wrench over ~6.5 s: heading RMS 0.152 rad on this reference
@pytest.mark.parametrize("robots, heading_rms_max", [(1, 0.02), (3, 0.02), (65, 0.17)])
def test_default_nmpc_tracks_on_a_consensus_team(module, robots, heading_rms_max):
    cfg = team_config(robots, module)
    assert cfg.q_m_diag == PAPER_Q_M and cfg.r_m_diag == PAPER_R_M and cfg.q_nm_diag == PAPER_Q_M
    traj = reference(robots)
    settle_s = 10.0 if robots == 65 else 1.0  # 65 followers take up the leader's wrench over ~6.5 s
    res = run_closed_loop(cfg, module, traj, traj.duration_s + settle_s, team="consensus")
    assert set(res.outcomes) == {"solved"}
    assert res.position_rms_m < 0.05
    assert res.heading_rms_rad < heading_rms_max
    # it really moved and turned: the final pose is the reference's end pose (N = 65: the turn
    # still swings by ~0.15 rad around it after 10 s, see above)
    end = traj.eta[-1]
    assert np.linalg.norm(res.q[-1, :2] - end[:2]) < 0.1
    assert abs(res.q[-1, 2] - end[2]) < (0.2 if robots == 65 else 0.1)
    assert np.all(np.abs(res.thrusts_n) <= module.thrust_max_n + 1e-9)


@pytest.mark.parametrize("robots", [1, 3, 65])
def test_team_model_on_the_team_it_assumes_tracks_closely(module, robots):
    cfg = team_config(robots, module, **{"followers.baseline": "oracle"})  # followers applying its wrench
    traj = reference(robots)
    res = run_closed_loop(cfg, module, traj, traj.duration_s + 1.0, team="instant")
    assert set(res.outcomes) == {"solved"}
    assert res.position_rms_m < 0.01
    assert res.heading_rms_rad < 0.005


def test_leader_offset_is_referred_to_the_centre_of_mass(module):
    """canal65: the leader module sits 4 m ahead of the centre of mass. Tracking its own module's
    pose instead would put the centre 4 m off; the conversion makes the centre track."""
    cfg = team_config(65, module)
    assert cfg.leader_offset_x_m > 3.0
    traj = TrajectoryBuilder((2.0, 1.0, 0.5)).hold(6.0).build()
    res = run_closed_loop(cfg, module, traj, 6.0, team="consensus", q0=np.r_[traj.eta[0], np.zeros(3)])
    assert res.position_errors.max() < 0.01
