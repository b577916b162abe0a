"""The offset-free leader (roboat_leader.disturbance): a constant wrench no controller models, or a
structure heavier and draggier than the model, leaves no steady tracking error; the paper's NMPC
(disturbance_model none) keeps one."""

import numpy as np
import pytest

from roboat_leader.disturbance import DisturbanceObserver, disturbance_answer, team_wrench_bound
from roboat_leader.leader_core import LeaderController
from roboat_leader.team_model import InstantFollowers, LaggedFollowers, LeaderAlone, followers_wrench_map
from roboat_leader.team_model import steady_team_map
from roboat_model.structure import paper_structure_model
from roboat_model.trajectory import TrajectoryBuilder
from roboat_testbed.bench.nmpc import team_config
from roboat_testbed.leader_loop import run_closed_loop

CURRENT = np.array([3.0, -2.0, 0.0])  # [N, N, N m] on the structure, unmodelled (a current's drag)
TORQUE = np.array([0.0, 0.0, 0.4])  # a steady yaw torque (e.g. a Munk moment): estimated more slowly


def settled_error(res, after_s):
    keep = res.t >= after_s
    return float(np.max(res.position_errors[keep])), float(np.max(res.heading_errors[keep]))


@pytest.mark.parametrize("baseline, team", [("passive", "leader_only"), ("none", "consensus")])
def test_a_constant_unmodelled_wrench_leaves_no_steady_error(module, baseline, team):
    """Station keeping against a constant wrench (a current): the estimate takes it up and the
    structure returns to the reference; without the estimate it stays pushed off."""
    traj = TrajectoryBuilder((1.0, 2.0, 0.3)).hold(40.0).build()
    errors = {}
    for model in ("wrench", "none"):
        cfg = team_config(3, module, disturbance_model=model, **{"followers.baseline": baseline})
        res = run_closed_loop(cfg, module, traj, 40.0, team=team, external_wrench=CURRENT)
        assert set(res.outcomes) == {"solved"}
        errors[model] = settled_error(res, 30.0)
    assert errors["wrench"][0] < 0.005 and errors["wrench"][1] < 0.005
    assert errors["none"][0] > 0.2 and errors["none"][0] > 20 * errors["wrench"][0]


def run_leader_alone(module, wrench, seconds):
    """The leader alone at the centre of three modules, station keeping against ``wrench``:
    (its controller, the simulated structure's final state)."""
    from roboat_testbed.leader_loop import SimulatedTeam, _observe

    cfg = team_config(3, module, **{"followers.baseline": "passive"})
    leader = LeaderController(cfg, module)
    leader.set_reference(TrajectoryBuilder((1.0, 2.0, 0.0)).hold(seconds).build(), 0.0)
    truth = paper_structure_model(module, cfg.dims)
    sim = SimulatedTeam(truth, truth, module, 3, "leader_only", cfg.period_s, np.array([1.0, 2.0, 0.0, 0, 0, 0]),
                        external_wrench=wrench)
    for k in range(int(round(seconds / cfg.period_s))):
        eta, nu = _observe(sim.q, cfg.leader_offset)
        sim.step(leader.step(k * cfg.period_ns, eta, nu, k * cfg.period_s).thrusts_n)
    return leader, sim.q


def test_the_estimate_converges_to_the_unmodelled_force(module):
    leader, q = run_leader_alone(module, CURRENT, 40.0)
    np.testing.assert_allclose(leader.disturbance_estimate, CURRENT, atol=0.05)
    assert np.linalg.norm(q[:2] - [1.0, 2.0]) < 0.005


def test_a_steady_torque_is_taken_up_too(module):
    leader, q = run_leader_alone(module, TORQUE, 250.0)  # the torque's time constant is 50 s
    assert abs(leader.disturbance_estimate[2] - TORQUE[2]) < 0.03
    assert abs(q[2]) < 0.002


def test_the_torque_is_estimated_more_slowly_than_the_forces(module):
    """roboat_leader.disturbance: the yaw channel's prediction error is mostly the followers'
    answers to a rotation, so its estimate follows TORQUE_TIME_FACTOR times more slowly."""
    from roboat_leader.disturbance import TORQUE_TIME_FACTOR

    model = paper_structure_model(module, team_config(3, module).dims)
    obs = DisturbanceObserver(model, 0.1, 2.0, np.full(3, 1e6))
    obs.update(np.array([0.01, 0.0, 0.01]), np.zeros(3))
    assert obs.estimate[0] == pytest.approx((1 - np.exp(-0.1 / 2.0)) * model.m11 * 0.1)
    assert obs.estimate[2] == pytest.approx((1 - np.exp(-0.1 / (2.0 * TORQUE_TIME_FACTOR))) * model.m33 * 0.1)


def test_a_heavier_draggier_structure_cruises_without_a_steady_error(module):
    """The plant's mass and drag terms x 1.2 (the controllers nominal), followers on the law: at
    cruise the drag the model leaves out is a steady wrench the leader takes up."""
    traj = TrajectoryBuilder((0.0, 0.0, 0.0)).hold(1.0).path([("line", 16.0, 0.0)], speed=0.4, ramp_s=3.0) \
        .hold(10.0).build()
    cfg = team_config(3, module)
    heavy = paper_structure_model(module, cfg.dims).scaled(1.2)
    errors = {}
    for model in ("wrench", "none"):
        res = run_closed_loop(team_config(3, module, disturbance_model=model), module, traj, traj.duration_s,
                              team="consensus", plant_model=heavy)
        cruise = (res.t > 20.0) & (res.t < 40.0)
        errors[model] = float(np.mean(res.position_errors[cruise]))
    assert errors["wrench"] < 0.01
    assert errors["none"] > 3 * errors["wrench"]


def test_the_observer_moves_by_its_gain_and_stays_within_its_bound(module):
    model = paper_structure_model(module, team_config(3, module).dims)
    bound = np.array([1.0, 1.0, 0.5])
    obs = DisturbanceObserver(model, 0.1, 2.0, bound)
    gain = 1.0 - np.exp(-0.1 / 2.0)  # the forces'; the torque's is slower
    obs.update(np.array([0.01, 0.0, 0.0]), np.zeros(3))
    assert obs.estimate[0] == pytest.approx(gain * model.m11 * 0.01 / 0.1)
    assert obs.estimate[1:].tolist() == [0.0, 0.0] and obs.bound_hits == 0
    obs.update(np.array([0.01, 0.0, 0.0]), np.array([0.005, 0.0, 0.0]), periods=5)  # a gap over 5 periods
    assert obs.estimate[0] == pytest.approx(gain * model.m11 * (0.01 / 0.1 + 0.005 / 0.5))
    for _ in range(200):
        obs.update(np.array([0.1, -0.1, 0.1]), np.zeros(3))
    np.testing.assert_array_equal(obs.estimate, [1.0, -1.0, 0.5])
    assert obs.bound_hits > 0
    before = obs.estimate.copy()
    obs.update(np.array([np.nan, 0.0, 0.0]), np.zeros(3))  # a broken estimate moves nothing
    np.testing.assert_array_equal(obs.estimate, before)


def test_the_bound_is_the_whole_teams_thrust(module):
    bound = team_wrench_bound(module, 3, 2.7, 0.45)
    assert bound[0] == bound[1] == pytest.approx(3 * 2 * module.thrust_max_n)
    assert bound[2] > 3 * (module.length_a_m + module.width_b_m) * module.thrust_max_n


@pytest.mark.parametrize("team", [LeaderAlone(), InstantFollowers(3), LaggedFollowers(2, 0.95, 0.98, 0.016, 0.8)])
def test_the_leaders_steady_answer_cancels_the_wrench_for_each_team(team):
    offset, d = (0.9, 0.0), np.array([2.0, -1.0, 0.5])
    answer = disturbance_answer(team, offset, d)
    exposure = np.eye(3)
    if isinstance(team, LaggedFollowers):
        exposure += team.steady_fraction * followers_wrench_map(offset, team.followers)
    np.testing.assert_allclose(steady_team_map(team, offset) @ answer + exposure @ d, 0.0, atol=1e-12)
