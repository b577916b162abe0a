"""The leader's optimal control problem (paper eqs. ObjectiveFunction..StageCostFunction), transcribed
once into a CasADi NLP solver.

  state   q = [x, y, psi, u, v, r]  of the STRUCTURE'S centre of mass (eta, nu; Fossen)
  input   f = [f1, f2, f3, f4]      the leader's thruster forces, |f_i| <= f_max
  model   q_{k+1} = F(q_k, f_k)     RK4 (roboat_model.casadi_model.rk4_map) of eq. MPCdynamics:
          kinematics (eq. kinematicequation) + the structure model M_g, C_g, D_g (eq. NRobotDynamics,
          roboat_model.structure.paper_structure_model) driven by tau = share * B f
          (share = N: every robot applies the leader's wrench, as consensus converges to; 1: the
          leader alone). With modelled followers (team model "consensus") the state grows by their
          common wrench d_F (3), held over each period like the followers hold theirs:
              tau_k = B f_k + (N - 1) d_F,k,   d_F,k+1 = lambda d_F,k + (1 - lambda) B f_k
          (the consensus law's discrete common mode; lambda from ``LeaderConfig.follower_pole``).
          Optionally (``moment_state``, the leader's follower_moment_lag_s > 0) one more: the yaw
          moment m of the followers' answers to a rotation, lagging m_inst = kappa_m r_dot + kappa_d r,
              m_k+1 = a m_k + (1 - a) alpha m_inst,k+1,   tau_k += [0, 0, m_k],
              d_F,k+1 += b_F [0, 0, m_k - m_inst,k+1]   (their yaw rows subtract m_inst at once)
  cost    sum_{k<H} e_k' Q e_k + (f_k - f_ref_k)' R (f_k - f_ref_k) + e_H' Q_N e_H,
          e = q - q_r,  Q = N Q_m,  R = R_m,  Q_N = N Q_Nm   (eq. StageCostFunction; f_ref = 0 is
          the paper's cost, f_ref = the feed-forward removes the steady offset)

The integral of eq. ObjectiveFunction is discretised as ACADO (the paper's solver) does: a sum over
the H grid points, without a dt factor. The solver sees the cost divided by N (same minimiser) so its
stationarity tolerance means the same thing for every team size.

Multiple shooting, variables interleaved stage by stage w = [q_0, f_0, q_1, f_1, ..., q_H], the
constraints q_{k+1} - F(q_k, f_k) = 0 in the same order and q_0 fixed by its bounds: the layout that
FATROP's structure detection (it rejects the opposite sign) and HPIPM's stage-wise QPs need; the
other solvers do not mind.
Parameters p = [q(t_k), q_r (row per stage), f_ref (row per stage)], so the reference varies over
the whole horizon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from roboat_model.casadi_model import rk4_map, structure_ode, thrust_ode
from roboat_model.vessel import Dof3Model

NQ, NU = 6, 4  # centre-of-mass state, thrusts
NZ = 3  # modelled followers' common wrench d_F
NM = 1  # modelled moment of the followers' answers to a rotation


@dataclass(frozen=True)
class OcpSpec:
    steps: int  # H
    dt: float  # control period [s]
    q_diag: tuple[float, ...]  # Q = N Q_m
    r_diag: tuple[float, ...]  # R = R_m
    qn_diag: tuple[float, ...]  # Q_N = N Q_Nm
    robots: int  # N: the cost is divided by N for the solver
    share: int  # copies of the leader's wrench driving the structure at once in the model
    thrust_max_n: float
    solver: str = "sqp"
    max_iter: int = 20
    tol_primal: float = 1e-6
    tol_dual: float = 1e-2
    rk4_substeps: int = 1
    followers: int = 0  # N - 1 modelled followers with a lag state (team model "consensus"), else 0
    leader_offset: tuple[float, float] = (0.0, 0.0)  # r_1 [m]: where the leader's force acts
    follower_pole: float = 0.0  # lambda of their common mode
    follower_input_gain: float = 1.0  # b_F: d_F[k+1] = lambda d_F[k] + b_F B f[k]
    qpsol: str = "hpipm"  # QP solver of the sqp solvers: hpipm | qrqp
    # the followers' answers to a rotation as a lagged yaw moment m (a state; with followers only):
    # m[k+1] = moment_pole m[k] + (1 - moment_pole) alpha (kappa_m r_dot + kappa_d r)
    moment_state: bool = False
    moment_pole: float = 0.0
    moment_gains: tuple[float, float] = (0.0, 0.0)  # kappa_m [kg m^2], kappa_d [kg m^2/s]
    moment_answer_scale: float = 1.0  # alpha: followers with alpha x the model answer alpha m_inst

    @property
    def models_moment(self) -> bool:
        return bool(self.followers and self.moment_state)

    @property
    def nx(self) -> int:
        return NQ + (NZ if self.followers else 0) + (NM if self.models_moment else 0)


def _solver_options(spec: OcpSpec, nlp: dict[str, Any], ng: int) -> tuple[str, dict[str, Any]]:
    quiet = {"print_time": False}
    if spec.solver in ("sqp", "sqp_exact"):
        if spec.qpsol == "hpipm":
            h, nx = spec.steps, spec.nx
            qp = {"qpsol": "hpipm", "qpsol_options": {
                "N": h, "nx": [nx] * (h + 1), "nu": [NU] * h + [0], "ng": [0] * (h + 1), "error_on_fail": False,
                "hpipm": {"mode": "speed", "iter_max": 50}}}
        else:
            qp = {"qpsol": "qrqp", "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False,
                                                     "error_on_fail": False}}
        opts = quiet | qp | {
            "print_header": False, "print_iteration": False, "print_status": False,
            "max_iter": spec.max_iter, "tol_pr": spec.tol_primal, "tol_du": spec.tol_dual,
        }
        if spec.solver == "sqp":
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
    if spec.solver == "fatrop":
        return "fatrop", quiet | {
            "structure_detection": "auto", "equality": [True] * ng, "expand": True,
            "fatrop": {"print_level": 0, "max_iter": spec.max_iter, "tol": spec.tol_dual, "mu_init": 1e-2},
        }
    if spec.solver == "ipopt":
        return "ipopt", quiet | {
            "expand": True,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": spec.max_iter, "tol": spec.tol_dual,
                      "constr_viol_tol": spec.tol_primal, "warm_start_init_point": "yes", "mu_init": 1e-3,
                      "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6},
        }
    raise ValueError(f"unknown solver {spec.solver!r}")


class Transcription:
    """The NLP of one (model, spec), its solver (built once) and the packing of its vectors."""

    def __init__(self, model: Dof3Model, thrust_matrix: np.ndarray, spec: OcpSpec) -> None:
        self.spec = spec
        self.nx = nx = spec.nx
        self.stage = stage = nx + NU
        h = spec.steps
        self.step = _discrete_model(model, np.asarray(thrust_matrix, dtype=float), spec)
        w = ca.SX.sym("w", stage * h + nx)
        p = ca.SX.sym("p", nx + NQ * (h + 1) + NU * h)
        _, q_ref, f_ref = self._split_params(p)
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
            gaps.append(xs[k + 1] - self.step(xs[k], us[k]))
        e = xs[h][:NQ] - q_ref[h]
        cost += ca.dot(qn_w * e, e)
        g = ca.vertcat(*gaps)
        nlp = {"x": w, "f": cost, "g": g, "p": p}
        plugin, opts = _solver_options(spec, nlp, g.shape[0])
        self.solver = ca.nlpsol(f"leader_nmpc_{spec.solver}", plugin, nlp, opts)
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

    def _split_params(self, p: ca.SX) -> tuple[ca.SX, list[ca.SX], list[ca.SX]]:
        h, nx = self.spec.steps, self.nx
        x0 = p[0:nx]
        base = nx
        q_ref = [p[base + NQ * k:base + NQ * (k + 1)] for k in range(h + 1)]
        base += NQ * (h + 1)
        f_ref = [p[base + NU * k:base + NU * (k + 1)] for k in range(h)]
        return x0, q_ref, f_ref

    def params(self, x0: np.ndarray, q_ref: np.ndarray, f_ref: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(x0, dtype=float).ravel(), np.asarray(q_ref, dtype=float).ravel(),
                               np.asarray(f_ref, dtype=float).ravel()])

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

    def propagate(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        return np.asarray(self.step(x, f), dtype=float).ravel()


def offset_wrench_map(offset: tuple[float, float]) -> np.ndarray:
    """H(r)^T: a module's wrench [X, Y, N] at body offset r -> the wrench about the centre of mass
    (eq. NForce: the moment r x F added to the torque)."""
    rx, ry = offset
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-ry, rx, 1.0]])


def followers_wrench_map(leader_offset: tuple[float, float], followers: int) -> np.ndarray:
    """The structure's wrench from N - 1 followers applying the same wrench d_F: (N - 1) d_F with
    their forces' moments, which (sum r_i = 0) add up to -r_1 x F_F. The NMPC's model and the
    leader's closed-loop simulation both use it (with offset_wrench_map for the leader's own)."""
    rx, ry = leader_offset
    return followers * np.eye(3) + (offset_wrench_map((-rx, -ry)) - np.eye(3))


def _discrete_model(model: Dof3Model, thrust_matrix: np.ndarray, spec: OcpSpec) -> ca.Function:
    """x_{k+1} = F(x_k, f_k) over one period.

    The leader's wrench acts at its offset r_1, so it turns the structure by r_1 x F_1 too (a
    leader at the front of the 65-robot structure, 4 m ahead of its centre, steers mostly that
    way). With every robot applying the same wrench (``share`` = N) those moments cancel
    (sum r_i = 0); the modelled followers' common force acts, summed, at -r_1.
    """
    h1 = offset_wrench_map(spec.leader_offset)
    if not spec.followers:
        leader = spec.share * thrust_matrix if spec.share > 1 else h1 @ thrust_matrix
        return rk4_map(thrust_ode(model, leader), spec.dt, spec.rk4_substeps)
    # The followers' wrench is an input held over the period (RK4 of the structure under
    # tau = H_1^T B f + (N - 1) d_F - r_1 x F_F), then d_F moves one period along the consensus
    # common mode.
    ode = structure_ode(model)
    nm = NM if spec.models_moment else 0
    q, fz = ca.SX.sym("q", NQ), ca.SX.sym("fz", NU + NZ + nm)
    b = ca.DM(thrust_matrix)
    followers_map = followers_wrench_map(spec.leader_offset, spec.followers)
    tau = ca.DM(h1) @ (b @ fz[:NU]) + ca.DM(followers_map) @ fz[NU:NU + NZ]
    if nm:
        tau = tau + ca.vertcat(0.0, 0.0, fz[NU + NZ])
    driven = ca.Function("structure_with_followers", [q, fz], [ode(q, tau)], ["q", "u"], ["q_dot"])
    rigid = rk4_map(driven, spec.dt, spec.rk4_substeps)
    x, f = ca.SX.sym("x", spec.nx), ca.SX.sym("f", NU)
    z = x[NQ:NQ + NZ]
    lam = spec.follower_pole
    q_next = rigid(x[:NQ], ca.vertcat(f, x[NQ:]))
    sensed = b @ f  # what the followers' law reads as the leader's part of the measured wrench
    moment_next = []
    if nm:
        # The followers' yaw rows subtract the settled moment m_inst = kappa_m r_dot + kappa_d r at
        # once, while the moment m their forces apply lags it: their torque rows read m - m_inst too.
        m, a = x[NQ + NZ], spec.moment_pole
        kappa_m, kappa_d = spec.moment_gains
        r_dot = (q_next[5] - x[5]) / spec.dt
        m_inst = kappa_m * r_dot + kappa_d * q_next[5]
        sensed = sensed + ca.vertcat(0.0, 0.0, m - m_inst)
        moment_next = [a * m + (1.0 - a) * spec.moment_answer_scale * m_inst]
    x_next = ca.vertcat(q_next, lam * z + spec.follower_input_gain * sensed, *moment_next)
    return ca.Function("leader_prediction", [x, f], [x_next], ["x", "f"], ["x_next"])
