"""The leader's optimal control problem (paper eqs. ObjectiveFunction..StageCostFunction), transcribed
once into a CasADi NLP solver.

  state   q = [x, y, psi, u, v, r]  of the STRUCTURE'S centre of mass (eta, nu; Fossen)
  input   f = [f1, f2, f3, f4]      the leader's thruster forces, |f_i| <= f_max
  model   q_{k+1} = F(q_k, f_k)     RK4 (roboat_model.casadi_model.rk4_map) of eq. MPCdynamics:
          kinematics (eq. kinematicequation) + the structure model M_g, C_g, D_g (eq. NRobotDynamics)
          driven by the wrench of the team model (``roboat_leader.team_model``) plus the estimated
          unmodelled wrench d (``roboat_leader.disturbance``, constant over the horizon):
          tau = H_1^T B f + d (the leader alone), N B f + d (followers applying the leader's
          wrench at once), or, with the followers' consensus lag, the state grows by their common
          wrench d_F (3), held over each period like the followers hold theirs, and the followers'
          law reads d in the measured wrench as it reads the leader's:
              tau_k = H_1^T B f_k + F d_F,k + d,   d_F,k+1 = lambda d_F,k + b_F (B f_k + d)
  cost    sum_{k<H} e_k' Q e_k + (f_k - f_ref_k)' R (f_k - f_ref_k) + e_H' Q_N e_H,
          e = q - q_r,  Q = N Q_m,  R = R_m,  Q_N = N Q_Nm   (eq. StageCostFunction; f_ref = 0 is
          the paper's cost, f_ref = the feed-forward removes the steady offset)
          + (f_0 - f_prev)' S (f_0 - f_prev), S = N S_m (our addition, ``thrust_change_weight``):
          f_prev, a parameter, is the thrust applied in the period just ended, so the move the
          leader is about to make costs its size. Only the first move: it is the one applied, and
          the one the estimate's noise moves from period to period; the rest of the plan is
          solved again next period. The Hessian stays diagonal (S adds to f_0's), so the QP keeps
          its size and structure. A penalty on every f_k - f_{k-1} couples consecutive stages: it
          needs the previous thrust as 4 more states for HPIPM's stage-wise QP, and made the QPs
          8x slower at N = 65 (docs/results.md, 2026-12-18). S = 0: the cost as it was.

The integral of eq. ObjectiveFunction is discretised as ACADO (the paper's solver) does: a sum over
the H grid points, without a dt factor. The solver sees the cost divided by N (same minimiser) so its
stationarity tolerance means the same thing for every team size.

Multiple shooting, variables interleaved stage by stage w = [q_0, f_0, q_1, f_1, ..., q_H], the
constraints q_{k+1} - F(q_k, f_k) = 0 in the same order and q_0 fixed by its bounds: the layout that
FATROP's structure detection (it rejects the opposite sign) and HPIPM's stage-wise QPs need; the
other solvers do not mind.
Parameters p = [q(t_k), q_r (row per stage), f_ref (row per stage), d, f_prev], so the reference
varies over the whole horizon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from roboat_model.casadi_model import rk4_map, structure_ode
from roboat_model.vessel import Dof3Model

from roboat_leader.team_model import (
    InstantFollowers, LaggedFollowers, LeaderAlone, TeamModel, followers_wrench_map, offset_wrench_map,
)

NQ, NU = 6, 4  # centre-of-mass state, thrusts
NZ = 3  # modelled followers' common wrench d_F
ND = 3  # the estimated unmodelled wrench d on the structure (a parameter)


@dataclass(frozen=True)
class SolverSpec:
    name: str = "sqp"  # sqp | sqp_exact | fatrop | ipopt
    qpsol: str = "hpipm"  # QP solver of the sqp solvers: hpipm | qrqp
    max_iter: int = 20
    tol_primal: float = 1e-6
    tol_dual: float = 1e-2


@dataclass(frozen=True)
class OcpSpec:
    steps: int  # H
    dt: float  # control period [s]
    q_diag: tuple[float, ...]  # Q = N Q_m
    r_diag: tuple[float, ...]  # R = R_m
    qn_diag: tuple[float, ...]  # Q_N = N Q_Nm
    robots: int  # N: the cost is divided by N for the solver
    thrust_max_n: float
    team: TeamModel = LeaderAlone()  # what the followers add in the prediction
    leader_offset: tuple[float, float] = (0.0, 0.0)  # r_1 [m]: where the leader's force acts
    solver: SolverSpec = SolverSpec()
    rk4_substeps: int = 1
    change_diag: tuple[float, ...] = ()  # S on f_0 - f_prev (per thruster); () or zeros: no such term

    @property
    def penalises_change(self) -> bool:
        """True when the cost has the thrust-change term."""
        return any(s > 0.0 for s in self.change_diag)

    @property
    def lagged(self) -> LaggedFollowers | None:
        """The followers' common mode when the NMPC carries it as a state, else None."""
        return self.team if isinstance(self.team, LaggedFollowers) else None

    @property
    def nx(self) -> int:
        return NQ + (NZ if self.lagged else 0)


def _solver_options(spec: OcpSpec, nlp: dict[str, Any], ng: int) -> tuple[str, dict[str, Any]]:
    quiet = {"print_time": False}
    solver = spec.solver
    if solver.name in ("sqp", "sqp_exact"):
        if solver.qpsol == "hpipm":
            h, nx = spec.steps, spec.nx
            qp = {"qpsol": "hpipm", "qpsol_options": {
                "N": h, "nx": [nx] * (h + 1), "nu": [NU] * h + [0], "ng": [0] * (h + 1), "error_on_fail": False,
                "hpipm": {"mode": "speed", "iter_max": 50}}}
        else:
            qp = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False,
                                                     "error_on_fail": False}}
        opts = quiet | qp | {
            "print_header": False, "print_iteration": False, "print_status": False,
            "max_iter": solver.max_iter, "tol_pr": solver.tol_primal, "tol_du": solver.tol_dual,
        }
        if solver.name == "sqp":
            # Gauss-Newton: the Hessian of the (quadratic) cost alone. Constant, positive definite
            # with R > 0, and it drops the dynamics' curvature, which a tracking problem barely needs.
            w, p = nlp["x"], nlp["p"]
            lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", ng)
            hess = ca.triu(ca.hessian(nlp["f"], w)[0])
            opts["hess_lag"] = ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [lam_f * hess],
                                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        else:
            opts["convexify_strategy"] = "regularize"
        return "sqpmethod", opts
    if solver.name == "fatrop":
        return "fatrop", quiet | {
            "structure_detection": "auto", "equality": [True] * ng, "expand": True,
            "fatrop": {"print_level": 0, "max_iter": solver.max_iter, "tol": solver.tol_dual, "mu_init": 1e-2},
        }
    if solver.name == "ipopt":
        return "ipopt", quiet | {
            "expand": True,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": solver.max_iter, "tol": solver.tol_dual,
                      "constr_viol_tol": solver.tol_primal, "warm_start_init_point": "yes", "mu_init": 1e-3,
                      "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6},
        }
    raise ValueError(f"unknown solver {solver.name!r}")


class Transcription:
    """The NLP of one (model, spec), its solver (built once) and the packing of its vectors."""

    def __init__(self, model: Dof3Model, thrust_matrix: np.ndarray, spec: OcpSpec) -> None:
        self.spec = spec
        self.nx = nx = spec.nx
        self.stage = stage = nx + NU
        h = spec.steps
        self.step = _discrete_model(model, np.asarray(thrust_matrix, dtype=float), spec)
        w = ca.SX.sym("w", stage * h + nx)
        p = ca.SX.sym("p", nx + NQ * (h + 1) + NU * h + ND + NU)
        _, q_ref, f_ref, d, f_prev = self._split_params(p)
        xs = [w[stage * k:stage * k + nx] for k in range(h + 1)]
        us = [w[stage * k + nx:stage * (k + 1)] for k in range(h)]
        n = float(spec.robots)
        q_w = ca.DM(np.asarray(spec.q_diag) / n)
        r_w = ca.DM(np.asarray(spec.r_diag) / n)
        qn_w = ca.DM(np.asarray(spec.qn_diag) / n)
        cost, gaps = 0, []
        for k in range(h):
            e, du = xs[k][:NQ] - q_ref[k], us[k] - f_ref[k]
            cost += ca.dot(q_w * e, e) + ca.dot(r_w * du, du)
            if k == 0 and spec.penalises_change:
                move = us[0] - f_prev
                cost += ca.dot(ca.DM(np.asarray(spec.change_diag, dtype=float) / n) * move, move)
            gaps.append(xs[k + 1] - self.step(xs[k], us[k], d))
        e = xs[h][:NQ] - q_ref[h]
        cost += ca.dot(qn_w * e, e)
        g = ca.vertcat(*gaps)
        nlp = {"x": w, "f": cost, "g": g, "p": p}
        plugin, opts = _solver_options(spec, nlp, g.shape[0])
        self.solver = ca.nlpsol(f"leader_nmpc_{spec.solver.name}", plugin, nlp, opts)
        self.nw, self.ng = w.shape[0], g.shape[0]
        bound = np.r_[np.full(nx, np.inf), np.full(NU, spec.thrust_max_n)]
        self._ubx = np.r_[np.tile(bound, h), np.full(nx, np.inf)]

    def bounds(self, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lbx, ubx): the thrust limits, and q_0 fixed to the current state."""
        ubx = self._ubx.copy()
        ubx[:self.nx] = x0
        lbx = -self._ubx
        lbx[:self.nx] = x0
        return lbx, ubx

    def _split_params(self, p: ca.SX) -> tuple[ca.SX, list[ca.SX], list[ca.SX], ca.SX, ca.SX]:
        h, nx = self.spec.steps, self.nx
        x0 = p[0:nx]
        base = nx
        q_ref = [p[base + NQ * k:base + NQ * (k + 1)] for k in range(h + 1)]
        base += NQ * (h + 1)
        f_ref = [p[base + NU * k:base + NU * (k + 1)] for k in range(h)]
        base += NU * h
        return x0, q_ref, f_ref, p[base:base + ND], p[base + ND:base + ND + NU]

    def params(self, x0: np.ndarray, q_ref: np.ndarray, f_ref: np.ndarray, d: np.ndarray,
               f_prev: np.ndarray | None = None) -> np.ndarray:
        """p; ``f_prev``: the thrust applied in the period just ended (zero if None; only the
        thrust-change term reads it)."""
        prev = np.zeros(NU) if f_prev is None else np.asarray(f_prev, dtype=float).ravel()
        return np.concatenate([np.asarray(x0, dtype=float).ravel(), np.asarray(q_ref, dtype=float).ravel(),
                               np.asarray(f_ref, dtype=float).ravel(), np.asarray(d, dtype=float).ravel(), prev])

    def pack(self, states: np.ndarray, thrusts: np.ndarray) -> np.ndarray:
        """Interleave (H+1) x nx states and H x 4 thrusts into w."""
        h = self.spec.steps
        body = np.hstack([states[:h], thrusts]).ravel()
        return np.concatenate([body, states[h]])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = self.spec.steps
        w = np.asarray(w, dtype=float).ravel()
        body = w[:self.stage * h].reshape(h, self.stage)
        states = np.vstack([body[:, :self.nx], w[self.stage * h:][None, :]])
        return states, body[:, self.nx:].copy()

    def propagate(self, x: np.ndarray, f: np.ndarray, d: np.ndarray | None = None) -> np.ndarray:
        """One period of the prediction model from x with thrusts f and the unmodelled wrench d."""
        return np.asarray(self.step(x, f, np.zeros(ND) if d is None else d), dtype=float).ravel()


def _discrete_model(model: Dof3Model, thrust_matrix: np.ndarray, spec: OcpSpec) -> ca.Function:
    """x_{k+1} = F(x_k, f_k, d) over one period, for the spec's team model.

    The leader's wrench acts at its offset r_1, so it turns the structure by r_1 x F_1 too (a
    leader at the front of the 65-robot structure, 4 m ahead of its centre, steers mostly that
    way). With every robot applying the same wrench those moments cancel (sum r_i = 0); the
    lagged followers' common force acts, summed, at -r_1. d is a wrench about the centre of mass.
    """
    b = ca.DM(thrust_matrix)
    team = spec.team
    lagged = spec.lagged
    if isinstance(team, InstantFollowers) and team.robots > 1:
        leader = ca.DM(team.robots * thrust_matrix)
    else:
        leader = ca.DM(offset_wrench_map(spec.leader_offset)) @ b
    ode = structure_ode(model)
    nz = NZ if lagged else 0
    q, u = ca.SX.sym("q", NQ), ca.SX.sym("u", NU + nz + ND)
    tau = leader @ u[:NU] + u[NU + nz:]
    if lagged:
        # the followers' wrench is an input held over the period, as they hold theirs
        tau = tau + ca.DM(followers_wrench_map(spec.leader_offset, lagged.followers)) @ u[NU:NU + nz]
    driven = ca.Function("structure_driven", [q, u], [ode(q, tau)], ["q", "u"], ["q_dot"])
    rigid = rk4_map(driven, spec.dt, spec.rk4_substeps)
    x, f, d = ca.SX.sym("x", spec.nx), ca.SX.sym("f", NU), ca.SX.sym("d", ND)
    q_next = rigid(x[:NQ], ca.vertcat(f, x[NQ:], d))
    if lagged:
        # then d_F moves one period along the consensus common mode; the followers' law reads the
        # leader's wrench and the unmodelled one alike in the measured motion
        q_next = ca.vertcat(q_next, lagged.pole * x[NQ:] + lagged.input_gain * (b @ f + d))
    return ca.Function("leader_prediction", [x, f, d], [q_next], ["x", "f", "d"], ["x_next"])
