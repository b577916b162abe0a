"""Status handling: a failed or limited solve falls back to the shifted previous plan, then to
the safe hold (zero thrust); every outcome is counted; outputs are always finite and in limits.
The leader holds on an invalid or stale estimate and without a reference."""

import math

import numpy as np
import pytest

from roboat_testbed.bench.nmpc import team_config
from roboat_testbed.leader_loop import SimulatedTeam, run_closed_loop
from roboat_leader.leader_core import LeaderController
from roboat_leader.nmpc import FALLBACK, HOLD, SOLVED
from roboat_model.trajectory import TrajectoryBuilder

TRAJ = TrajectoryBuilder().hold(0.5).move(2.0, 1.0, 0.0, 8.0).move(0.0, 0.0, math.pi / 2, 8.0).build()


def _controller(module, **overrides):
    ctrl = LeaderController(team_config(3, module, **overrides), module)
    ctrl.set_reference(TRAJ, 0.0)
    return ctrl


def _window(ctrl, k, q):
    w = ctrl.reference.at(k * ctrl.cfg.period_s, q[2])
    return np.r_[q, ctrl.follower_wrench], w.q_ref, w.f_ref


def test_failed_solves_use_the_shifted_plan_then_hold(module):
    ctrl = _controller(module, max_fallback_steps=5)
    nmpc = ctrl.nmpc
    sim = SimulatedTeam(ctrl.model, ctrl.model, module, 3, "consensus", ctrl.cfg.period_s, np.zeros(6))
    for k in range(30):  # well into the first move: the plan's thrusts are non-zero and vary
        x0, q_ref, f_ref = _window(ctrl, k, sim.q)
        good = nmpc.solve(x0, q_ref, f_ref)
        assert good.outcome == SOLVED
        sim.step(good.thrusts_n)
    plan = good.thrusts_plan_n
    assert np.max(np.abs(plan[1:6] - plan[0])) > 1e-3  # the shift below is observable
    outcomes = []
    for j in range(1, 9):
        x0, q_ref, f_ref = _window(ctrl, 30 + j, sim.q)
        res = nmpc.solve(x0 * np.nan, q_ref, f_ref)  # a NaN initial state: the solve cannot count
        outcomes.append(res.outcome)
        assert np.all(np.isfinite(res.thrusts_n))
        assert np.all(np.abs(res.thrusts_n) <= module.thrust_max_n)
        if j <= 5:
            np.testing.assert_array_equal(res.thrusts_n, plan[j])  # the plan, shifted by j periods
        else:
            np.testing.assert_array_equal(res.thrusts_n, np.zeros(4))
    assert outcomes == [FALLBACK] * 5 + [HOLD] * 3
    c = nmpc.counters
    assert (c.failures, c.consecutive_failures, c.fallback_steps, c.holds) == (8, 8, 5, 3)
    assert c.statuses["non_finite_input"] == 8
    # and it recovers: the next good state solves again (cold start after the hold)
    x0, q_ref, f_ref = _window(ctrl, 40, sim.q)
    assert nmpc.solve(x0, q_ref, f_ref).outcome == SOLVED
    assert nmpc.counters.consecutive_failures == 0


@pytest.mark.parametrize("solver", ["sqp", "ipopt"])
def test_iteration_limit_counts_as_failure_and_holds_safely(module, solver):
    """max_iter = 1 with an unreachable tolerance: every solve is limited. Without a good plan to
    fall back on, the leader holds zero thrust: finite, within limits, counted."""
    cfg = team_config(3, module, solver=solver, max_iter=1, tol_dual=1e-12, tol_primal=1e-12)
    res = run_closed_loop(cfg, module, TRAJ, 2.0, team="consensus")
    assert set(res.outcomes) == {HOLD}
    assert np.all(np.isfinite(res.thrusts_n)) and np.all(res.thrusts_n == 0.0)


def test_limited_solve_status_is_recorded(module):
    ctrl = _controller(module, max_iter=1, tol_dual=1e-12, tol_primal=1e-12)
    q = np.zeros(6)
    for k in range(3):
        cmd = ctrl.step(k * ctrl.cfg.period_ns, q[:3], q[3:], k * ctrl.cfg.period_s)
        assert cmd.outcome == HOLD and cmd.hold_reason == "solver"
    c = ctrl.nmpc.counters
    assert c.failures == 3 and c.holds == 3
    assert sum(c.statuses.values()) == 3
    assert all(status.lower().startswith("maximum") for status in c.statuses)


def test_invalid_stale_and_missing_reference_hold_with_zero_thrust(module):
    ctrl = LeaderController(team_config(3, module), module)
    period = ctrl.cfg.period_ns
    cmd = ctrl.step(0, np.zeros(3), np.zeros(3), 0.0)
    assert (cmd.outcome, cmd.hold_reason) == (HOLD, "no_reference")
    ctrl.set_reference(TRAJ, 0.0)
    cmd = ctrl.step(period, np.array([np.nan, 0.0, 0.0]), np.zeros(3), 0.1)
    assert (cmd.hold_reason, cmd.stamp_ns) == ("invalid_estimate", period)
    cmd = ctrl.step(2 * period, np.zeros(3), np.zeros(3), 0.2 + ctrl.cfg.estimate_timeout_s + 0.01)
    assert cmd.hold_reason == "stale_estimate"
    for cmd in (cmd,):
        assert np.all(cmd.thrusts_n == 0.0) and np.all(cmd.wrench == 0.0) and cmd.path.shape == (0, 3)
    assert ctrl.step(2 * period, np.zeros(3), np.zeros(3), 0.2) is None  # period already commanded
    assert ctrl.step(period, np.zeros(3), np.zeros(3), 0.2) is None
    assert ctrl.stats.ignored_old_stamps == 2
    cmd = ctrl.step(3 * period, np.zeros(3), np.zeros(3), 0.3)
    assert cmd.outcome == SOLVED and cmd.path.shape == (ctrl.cfg.horizon_steps + 1, 3)
    assert dict(ctrl.stats.holds) == {"no_reference": 1, "invalid_estimate": 1, "stale_estimate": 1}


def test_nan_estimate_in_closed_loop_holds_one_period_then_recovers(module):
    cfg = team_config(3, module)
    res = run_closed_loop(cfg, module, TRAJ, 6.0, team="consensus", corrupt={30: "nan", 31: "nan"})
    assert res.outcomes[30:32] == [HOLD, HOLD]
    assert np.all(res.thrusts_n[30:32] == 0.0)
    assert set(res.outcomes[32:]) == {SOLVED}
    assert np.all(np.isfinite(res.thrusts_n))
    assert res.position_errors.max() < 0.1


def test_a_solver_that_throws_is_a_failed_solve(module):
    ctrl = _controller(module)
    q = np.zeros(6)
    assert ctrl.step(0, q[:3], q[3:], 0.0).outcome == SOLVED

    def throws(**_kwargs):
        raise RuntimeError("Error in Function::call\n.../nlpsol.cpp: An exception was raised in the solver.")

    ctrl.nmpc.ocp.solver = throws
    cmd = ctrl.step(ctrl.cfg.period_ns, q[:3], q[3:], 0.1)
    assert cmd.outcome == FALLBACK and np.all(np.isfinite(cmd.thrusts_n))
    assert ctrl.nmpc.counters.statuses["solver_exception"] == 1
    assert "exception was raised" in ctrl.nmpc.last_exception
