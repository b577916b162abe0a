"""Parameters of the leader node, as data, and the frozen configuration its core is built from.

Weights follow the paper (section "Leader's Controller"): per-robot Q_m, R_m, Q_Nm, scaled with the
team size as Q = N Q_m, R = R_m, Q_N = N Q_Nm, so one set of values serves any N. YAML and ROS
parameters cannot hold matrices, so the (diagonal) weights are lists: ``q_m_diag`` etc.

What the NMPC assumes of the followers is not a setting of its own: the leader reads the followers'
variant (``followers.*``, the followers' own values, which the team plan copies) and derives its
team model (``roboat_leader.team_model``) and its structure model from it
(``roboat_leader.leader_core.prediction_model``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from roboat_follower.variant import FollowerVariant, variant_from_values, variant_specs
from roboat_leader.disturbance import DISTURBANCE_MODELS
from roboat_leader.team_model import TeamModel, team_model_for
from roboat_model.consensus_mode import alpha_limit
from roboat_model.errors import ConfigError
from roboat_model.layout import SECOND_MOMENTS_DOC, StructureDims, second_moments_param
from roboat_runtime.paramspec import ParamSpec, resolve

OWNER = "leader"
FOLLOWERS_PREFIX = "followers."  # the leader's copy of the followers' variant
SOLVERS = ("sqp", "sqp_exact", "fatrop", "ipopt")
QP_SOLVERS = ("hpipm", "qrqp")
REFERENCE_SOURCES = ("file", "topic")

PAPER_Q_M = (20.0, 20.0, 20.0, 40.0, 40.0, 40.0)
PAPER_R_M = (1.0, 1.0, 1.0, 1.0)

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("module_params_file", "", "module parameter YAML (empty = roboat_model's installed default)",
              role="team"),
    ParamSpec("control_rate_hz", 10.0, "control rate: one solve per ekf/odom estimate; the horizon's step is "
              "1/rate", "Hz", min=0.1, max=1000.0, role="team"),
    ParamSpec("robots", 3, "N, robots in the structure (paper Assumption 1)", min=1, role="team"),
    ParamSpec("structure_length_m", 2.7, "l*a, the structure's length along its x axis (Assumption 1)", "m",
              min=1e-3, role="team"),
    ParamSpec("structure_width_m", 0.45, "w*b, the structure's width along its y axis (Assumption 1)", "m",
              min=1e-3, role="team"),
    ParamSpec("structure_second_moments_m2", [], SECOND_MOMENTS_DOC, "m^2", item=float, role="team"),
    ParamSpec("leader_offset_x_m", 0.0, "r_1.x: leader module centre minus the structure's centre of mass, "
              "body x (from the layout: the only robot told its position)", "m", role="derived"),
    ParamSpec("leader_offset_y_m", 0.0, "r_1.y: the same along body y", "m", role="derived"),
    *variant_specs(FOLLOWERS_PREFIX, role="derived"),
    ParamSpec("horizon_s", 4.0, "prediction horizon (a whole number of control periods)", "s", min=1e-3),
    ParamSpec("q_m_diag", list(PAPER_Q_M), "Q_m, per-robot stage weights on e = q - q_r for x, y, psi, u, v, r "
              "(Q = N Q_m)", "1/m^2, 1/m^2, 1/rad^2, s^2/m^2, s^2/m^2, s^2/rad^2", item=float),
    ParamSpec("r_m_diag", list(PAPER_R_M), "R_m = R, weights on the thrusts left, right, anterior, rear (on "
              "f - f_ref with the feed-forward)", "1/N^2", item=float),
    ParamSpec("q_nm_diag", list(PAPER_Q_M), "Q_Nm, per-robot terminal weights (Q_N = N Q_Nm)",
              "as q_m_diag", item=float),
    ParamSpec("thrust_change_weight", 0.0, "S_m, per-robot weight on the move the leader is about to make, "
              "f_0 - f_prev, f_prev the thrusts applied in the period just ended (S = N S_m, as Q = N Q_m: the "
              "NMPC's answer to its initial state's noise grows with Q, and so must what holds it back). Why: "
              "the estimate's noise enters the NMPC's initial state every period (at N = 65 mostly the yaw "
              "rate's, times the leader's 4 m lever arm to the centre), and the NMPC answers it period by period "
              "(leader_force_sd_n; design.md, 'The leader'). 0 = the paper's cost, the default: on canal65 0.1 "
              "took the force sd 4.8 -> 3.4 N but the heading 5.3 -> 5.8 deg (docs/results.md, 2026-12-18)",
              "1/N^2", min=0.0, advanced=True),
    ParamSpec("thrust_feedforward", True, "penalise f - f_ref instead of f, f_ref = the leader's share of the "
              "reference's wrench M_g nu_dot_r + C_g nu_r + D_g nu_r while the modelled followers lag, "
              "allocated (removes the steady offset); false = the paper's cost", advanced=True),
    ParamSpec("disturbance_model", "wrench", "wrench: the leader estimates the unmodelled wrench on the "
              "structure (model error, current, wind) and predicts with it, so a constant one leaves no steady "
              "tracking error (offset-free; roboat_leader.disturbance); none: the paper's NMPC, which predicts "
              "with its model alone", choices=DISTURBANCE_MODELS),
    ParamSpec("disturbance_time_constant_s", 2.0, "disturbance_model wrench: the time constant with which the "
              "estimate follows the one-period prediction error (longer: less estimation noise, slower)", "s",
              min=0.1, max=600.0, advanced=True),
    ParamSpec("solver", "sqp", "sqp = CasADi sqpmethod with the Gauss-Newton Hessian (the cost's own Hessian; "
              "it leaves out the dynamics' curvature), sqp_exact = the same with the exact Hessian, fatrop, ipopt",
              choices=SOLVERS, advanced=True),
    ParamSpec("qp_solver", "hpipm", "QP solver of sqp / sqp_exact: hpipm (Riccati, exploits the stage "
              "structure) or qrqp (sparse active set)", choices=QP_SOLVERS, advanced=True),
    ParamSpec("max_iter", 20, "solver iterations per solve; reaching it is a limited solve (falls back)", min=1,
              advanced=True),
    ParamSpec("tol_primal", 1e-6, "largest dynamics gap accepted (sqp*, fatrop: tol_pr; ipopt: constr_viol_tol)",
              "m, rad, m/s, rad/s", min=1e-12, advanced=True),
    ParamSpec("tol_dual", 1e-2, "stationarity tolerance, on the objective divided by N (sqp*: tol_du; fatrop, "
              "ipopt: tol)", min=1e-12, advanced=True),
    ParamSpec("rk4_substeps", 1, "RK4 steps per control period in the prediction model", min=1, max=20,
              advanced=True),
    ParamSpec("max_fallback_steps", 10, "control periods the shifted previous plan may stand in for failed "
              "solves before the safe hold (zero thrust)", min=0),
    ParamSpec("estimate_timeout_s", 0.5, "an ekf/odom estimate whose stamp differs from the node clock by more "
              "than this makes the leader hold (zero thrust)", "s", min=1e-3),
    ParamSpec("reference_source", "file", "file = reference_file (then published latched on /r1/reference so it "
              "is recorded); topic = subscribe /r1/reference (a planner publishes it)", choices=REFERENCE_SOURCES),
    ParamSpec("reference_file", "", "reference CSV t,x,y,psi,u,v,r of the centre of mass (reference_source file; "
              "the run's reference.csv)", role="derived"),
    ParamSpec("reference_start_s", 0.0, "ROS time of the file reference's t = 0 (topic mode: the message's "
              "header.stamp); negative = the stamp of the first estimate (real-time runs, wall-clock stamps)", "s",
              role="derived"),
    ParamSpec("path_every_n", 5, "publish nmpc/path every n-th control period (the path is 41 poses: "
              "building and sending it each period costs more than the solve)", min=1, max=1000, advanced=True),
    ParamSpec("diagnostics_rate_hz", 1.0, "rate of the diagnostics (node clock)", "Hz", min=0.01, max=100.0),
)


@dataclass(frozen=True)
class LeaderConfig:
    """Checked values of PARAM_SPECS (build with :func:`leader_config`; the specs hold the defaults)."""

    module_params_file: str
    control_rate_hz: float
    robots: int
    structure_length_m: float
    structure_width_m: float
    structure_second_moments_m2: tuple[float, float] | None
    leader_offset_x_m: float
    leader_offset_y_m: float
    followers: FollowerVariant
    horizon_s: float
    q_m_diag: tuple[float, ...]
    r_m_diag: tuple[float, ...]
    q_nm_diag: tuple[float, ...]
    thrust_change_weight: float
    thrust_feedforward: bool
    disturbance_model: str
    disturbance_time_constant_s: float
    solver: str
    qp_solver: str
    max_iter: int
    tol_primal: float
    tol_dual: float
    rk4_substeps: int
    max_fallback_steps: int
    estimate_timeout_s: float
    reference_source: str
    reference_file: str
    reference_start_s: float
    path_every_n: int
    diagnostics_rate_hz: float

    @property
    def dims(self) -> StructureDims:
        return StructureDims(self.robots, self.structure_length_m, self.structure_width_m,
                             self.structure_second_moments_m2)

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def period_ns(self) -> int:
        return int(round(1e9 / self.control_rate_hz))

    @property
    def horizon_steps(self) -> int:
        return int(round(self.horizon_s * self.control_rate_hz))

    @property
    def leader_offset(self) -> np.ndarray:
        return np.array([self.leader_offset_x_m, self.leader_offset_y_m])

    @property
    def team(self) -> TeamModel:
        """What the NMPC assumes the followers add, from their variant."""
        return team_model_for(self.followers, self.robots, self.period_s)

    @property
    def publishes_oracle_wrench(self) -> bool:
        """Followers on the oracle baseline wait for the leader's wrench on /baseline/leader_wrench."""
        return self.followers.baseline == "oracle"

def _weights(values: Mapping[str, Any], name: str, size: int, positive: bool) -> tuple[float, ...]:
    items = values[name]
    if len(items) != size or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        raise ConfigError(f"{OWNER}.{name}", f"expected {size} numbers (a diagonal), got {items!r}")
    arr = np.asarray(items, dtype=float)
    if np.any(arr < 0.0) or (positive and np.any(arr <= 0.0)):
        raise ConfigError(f"{OWNER}.{name}", f"every entry must be {'> 0' if positive else '>= 0'}, got {items!r}")
    return tuple(float(v) for v in arr)


def leader_config(values: Mapping[str, Any]) -> LeaderConfig:
    """Defaults overlaid with ``values``, each checked; raises ConfigError("leader.<field>: ...")."""
    v = resolve(PARAM_SPECS, values, OWNER)
    v["structure_second_moments_m2"] = second_moments_param(v["structure_second_moments_m2"], OWNER)
    v["q_m_diag"] = _weights(v, "q_m_diag", 6, positive=False)
    v["q_nm_diag"] = _weights(v, "q_nm_diag", 6, positive=False)
    # R > 0 keeps every QP strictly convex (the Gauss-Newton Hessian is then positive definite).
    v["r_m_diag"] = _weights(v, "r_m_diag", 4, positive=True)
    if sum(v["q_m_diag"]) + sum(v["q_nm_diag"]) <= 0.0:
        raise ConfigError(f"{OWNER}.q_m_diag", "Q_m and Q_Nm are both zero: nothing would be tracked")
    steps = v["horizon_s"] * v["control_rate_hz"]
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 2:
        raise ConfigError(f"{OWNER}.horizon_s", f"must be at least 2 whole control periods, got {v['horizon_s']:g} s "
                          f"at {v['control_rate_hz']:g} Hz ({steps:g} periods)")
    if abs(v["leader_offset_x_m"]) > v["structure_length_m"] / 2.0:
        raise ConfigError(f"{OWNER}.leader_offset_x_m", f"|{v['leader_offset_x_m']:g}| m lies outside the structure "
                          f"(structure_length_m = {v['structure_length_m']:g} m)")
    if abs(v["leader_offset_y_m"]) > v["structure_width_m"] / 2.0:
        raise ConfigError(f"{OWNER}.leader_offset_y_m", f"|{v['leader_offset_y_m']:g}| m lies outside the structure "
                          f"(structure_width_m = {v['structure_width_m']:g} m)")
    v["followers"] = variant_from_values(v, FOLLOWERS_PREFIX)
    n, alpha = v["robots"], v["followers"].effective_alpha(v["robots"])
    if v["followers"].baseline == "none" and n > 1 and alpha >= alpha_limit(n):
        raise ConfigError(f"{OWNER}.{FOLLOWERS_PREFIX}model_scale", f"followers with (share scale x) model_scale "
                          f"{alpha:g} >= N/(N-1) = {alpha_limit(n):.4g} diverge: no steady team to predict")
    if v["reference_source"] == "file" and not v["reference_file"]:
        raise ConfigError(f"{OWNER}.reference_file", "required when reference_source is file")
    return LeaderConfig(**{k: v[k] for k in LeaderConfig.__dataclass_fields__})
