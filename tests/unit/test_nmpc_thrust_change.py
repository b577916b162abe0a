"""The leader's thrust-change term (``leader.thrust_change_weight``, roboat_leader.ocp): a weight
S = N S_m on the first move f_0 - f_prev, f_prev (a parameter of the OCP) the thrust applied in
the period just ended. Under the same noisy estimates the leader's command changes less from one
period to the next, and the offset-free property holds (at a steady state the thrust does not
change, so the term costs nothing there). Without ROS."""

import numpy as np
import pytest

from roboat_leader.leader_config import leader_config
from roboat_leader.leader_core import LeaderController
from roboat_leader.ocp import NQ, NZ
from roboat_model.errors import ConfigError
from roboat_model.structure import paper_structure_model
from roboat_model.trajectory import TrajectoryBuilder
from roboat_testbed.bench.nmpc import team_config
from roboat_testbed.leader_loop import _observe, run_closed_loop

CURRENT = np.array([3.0, -2.0, 0.0])  # [N, N, N m] unmodelled, on the structure (as test_nmpc_offset_free)


def noisy_commands(module, robots, weight, periods=120, seed=3):
    """The leader's thrusts for ``periods`` station-keeping periods at rest on the reference, its
    estimate (module pose and twist) carrying the same white noise for every weight; the
    structure is held at rest (open loop), so only the noise moves the command."""
    cfg = team_config(robots, module, thrust_change_weight=weight, disturbance_model="none")
    leader = LeaderController(cfg, module)
    leader.set_reference(TrajectoryBuilder((0.0, 0.0, 0.0)).hold(periods * cfg.period_s + 10.0).build(), 0.0)
    eta, nu = _observe(np.zeros(6), cfg.leader_offset)
    rng = np.random.default_rng(seed)
    sd = np.array([0.005, 0.005, 0.003, 0.005, 0.005, 0.01])  # x, y, psi [m, rad], u, v, r [m/s, rad/s]
    out = []
    for k in range(periods):
        n = rng.normal(0.0, sd)
        cmd = leader.step(k * cfg.period_ns, eta + n[:3], nu + n[3:], k * cfg.period_s)
        assert cmd.outcome == "solved"
        out.append(cmd.thrusts_n)
    return np.array(out)


@pytest.mark.parametrize("robots", [3, 65])
def test_the_command_changes_less_between_periods_under_the_same_noise(module, robots):
    changes = {}
    for weight in (0.0, 0.3):
        f = noisy_commands(module, robots, weight)
        changes[weight] = float(np.sqrt(np.mean(np.diff(f, axis=0) ** 2)))
    assert changes[0.0] > 0.0
    assert changes[0.3] < 0.6 * changes[0.0]


def test_zero_weight_is_the_paper_cost(module):
    """S = 0: no term, and the previous thrust changes nothing; S > 0 adds no state (the QP keeps
    its size: only the first move's Hessian entries grow)."""
    cfg = team_config(3, module)
    assert cfg.thrust_change_weight == 0.0
    leader = LeaderController(cfg, module)
    assert not leader.nmpc.spec.penalises_change
    smooth = LeaderController(team_config(3, module, thrust_change_weight=0.1), module)
    assert smooth.nmpc.spec.penalises_change and smooth.nmpc.spec.change_diag == (3 * 0.1,) * 4  # S = N S_m
    assert smooth.nmpc.ocp.nx == leader.nmpc.ocp.nx == NQ + NZ
    traj = TrajectoryBuilder((1.0, 0.0, 0.0)).hold(10.0).build()
    eta, nu = _observe(np.zeros(6), cfg.leader_offset)
    firsts = []
    for prev in (np.zeros(4), np.array([2.0, -2.0, 1.0, 1.0])):
        plain = LeaderController(cfg, module)
        plain.set_reference(traj, 0.0)
        plain.applied_thrusts = prev
        firsts.append(plain.step(0, eta, nu, 0.0).thrusts_n)
    np.testing.assert_array_equal(firsts[0], firsts[1])


def test_a_large_weight_keeps_the_applied_thrust(module):
    """S >> Q, R: the first move of the plan stays at the thrust applied before."""
    cfg = team_config(3, module, thrust_change_weight=1e6, disturbance_model="none")
    leader = LeaderController(cfg, module)
    leader.set_reference(TrajectoryBuilder((1.0, 0.0, 0.0)).hold(10.0).build(), 0.0)  # 1 m away
    leader.applied_thrusts = np.array([1.0, -1.0, 0.5, 0.0])
    eta, nu = _observe(np.zeros(6), cfg.leader_offset)
    cmd = leader.step(0, eta, nu, 0.0)
    np.testing.assert_allclose(cmd.thrusts_n, [1.0, -1.0, 0.5, 0.0], atol=1e-3)
    np.testing.assert_allclose(leader.applied_thrusts, cmd.thrusts_n)


def test_holds_and_the_manoeuvre_set_the_previous_thrust(module):
    cfg = team_config(3, module, thrust_change_weight=0.1)
    leader = LeaderController(cfg, module)
    leader.applied_thrusts = np.ones(4)
    eta, nu = _observe(np.zeros(6), cfg.leader_offset)
    leader.step(0, eta, nu, 0.0)  # no reference yet: a hold, zero thrust applied
    np.testing.assert_array_equal(leader.applied_thrusts, np.zeros(4))
    ident = LeaderController(team_config(3, module, thrust_change_weight=0.1,
                                         **{"followers.identification": "manoeuvre"}), module)
    t_ns = int(2.0e9)  # inside the manoeuvre's first doublet
    cmd = ident.step(t_ns, eta, nu, 2.0)
    assert cmd.outcome == "manoeuvre"
    np.testing.assert_allclose(ident.applied_thrusts, cmd.thrusts_n)


@pytest.mark.parametrize("baseline, team", [("passive", "leader_only"), ("none", "consensus")])
def test_a_constant_unmodelled_wrench_still_leaves_no_steady_error(module, baseline, team):
    traj = TrajectoryBuilder((1.0, 2.0, 0.3)).hold(40.0).build()
    cfg = team_config(3, module, thrust_change_weight=1.0, **{"followers.baseline": baseline})
    res = run_closed_loop(cfg, module, traj, 40.0, team=team, external_wrench=CURRENT)
    assert set(res.outcomes) == {"solved"}
    keep = res.t >= 30.0
    assert np.max(res.position_errors[keep]) < 0.005 and np.max(res.heading_errors[keep]) < 0.005


def test_a_heavier_structure_still_cruises_without_a_steady_error(module):
    traj = TrajectoryBuilder((0.0, 0.0, 0.0)).hold(1.0).path([("line", 16.0, 0.0)], speed=0.4, ramp_s=3.0) \
        .hold(10.0).build()
    cfg = team_config(3, module, thrust_change_weight=1.0)
    heavy = paper_structure_model(module, cfg.dims).scaled(1.2)
    res = run_closed_loop(cfg, module, traj, traj.duration_s, team="consensus", plant_model=heavy)
    cruise = (res.t > 20.0) & (res.t < 40.0)
    assert float(np.mean(res.position_errors[cruise])) < 0.01


def test_a_negative_weight_is_refused():
    with pytest.raises(ConfigError, match="thrust_change_weight"):
        leader_config({"thrust_change_weight": -1.0, "reference_source": "topic"})
