"""The NMPC's pieces against the shared model: the prediction, the feed-forward, the reference
window, the warm start."""

import math
from dataclasses import replace

import numpy as np

from roboat_testbed.bench.nmpc import team_config
from roboat_testbed.leader_loop import SimulatedTeam, run_closed_loop
from roboat_leader.feedforward import FeedForwardTable, steady_wrench
from roboat_leader.leader_core import MANOEUVRE, LeaderController
from roboat_leader.leader_config import leader_config
from roboat_leader.leader_diagnostics import ERROR, OK, WARN, leader_statuses
from roboat_leader.reference_window import LEAD_IN_SETTLE_S, ReferenceWindow
from roboat_model.allocation import ThrustAllocator
from roboat_model.identification import TEAM_MANOEUVRE
from roboat_model.trajectory import Trajectory, TrajectoryBuilder
from roboat_model.vessel import state_derivative


def test_consensus_prediction_matches_the_simulated_team(module, rng):
    """The OCP's model with followers (RK4, d_F state) reproduces a team whose followers run the
    paper's law on the paper's structure model (Gauss-Legendre plant), open loop."""
    ctrl = LeaderController(team_config(3, module), module)
    sim = SimulatedTeam(ctrl.model, ctrl.model, module, 3, "consensus", ctrl.cfg.period_s, np.zeros(6))
    x = np.zeros(9)
    for _ in range(50):
        f = rng.uniform(-6.0, 6.0, size=4)
        followers_now = x[6:].copy()  # d_F of this period in the prediction
        x = ctrl.nmpc.ocp.propagate(x, f)
        sim.step(f)
        np.testing.assert_allclose(followers_now, sim.follower_wrench, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(x[:6], sim.q, rtol=1e-5, atol=1e-5)
    assert np.linalg.norm(sim.q[:2]) > 0.1  # it moved


def test_team_prediction_is_the_structure_driven_by_n_copies(module, rng):
    ctrl = LeaderController(team_config(3, module, **{"followers.baseline": "oracle"}), module)
    q = np.array([1.0, 2.0, 0.3, 0.2, -0.1, 0.05])
    f = rng.uniform(-6.0, 6.0, size=4)
    x = ctrl.nmpc.ocp.propagate(q, f)
    h = ctrl.cfg.period_s
    expected = q + h * state_derivative(ctrl.model, q, 3 * ctrl.B @ f)  # first order is enough here
    np.testing.assert_allclose(x, expected, atol=h * h * 2.0)
    assert ctrl.nmpc.ocp.nx == 6


def test_steady_wrench_inverts_the_dynamics(module, rng):
    ctrl = LeaderController(team_config(65, module), module)
    nu, nu_dot = rng.normal(size=(5, 3)) * 0.3, rng.normal(size=(5, 3)) * 0.05
    tau = steady_wrench(ctrl.model, nu, nu_dot)
    for k in range(5):
        q = np.r_[0.0, 0.0, 0.0, nu[k]]
        np.testing.assert_allclose(state_derivative(ctrl.model, q, tau[k])[3:], nu_dot[k], atol=1e-12)


def test_feedforward_is_the_leaders_share_and_flags_unreachable_references(module):
    ctrl = LeaderController(team_config(3, module), module)
    alloc = ThrustAllocator(module)
    cruise = TrajectoryBuilder().path([("line", 20.0, 0.0)], speed=0.5, ramp_s=4.0).build()
    table = FeedForwardTable.build(cruise, ctrl.model, alloc, ctrl.steady_team_map(), 0.1)
    f, sat = table.at(np.array([15.0]))  # cruising at 0.5 m/s: thrust balances drag only
    drag = ctrl.model.d11 * 0.5
    np.testing.assert_allclose(ctrl.B @ f[0], [drag / 3, 0.0, 0.0], atol=1e-6)
    assert not sat.any()
    f_end, _ = table.at(np.array([cruise.t[-1] + 1.0]))
    np.testing.assert_array_equal(f_end, np.zeros((1, 4)))  # at rest after the end
    sprint = TrajectoryBuilder().move(30.0, 0.0, 0.0, 5.0).build()  # 11 m/s peak: far beyond reach
    table = FeedForwardTable.build(sprint, ctrl.model, alloc, ctrl.steady_team_map(), 0.1)
    f, sat = table.at(np.array([2.5]))
    assert sat[0] and np.all(np.abs(f) <= module.thrust_max_n + 1e-9)


def test_feedforward_with_the_followers_lag_gives_the_leader_the_ramp_then_its_share(module):
    ctrl = LeaderController(team_config(3, module), module)
    lag = ctrl.feedforward_follower_lag()
    assert lag is not None  # the default: followers on the consensus law
    alloc = ThrustAllocator(module)
    cruise = TrajectoryBuilder().path([("line", 20.0, 0.0)], speed=0.5, ramp_s=4.0).build()
    steady = FeedForwardTable.build(cruise, ctrl.model, alloc, ctrl.steady_team_map(), 0.1)
    lagged = FeedForwardTable.build(cruise, ctrl.model, alloc, ctrl.steady_team_map(), 0.1, lag)
    # while the wrench the ramp needs rises, the followers lag and the leader is asked for more than
    # its steady share; as it falls (the speed levelling off) they lag the other way: less
    surge = lambda table, times: (ctrl.B @ table.at(np.asarray(times))[0].T)[0]  # noqa: E731
    assert np.all(surge(lagged, [0.5, 1.0, 1.5]) > surge(steady, [0.5, 1.0, 1.5]) + 0.05)
    assert np.all(surge(lagged, [3.0, 3.5]) < surge(steady, [3.0, 3.5]) - 0.05)
    # ... and at cruise, once they have, it is that share
    np.testing.assert_allclose(lagged.at(np.array([30.0]))[0], steady.at(np.array([30.0]))[0], atol=1e-4)
    assert not lagged.saturated.any()
    assert_team_model_total_is_the_reference(ctrl, cruise, lagged)


def assert_team_model_total_is_the_reference(ctrl, traj, table):
    """The total the NMPC's team model predicts for the table's thrusts is the reference's wrench
    wherever the leader can reach its share: H_1^T B f + F d_F with ocp's recursion from rest,
    d_F[k+1] = lambda d_F[k] + b_F B f[k]."""
    _, nu, nu_dot = traj.sample_many(table.t)
    tau_r = steady_wrench(ctrl.model, nu, nu_dot)
    lag = ctrl.feedforward_follower_lag()
    d_f = np.zeros(3)
    for k in range(table.t.size):
        wrench = ctrl.B @ table.thrusts_n[k]
        if not table.saturated[k]:
            np.testing.assert_allclose(lag.leader_map @ wrench + lag.followers_map @ d_f, tau_r[k], atol=1e-6)
        d_f = ctrl.team.pole * d_f + ctrl.team.input_gain * wrench


def test_feedforward_with_the_followers_lag_follows_what_the_leader_can_reach(module):
    """65 robots turning: the leader alone cannot make up for 64 followers taking up the torque
    over 6.5 s; its share is scaled into reach, and the modelled followers follow what it applies."""
    ctrl = LeaderController(team_config(65, module), module)
    turn = TrajectoryBuilder().hold(1.0).move(0.0, 0.0, math.pi / 8, 9.0).build()
    table = FeedForwardTable.build(turn, ctrl.model, ThrustAllocator(module), ctrl.steady_team_map(), 0.1,
                                   ctrl.feedforward_follower_lag())
    assert table.saturated.any() and not table.saturated.all()
    assert np.all(np.abs(table.thrusts_n) <= module.thrust_max_n + 1e-9)
    assert_team_model_total_is_the_reference(ctrl, turn, table)


def test_a_replacing_reference_starts_the_followers_lag_where_the_leader_believes_they_are(module):
    ctrl = LeaderController(team_config(3, module), module)
    t = np.arange(0.0, 10.0, 0.1)
    cruising = Trajectory(t, np.column_stack([0.5 * t, 0 * t, 0 * t]), np.tile([0.5, 0.0, 0.0], (t.size, 1)))
    steady = FeedForwardTable.build(cruising, ctrl.model, ThrustAllocator(module), ctrl.steady_team_map(), 0.1)
    first = lambda table: ctrl.B @ table.thrusts_n[0]  # noqa: E731
    from_rest = FeedForwardTable.build(cruising, ctrl.model, ThrustAllocator(module), ctrl.steady_team_map(), 0.1,
                                       ctrl.feedforward_follower_lag())
    assert first(from_rest)[0] > 2.5 * first(steady)[0]  # followers at rest: the leader pushes for three
    ctrl.follower_wrench = first(steady).copy()  # its running estimate: the followers already push their share
    settled = FeedForwardTable.build(cruising, ctrl.model, ThrustAllocator(module), ctrl.steady_team_map(), 0.1,
                                     ctrl.feedforward_follower_lag())
    # (the last sample is past the end, where the reference rests: the leader then holds them back)
    np.testing.assert_allclose(settled.thrusts_n[:-1], steady.thrusts_n[:-1], atol=1e-9)


def test_the_feedforward_uses_the_steady_share_without_lagging_followers(module):
    for baseline in ("oracle", "passive"):
        ctrl = LeaderController(team_config(3, module, **{"followers.baseline": baseline}), module)
        assert ctrl.feedforward_follower_lag() is None, baseline


def test_feedforward_of_a_leader_alone_at_an_offset_includes_its_moment(module):
    """The front module of three in series (0.9 m ahead of the centre) steering alone: its lateral
    force turns the structure too, so the torque it needs on a turn is tau_r,N - r_1 x F."""
    cfg = leader_config({"reference_source": "topic", "robots": 3, "structure_length_m": 2.7,
                         "structure_width_m": 0.45, "leader_offset_x_m": 0.9, "followers.baseline": "passive"})
    ctrl = LeaderController(cfg, module)
    turn = TrajectoryBuilder().path([("line", 2.0, 0.0), ("arc", 3.0, 2.0)], speed=0.2, ramp_s=2.0).build()
    table = FeedForwardTable.build(turn, ctrl.model, ThrustAllocator(module), ctrl.steady_team_map(), 0.1)
    t = 20.0  # on the arc, at speed
    f, sat = table.at(np.array([t]))
    _, nu, nu_dot = turn.sample_many(np.array([t]))
    tau_r = steady_wrench(ctrl.model, nu, nu_dot)[0]
    d1 = ctrl.B @ f[0]
    assert not sat[0] and abs(d1[1]) > 1e-3  # the turn needs a lateral force
    np.testing.assert_allclose([d1[0], d1[1], d1[2] + 0.9 * d1[1]], tau_r, atol=1e-6)


def test_reference_window_samples_the_horizon_and_wraps_the_heading():
    traj = TrajectoryBuilder((0.0, 0.0, 3.0)).move(1.0, 0.0, 0.4, 10.0).build()  # crosses +pi
    win = ReferenceWindow(traj, start_s=5.0, dt=0.1, steps=40, feedforward=None)
    before = win.at(4.0, psi_now=3.0)  # 1 s before the start: the first pose holds until t = 0
    np.testing.assert_allclose(before.q_ref[:11, :3], np.tile([0.0, 0.0, 3.0], (11, 1)), atol=1e-12)
    assert before.q_ref[-1, 0] > 0.01
    # the estimate reports -3.0 (= 3.28 - 2 pi): the window moves by -2 pi, no spin the long way
    w = win.at(5.0 + 7.0, psi_now=-3.0)
    assert abs(w.q_ref[0, 2] - (-3.0)) < math.pi
    assert np.all(np.diff(w.q_ref[:, 2]) >= 0.0)
    np.testing.assert_allclose(w.q_ref[0, :2], traj.sample(7.0).eta[:2])
    np.testing.assert_allclose(w.q_ref[-1, :2], traj.sample(11.0).eta[:2])  # 4 s later: at rest
    assert w.f_ref.shape == (40, 4) and not w.ff_unreachable.any()


def test_the_lead_in_takes_the_structure_from_where_it_is_to_the_first_pose_before_the_start():
    traj = TrajectoryBuilder((2.0, 1.0, 0.0)).move(1.0, 0.0, 0.0, 10.0).build()
    win = ReferenceWindow(traj, start_s=20.0, dt=0.1, steps=30, feedforward=None)
    here = np.array([2.8, 0.4, 2.0 * math.pi - 0.3])  # 0.3 rad off the first heading, on another branch
    assert win.lead_in_from(here, 10.6)
    first = win.at(10.6, psi_now=here[2]).q_ref
    np.testing.assert_allclose(first[0, :3], here, atol=1e-9)  # it starts where the structure is, at rest
    np.testing.assert_allclose(first[0, 3:], 0.0, atol=1e-9)
    assert np.linalg.norm(first[-1, :2] - here[:2]) > 0.01  # and moves towards the first pose
    arrived = 20.0 - LEAD_IN_SETTLE_S
    for t in (arrived, arrived + 1.0):  # on the first pose at rest from LEAD_IN_SETTLE_S before the start
        q = win.at(t, psi_now=here[2]).q_ref
        np.testing.assert_allclose(q[0, :3], [2.0, 1.0, 2.0 * math.pi], atol=1e-9)
        np.testing.assert_allclose(q[0, 3:], 0.0, atol=1e-9)
    across = win.at(19.5, psi_now=2.0 * math.pi).q_ref  # a window across the start joins the mission
    np.testing.assert_allclose(across[-1, :3], traj.sample(2.5).eta + [0.0, 0.0, 2.0 * math.pi], atol=1e-9)
    assert np.all(np.abs(np.diff(across[:, 2])) < 1e-9)
    # every sample between is a smooth move: no step in the reference the NMPC would have to close
    t = np.arange(10.6, 20.0, 0.1)
    poses = np.array([win.at(tk, psi_now=here[2]).q_ref[0, :3] for tk in t])
    assert np.max(np.abs(np.diff(poses, axis=0))) < 0.03


def test_no_lead_in_when_the_start_is_too_near():
    traj = TrajectoryBuilder((0.0, 0.0, 0.0)).move(1.0, 0.0, 0.0, 10.0).build()
    win = ReferenceWindow(traj, start_s=20.0, dt=0.1, steps=30, feedforward=None)
    assert not win.lead_in_from(np.array([1.0, 1.0, 0.0]), 20.0 - LEAD_IN_SETTLE_S - 0.5)
    np.testing.assert_allclose(win.at(18.0, psi_now=0.0).q_ref[0, :3], 0.0)  # the first pose holds


def test_after_the_manoeuvre_the_leader_plans_its_way_back_from_where_the_team_is(module):
    cfg = team_config(3, module)
    cfg = replace(cfg, followers=replace(cfg.followers, identification="manoeuvre"))
    ctrl = LeaderController(cfg, module)
    ctrl.set_reference(TrajectoryBuilder((0.0, 0.0, 0.0)).hold(5.0).build(), TEAM_MANOEUVRE.end_s + 10.0)
    away = np.array([0.9, -0.4, 0.2])
    k = int(round(TEAM_MANOEUVRE.end_s / cfg.period_s)) + 1  # the first period after the manoeuvre
    cmd = ctrl.step(k * cfg.period_ns, away, np.zeros(3), k * cfg.period_s)
    assert cmd.outcome != MANOEUVRE
    np.testing.assert_allclose(ctrl.reference.at(k * cfg.period_s, 0.2).q_ref[0, :3], away, atol=1e-9)
    # the plan's first poses stay near the structure: it tracks the way back, not a 1 m step
    assert np.linalg.norm(cmd.path[1, :2] - away[:2]) < 0.05
    # the way back has its feed-forward: mid-way the window asks for the thrust the move needs
    assert cfg.thrust_feedforward and ctrl.reference.lead_in_feedforward is not None
    mid = ctrl.reference.lead_in_from_s + 0.25 * (ctrl.reference.start_s - ctrl.reference.lead_in_from_s)
    assert np.abs(ctrl.reference.at(mid, 0.2).f_ref[0]).max() > 0.05


def test_controller_heading_stays_continuous_across_pi(module):
    ctrl = LeaderController(team_config(3, module), module)
    traj = TrajectoryBuilder((0.0, 0.0, math.pi - 0.05)).hold(5.0).build()
    ctrl.set_reference(traj, 0.0)
    for k, psi in enumerate([math.pi - 0.02, -math.pi + 0.02, math.pi - 0.01]):
        cmd = ctrl.step(k * ctrl.cfg.period_ns, np.array([0.0, 0.0, psi]), np.zeros(3), k * 0.1)
        # the predicted heading stays near +pi: the -pi reading was taken on the same branch
        assert abs(cmd.path[0, 2] - math.pi) < 0.1
        assert np.all(np.abs(cmd.thrusts_n) < 6.0)


def test_warm_start_needs_fewer_iterations_than_a_cold_start(module):
    ctrl = LeaderController(team_config(3, module, tol_dual=1e-8, tol_primal=1e-9), module)
    traj = TrajectoryBuilder().move(2.0, 1.0, 0.5, 10.0).build()
    ctrl.set_reference(traj, 0.0)
    sim = SimulatedTeam(ctrl.model, ctrl.model, module, 3, "consensus", 0.1, np.zeros(6))
    warm = []
    for k in range(30):
        cmd = ctrl.step(k * ctrl.cfg.period_ns, sim.q[:3], sim.q[3:], k * 0.1)
        sim.step(cmd.thrusts_n)
        warm.append(cmd.nmpc.iterations)
    ctrl.nmpc.reset()
    cold = ctrl.step(30 * ctrl.cfg.period_ns, sim.q[:3], sim.q[3:], 3.0)
    assert cold.outcome == "solved"
    assert np.median(warm[1:]) < cold.nmpc.iterations


def test_closed_loop_is_bit_identical_run_to_run(module):
    """Lockstep reproducibility: nothing but the inputs (no wall clock, no hidden state) decides a
    command, so two runs agree bit for bit."""
    cfg = team_config(3, module)
    traj = TrajectoryBuilder().move(1.0, 0.5, 0.3, 4.0).build()
    first = run_closed_loop(cfg, module, traj, 4.0, team="consensus")
    second = run_closed_loop(cfg, module, traj, 4.0, team="consensus")
    assert np.array_equal(first.thrusts_n, second.thrusts_n) and np.array_equal(first.q, second.q)
    assert np.any(first.thrusts_n != 0.0)


def test_diagnostics_report_holds_failures_and_unreachable_references(module):
    ctrl = LeaderController(team_config(3, module, max_iter=1, tol_dual=1e-12, tol_primal=1e-12), module)
    ctrl.set_reference(TrajectoryBuilder().move(30.0, 0.0, 0.0, 5.0).build(), 0.0)  # far beyond reach
    cmd = ctrl.step(0, np.zeros(3), np.zeros(3), 0.0)
    statuses = {s.concern: s for s in leader_statuses(ctrl, cmd, [2.0, 3.0], {"reference": 2}, "topic")}
    assert statuses["nmpc"].level == ERROR and statuses["nmpc"].value("safe_holds") == "1"
    assert statuses["nmpc"].value("solve_ms_median") == "2.5"
    assert statuses["reference"].value("rejected_count") == "2"
    assert statuses["actuation"].level == WARN and float(statuses["actuation"].value("ff_unreachable_fraction")) > 0
    disturbance = statuses["disturbance"]
    assert disturbance.level == OK and disturbance.value("model") == "wrench"  # far from its bound
    assert float(disturbance.value("force_x_n")) == ctrl.disturbance_estimate[0]
    assert all(k.endswith(("_s", "_ms", "_n", "_nm", "_count", "_fraction", "_holds", "_stamps")) or k in (
        "solver", "team_model", "iterations", "status", "outcome", "cost", "solves", "failures", "model",
        "consecutive_failures", "fallback_plan_steps", "failure_statuses", "commands", "source", "digest",
        "solve_ms_median", "solve_ms_max") for s in statuses.values() for k in s.keys())


def cfg_values(cfg):
    """The parameter values a config was built from (the followers' variant under followers.*)."""
    values = {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(cfg).items() if k != "followers"}
    return values | {f"followers.{k}": v for k, v in vars(cfg.followers).items()}


def test_the_composite_nmpc_model_is_the_rigid_body_of_the_layout(module):
    """Followers on the modules model reproduce the composite rigid body: the leader builds it
    from N and the layout's second moments alone (what the team plan gives it)."""
    from roboat_model.layout import parse_layout
    from roboat_model.structure import composite_structure_model

    layout = parse_layout("canal65")
    dims = layout.dims(module)
    moments = list(layout.second_moments(module))
    cfg = leader_config({"reference_source": "topic", "robots": 65, "structure_length_m": dims.length_m,
                         "structure_width_m": dims.width_m, "structure_second_moments_m2": moments,
                         "followers.model": "modules", "followers.baseline": "oracle"})
    assert LeaderController(cfg, module).model == composite_structure_model(module, layout)
    paper = LeaderController(leader_config(cfg_values(cfg) | {"followers.model": "paper_corrected"}), module).model
    assert paper.d11 < composite_structure_model(module, layout).d11 / 5  # the paper's drag: the front row only
