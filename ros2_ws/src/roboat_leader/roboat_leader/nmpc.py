"""The receding-horizon loop around the leader's OCP (``roboat_leader.ocp``): warm start, status
handling, fallback. Notation as in ``ocp``: q = [x, y, psi, u, v, r] of the centre of mass,
f = the leader's four thruster forces.

Each period: solve from q(t_k) with the reference window; the first thrust of the plan is applied.

* Warm start: the previous solution shifted by one period (primal and multipliers; the last
  stage is repeated, its state propagated), so a solve usually needs one or two iterations.
  Without a usable previous solution (start, after a hold) the guess is the reference window
  itself with the feed-forward thrusts.
* Status: a solve counts only when the solver reports success and returns finite values within
  the thrust limits. A limited (iteration cap) or failed solve falls back to the previous good
  plan, shifted (its next thrust), for at most ``max_fallback_steps`` periods and never beyond
  its horizon; then to the safe hold, zero thrust. Every outcome is counted.

Nothing here reads a clock that influences a result: the solve time is measured for reporting
only, and no solver option limits wall time, so a lockstep run stays reproducible.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from roboat_leader.ocp import ND, NU, OcpSpec, Transcription
from roboat_model.vessel import Dof3Model

SOLVED, FALLBACK, HOLD = "solved", "fallback_plan", "hold"


@dataclass(frozen=True)
class NmpcResult:
    thrusts_n: np.ndarray  # the 4 thrusts to apply now [N]
    outcome: str  # SOLVED | FALLBACK | HOLD
    solver_status: str  # the solver's own return status ("" when it was not called)
    iterations: int
    solve_ms: float  # wall time of the solver call (reporting only)
    cost: float  # the paper's cost (not divided by N) of the plan; nan without a plan
    states: np.ndarray  # (H+1) x 6 predicted centre-of-mass states of the plan applied (0 x 6 on hold)
    thrusts_plan_n: np.ndarray  # H' x 4 remaining thrust plan (0 x 4 on hold)


@dataclass
class NmpcCounters:
    solves: int = 0
    solved: int = 0
    failures: int = 0  # solves that did not count (limited, failed, non-finite)
    consecutive_failures: int = 0
    fallback_steps: int = 0
    holds: int = 0
    statuses: Counter[str] = field(default_factory=Counter)  # solver return status of every failure


@dataclass
class _Plan:
    """The last good solution, and how many periods ago it was computed."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    age: int = 0


class Nmpc:
    def __init__(self, model: Dof3Model, thrust_matrix: np.ndarray, spec: OcpSpec,
                 max_fallback_steps: int = 10) -> None:
        self.spec = spec
        self.ocp = Transcription(model, thrust_matrix, spec)
        self.max_fallback_steps = min(int(max_fallback_steps), spec.steps - 1)
        self.counters = NmpcCounters()
        self.last_exception = ""
        self._plan: _Plan | None = None

    def reset(self) -> None:
        """Forget the previous plan (after a hold: it no longer describes what happened)."""
        self._plan = None

    def solve(self, x0: np.ndarray, q_ref: np.ndarray, f_ref: np.ndarray,
              disturbance: np.ndarray | None = None, previous_thrust: np.ndarray | None = None) -> NmpcResult:
        """x0: the centre-of-mass state q(t_k), followed by the modelled followers' wrench d_F
        when the OCP models them; q_ref (H+1) x 6; f_ref H x 4; ``disturbance``: the estimated
        unmodelled wrench d on the structure (zero if None), held over the horizon;
        ``previous_thrust``: the thrusts applied in the period just ended (zero if None), from
        which the thrust-change term measures the first move."""
        d = np.zeros(ND) if disturbance is None else np.asarray(disturbance, dtype=float)
        self.counters.solves += 1
        x0 = np.asarray(x0, dtype=float)
        f_prev = np.zeros(NU) if previous_thrust is None else np.asarray(previous_thrust, dtype=float)
        inputs_ok = bool(np.all(np.isfinite(x0)) and np.all(np.isfinite(q_ref)) and np.all(np.isfinite(f_ref))
                         and np.all(np.isfinite(d)) and np.all(np.isfinite(f_prev)))
        if not inputs_ok:
            return self._fail("non_finite_input", 0, 0.0)
        w0, lam_x0, lam_g0 = self._guess(x0, q_ref, f_ref, d)
        p = self.ocp.params(x0, q_ref, f_ref, d, f_prev)
        started = time.perf_counter()
        lbx, ubx = self.ocp.bounds(x0)
        try:
            sol = self.ocp.solver(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0, lam_x0=lam_x0, lam_g0=lam_g0)
        except RuntimeError as err:  # a solver that throws (e.g. a factorisation breaking down) is a failed solve
            self.last_exception = str(err).strip().splitlines()[-1][:200]
            return self._fail("solver_exception", 0, (time.perf_counter() - started) * 1e3)
        solve_ms = (time.perf_counter() - started) * 1e3
        stats = self.ocp.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        w = np.asarray(sol["x"], dtype=float).ravel()
        lam_x = np.asarray(sol["lam_x"], dtype=float).ravel()
        lam_g = np.asarray(sol["lam_g"], dtype=float).ravel()
        states, thrusts = self.ocp.unpack(w)
        finite = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(lam_x)) and np.all(np.isfinite(lam_g)))
        within = finite and bool(np.all(np.abs(thrusts) <= self.spec.thrust_max_n * (1.0 + 1e-6)))
        if not (bool(stats.get("success", False)) and within):
            return self._fail(status if finite else f"{status}/non_finite", iterations, solve_ms)
        self._plan = _Plan(w, lam_x, lam_g)
        self.counters.solved += 1
        self.counters.consecutive_failures = 0
        thrusts = np.clip(thrusts, -self.spec.thrust_max_n, self.spec.thrust_max_n)
        cost = float(np.asarray(sol["f"]).ravel()[0]) * self.spec.robots
        return NmpcResult(thrusts[0].copy(), SOLVED, status, iterations, solve_ms, cost, states, thrusts)

    # -- fallback ------------------------------------------------------------------------------
    def _fail(self, status: str, iterations: int, solve_ms: float) -> NmpcResult:
        c = self.counters
        c.failures += 1
        c.consecutive_failures += 1
        c.statuses[status] += 1
        plan = self._plan
        if plan is not None and plan.age + 1 <= self.max_fallback_steps:
            plan.age += 1
            states, thrusts = self.ocp.unpack(plan.w)
            states, thrusts = states[plan.age:], thrusts[plan.age:]
            c.fallback_steps += 1
            f = np.clip(thrusts[0], -self.spec.thrust_max_n, self.spec.thrust_max_n)
            return NmpcResult(f, FALLBACK, status, iterations, solve_ms, float("nan"), states, thrusts)
        self._plan = None
        c.holds += 1
        return NmpcResult(np.zeros(NU), HOLD, status, iterations, solve_ms, float("nan"),
                          np.zeros((0, self.ocp.nx)), np.zeros((0, NU)))

    # -- warm start ----------------------------------------------------------------------------
    def _guess(self, x0: np.ndarray, q_ref: np.ndarray, f_ref: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, ...]:
        plan = self._plan
        if plan is None:
            states = np.hstack([q_ref, np.tile(x0[q_ref.shape[1]:], (q_ref.shape[0], 1))])
            states[0] = x0
            w = self.ocp.pack(states, np.clip(f_ref, -self.spec.thrust_max_n, self.spec.thrust_max_n))
            return w, np.zeros(self.ocp.nw), np.zeros(self.ocp.ng)
        shift = plan.age + 1
        w = self._shift_primal(plan.w, shift, d)
        w[:self.ocp.nx] = x0
        lam_x = self._shift_stages(plan.lam_x, shift, zero_tail=True)
        # q_0 is fixed by its bounds; their multiplier is minus the multiplier of the gap that led to
        # the state now at stage 0 (stationarity of the Lagrangian at that state).
        nx = self.ocp.nx
        lam_x[:nx] = -plan.lam_g[nx * (shift - 1):nx * shift]
        return w, lam_x, self._shift_rows(plan.lam_g, shift)

    def _shift_primal(self, w: np.ndarray, shift: int, d: np.ndarray) -> np.ndarray:
        states, thrusts = self.ocp.unpack(w)
        h = self.spec.steps
        states = np.vstack([states[shift:], np.repeat(states[-1:], shift, axis=0)])
        thrusts = np.vstack([thrusts[shift:], np.repeat(thrusts[-1:], shift, axis=0)])
        for k in range(h + 1 - shift, h + 1):  # the repeated tail: keep it dynamically consistent
            states[k] = self.ocp.propagate(states[k - 1], thrusts[k - 1], d)
        return self.ocp.pack(states, thrusts)

    def _shift_stages(self, lam: np.ndarray, shift: int, zero_tail: bool) -> np.ndarray:
        h = self.spec.steps
        stage = self.ocp.stage
        body = lam[:stage * h].reshape(h, stage)
        body = np.vstack([body[shift:], np.repeat(body[-1:], shift, axis=0)])
        tail = np.zeros(self.ocp.nx) if zero_tail else lam[stage * h:]
        return np.concatenate([body.ravel(), tail])

    def _shift_rows(self, lam_g: np.ndarray, shift: int) -> np.ndarray:
        rows = lam_g.reshape(-1, self.ocp.nx)
        return np.vstack([rows[shift:], np.repeat(rows[-1:], shift, axis=0)]).ravel()
