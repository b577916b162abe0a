"""The leader's controller without ROS: estimate in, thrust command out, once per control period.

Estimate -> state of the centre of mass. The paper's NMPC tracks "the leader's state q_1"; our
reference describes the structure's centre of mass, and the leader module sits at a known offset
r_1 from it (``leader_offset_*``; 0 for the 3-module presets, whose leader is the middle module).
The leader therefore refers its own estimate (pose eta_1 and body twist nu_1 of its module) to the
centre of mass with ``roboat_model.kinematics`` before it solves:

    eta = structure_pose_from_module(eta_1, r_1),   nu = structure_velocity_from_local(nu_1, r_1)

which is the paper's formulation exactly when r_1 = 0.

Offset-free (``disturbance_model`` wrench): the leader estimates the unmodelled wrench on the
structure from what its NMPC's one-period prediction missed, predicts with it and answers it in
the feed-forward (``roboat_leader.disturbance``).

Holds (zero thrust, reported): a non-finite (or otherwise invalid) estimate, an estimate whose stamp
is further than ``estimate_timeout_s`` from the node clock, no reference yet. The NMPC's own
failures fall back as described in ``roboat_leader.nmpc``. Every command is finite and within the
thrust limits.

Identification manoeuvre (the followers' variant ``identification`` manoeuvre): from the team's
start the leader applies the manoeuvre's wrench like every robot (``roboat_model.identification``),
whatever its estimate says, and its reference starts when the manoeuvre ends (the team plan sets
``reference_start_s``). Then it starts as a leader does at the start of a run: no plan, no
observer history, the followers' modelled wrench at rest (they restart their law from rest), and
it plans its way back to the reference's first pose from wherever the manoeuvre left the team
(``ReferenceWindow.lead_in_from``).

Team model: what the followers add, derived from their variant (``roboat_leader.team_model``). With
their consensus lag the NMPC predicts the followers' common wrench d_F too (``roboat_leader.ocp``);
the leader observes it without communication by running the followers' law (common mode) on its
own commands: d_F <- lambda d_F + b_F B f, from rest when the leader starts.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from roboat_leader.disturbance import (
    PREDICTION_PERIODS, DisturbanceObserver, disturbance_answer, team_wrench_bound,
)
from roboat_leader.feedforward import FeedForwardTable, FollowerLag
from roboat_leader.leader_config import LeaderConfig
from roboat_leader.nmpc import HOLD, Nmpc, NmpcResult
from roboat_leader.ocp import OcpSpec, SolverSpec
from roboat_leader.reference_window import ReferenceWindow
from roboat_leader.team_model import LaggedFollowers, followers_wrench_map, offset_wrench_map, steady_team_map
from roboat_model.allocation import ThrustAllocator
from roboat_model.identification import TEAM_MANOEUVRE, Manoeuvre
from roboat_model.kinematics import structure_pose_from_module, structure_velocity_from_local
from roboat_model.params import ModuleParams
from roboat_model.structure import moment_corrected_model, structure_model_from_dims
from roboat_model.trajectory import Trajectory
from roboat_model.vessel import Dof3Model, thrust_matrix, wrap_angle

INVALID_ESTIMATE, STALE_ESTIMATE, NO_REFERENCE = "invalid_estimate", "stale_estimate", "no_reference"
MANOEUVRE = "manoeuvre"  # the outcome of a period of the identification manoeuvre


@dataclass(frozen=True)
class LeaderCommand:
    stamp_ns: int  # t_k: the estimate's stamp, which the command carries
    thrusts_n: np.ndarray  # f1..f4 [N]
    wrench: np.ndarray  # B f [N, N, N m]: the leader module's own wrench d_1
    outcome: str  # "solved" | "fallback_plan" | "hold" | MANOEUVRE
    hold_reason: str  # "" | INVALID_ESTIMATE | STALE_ESTIMATE | NO_REFERENCE | "solver" (NMPC fell back to hold)
    path: np.ndarray  # predicted centre-of-mass poses (x, y, psi), one per period from t_k (0 x 3 on hold)
    nmpc: NmpcResult | None
    at_limit_fraction: float  # fraction of the plan's thrusts at +-thrust_max (saturation over the horizon)
    ff_unreachable_fraction: float  # fraction of the horizon whose feed-forward is out of the thrusters' reach


@dataclass
class LeaderStats:
    commands: int = 0
    holds: Counter[str] = field(default_factory=Counter)
    manoeuvre_periods: int = 0
    ignored_old_stamps: int = 0
    last_age_s: float = float("nan")


def prediction_model(cfg: LeaderConfig, module: ModuleParams) -> Dof3Model:
    """The structure model the NMPC predicts with: the one the followers' law reproduces
    (``FollowerVariant.structure_model``), with the yaw dynamics of a team whose lagging followers
    sense omega x r_i and correct for its moment when their model does."""
    model = structure_model_from_dims(cfg.followers.structure_model, module, cfg.dims)
    if isinstance(cfg.team, LaggedFollowers) and cfg.followers.corrects_yaw:
        model = moment_corrected_model(model, module, cfg.dims)
    return model


class LeaderController:
    def __init__(self, cfg: LeaderConfig, module: ModuleParams) -> None:
        self.cfg = cfg
        self.module = module
        self.model: Dof3Model = prediction_model(cfg, module)
        self.team = cfg.team
        self.B = thrust_matrix(module)
        self.allocator = ThrustAllocator(module)
        n = cfg.robots
        spec = OcpSpec(
            steps=cfg.horizon_steps, dt=cfg.period_s,
            q_diag=tuple(n * q for q in cfg.q_m_diag), r_diag=cfg.r_m_diag,
            qn_diag=tuple(n * q for q in cfg.q_nm_diag), robots=n, thrust_max_n=module.thrust_max_n,
            team=self.team, leader_offset=(cfg.leader_offset_x_m, cfg.leader_offset_y_m),
            solver=SolverSpec(cfg.solver, cfg.qp_solver, cfg.max_iter, cfg.tol_primal, cfg.tol_dual),
            rk4_substeps=cfg.rk4_substeps,
        )
        self.nmpc = Nmpc(self.model, self.B, spec, cfg.max_fallback_steps)
        # the unmodelled wrench on the structure (offset-free), None with disturbance_model none
        self.disturbance: DisturbanceObserver | None = None
        if cfg.disturbance_model == "wrench":
            self.disturbance = DisturbanceObserver(self.model, cfg.period_s, cfg.disturbance_time_constant_s,
                                                   team_wrench_bound(module, n, cfg.structure_length_m,
                                                                     cfg.structure_width_m))
        # the last periods' (stamp, NMPC state, thrusts applied), oldest first, for the observer
        self._history: deque[tuple[int, np.ndarray, np.ndarray]] = deque(maxlen=PREDICTION_PERIODS)
        self.reference: ReferenceWindow | None = None
        self.stats = LeaderStats()
        self._last_stamp_ns: int | None = None
        self._psi_prev: float | None = None
        # with the followers' consensus lag: their common wrench d_F, observed without
        # communication by running their law's common mode on the leader's own commands
        self.follower_wrench = np.zeros(3)
        # the identification manoeuvre the whole team runs first (None: none)
        self.manoeuvre: Manoeuvre | None = TEAM_MANOEUVRE if cfg.followers.identifies else None
        self._in_manoeuvre = self.manoeuvre is not None
        self._lead_in_due = False  # plan the way back to the reference's first pose at the next estimate

    # -- reference -----------------------------------------------------------------------------
    def set_reference(self, traj: Trajectory, start_s: float) -> None:
        ff = self.feedforward_table(traj) if self.cfg.thrust_feedforward else None
        self.reference = ReferenceWindow(traj, start_s, self.cfg.period_s, self.cfg.horizon_steps, ff)
        self.nmpc.reset()  # the old plan tracked another reference

    def feedforward_table(self, traj: Trajectory) -> FeedForwardTable:
        """The thrust feed-forward of ``traj`` for this team, from the followers' modelled wrench now."""
        return FeedForwardTable.build(traj, self.model, self.allocator, self.steady_team_map(), self.cfg.period_s,
                                      self.feedforward_follower_lag())

    def steady_team_map(self) -> np.ndarray:
        """A: the structure's steady wrench per leader wrench d_1, for the team the NMPC assumes."""
        return steady_team_map(self.team, tuple(self.cfg.leader_offset))

    def feedforward_follower_lag(self) -> FollowerLag | None:
        """The modelled followers' lag for the feed-forward, from their modelled wrench now (None:
        no lagging followers, the steady share)."""
        if not isinstance(self.team, LaggedFollowers):
            return None
        offset = tuple(self.cfg.leader_offset)
        return FollowerLag(self.team.pole, self.team.input_gain, offset_wrench_map(offset),
                           followers_wrench_map(offset, self.team.followers), self.follower_wrench.copy())

    # -- one period ----------------------------------------------------------------------------
    def is_new(self, stamp_ns: int) -> bool:
        return self._last_stamp_ns is None or stamp_ns > self._last_stamp_ns

    def structure_state(self, eta_1: np.ndarray, nu_1: np.ndarray) -> np.ndarray:
        """q of the centre of mass from the leader module's pose and body twist."""
        eta = structure_pose_from_module(np.asarray(eta_1, dtype=float), self.cfg.leader_offset)
        nu = structure_velocity_from_local(np.asarray(nu_1, dtype=float), self.cfg.leader_offset)
        return np.concatenate([eta, nu])

    def step(self, stamp_ns: int, eta_1: np.ndarray, nu_1: np.ndarray, now_s: float) -> LeaderCommand | None:
        """The command for the period starting at ``stamp_ns``; None if that period was already
        commanded (a repeated or older stamp: ignored and counted)."""
        if not self.is_new(stamp_ns):
            self.stats.ignored_old_stamps += 1
            return None
        self._last_stamp_ns = stamp_ns
        self.stats.commands += 1
        t_s = stamp_ns * 1e-9
        age = float(now_s) - t_s
        self.stats.last_age_s = age
        if self._in_manoeuvre:
            if self.manoeuvre.active(t_s):
                return self._manoeuvre_command(stamp_ns, t_s)
            self._end_manoeuvre()
        if not (np.all(np.isfinite(eta_1)) and np.all(np.isfinite(nu_1))):
            return self._hold(stamp_ns, INVALID_ESTIMATE)
        if not abs(age) <= self.cfg.estimate_timeout_s:
            return self._hold(stamp_ns, STALE_ESTIMATE)
        if self.reference is None:
            return self._hold(stamp_ns, NO_REFERENCE)
        q0 = self.structure_state(eta_1, nu_1)
        q0[2] = self._continuous_heading(float(q0[2]))
        if self._lead_in_due:
            self._lead_in_due = False
            self.reference.lead_in_from(q0[:3], t_s, self.feedforward_table)
        self._observe_disturbance(stamp_ns, q0[3:])
        d = self.disturbance_estimate
        window = self.reference.at(t_s, float(q0[2]))
        f_ref = self._answer_disturbance(window.f_ref, d)
        x0 = np.r_[q0, self.follower_wrench] if self.nmpc.spec.lagged else q0
        result = self.nmpc.solve(x0, window.q_ref, f_ref, d)
        f = result.thrusts_n
        if self.disturbance is not None:
            self._history.append((stamp_ns, x0, f.copy()))
        self._observe_followers(f)
        plan = result.thrusts_plan_n
        at_limit = float(np.mean(np.abs(plan) >= self.module.thrust_max_n * (1.0 - 1e-3))) if plan.size else 0.0
        ff_out = float(np.mean(window.ff_unreachable)) if window.ff_unreachable.size else 0.0
        if result.outcome == HOLD:
            self.stats.holds["solver"] += 1
        return LeaderCommand(stamp_ns, f, self.B @ f, result.outcome, "solver" if result.outcome == HOLD else "",
                             result.states[:, :3].copy(), result, at_limit, ff_out)

    def _manoeuvre_command(self, stamp_ns: int, t_s: float) -> LeaderCommand:
        self.stats.manoeuvre_periods += 1
        alloc = self.allocator.allocate(self.manoeuvre.wrench_at(t_s))
        return LeaderCommand(stamp_ns, alloc.thrusts_n, alloc.wrench, MANOEUVRE, "", np.zeros((0, 3)), None,
                             0.0, 0.0)

    def _end_manoeuvre(self) -> None:
        self._in_manoeuvre = False
        self._lead_in_due = True
        self.nmpc.reset()
        self._history.clear()
        self._psi_prev = None
        self.follower_wrench = np.zeros(3)

    def _hold(self, stamp_ns: int, reason: str) -> LeaderCommand:
        self.stats.holds[reason] += 1
        self.nmpc.reset()
        self._psi_prev = None
        self._history.clear()  # no prediction across a period commanded without an estimate
        zero = np.zeros(4)
        self._observe_followers(zero)
        return LeaderCommand(stamp_ns, zero, np.zeros(3), HOLD, reason, np.zeros((0, 3)), None, 0.0, 0.0)

    def _continuous_heading(self, psi: float) -> float:
        """The estimate's heading (in (-pi, pi]) on the branch of the previous one, so the warm
        start, the prediction and the reference window never see a 2 pi jump."""
        if self._psi_prev is not None:
            psi = self._psi_prev + float(wrap_angle(psi - self._psi_prev))
        self._psi_prev = psi
        return psi

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """d, the estimated unmodelled wrench on the structure [N, N, N m] (zero without an estimate)."""
        return np.zeros(3) if self.disturbance is None else self.disturbance.estimate.copy()

    def _observe_disturbance(self, stamp_ns: int, nu: np.ndarray) -> None:
        """Correct d from the prediction over the last PREDICTION_PERIODS periods, once this
        estimate ends a full, unbroken span of them."""
        history = self._history
        if self.disturbance is None or len(history) < PREDICTION_PERIODS:
            return
        start_ns, x, _ = history[0]
        if stamp_ns - start_ns != PREDICTION_PERIODS * self.cfg.period_ns:
            history.clear()  # a gap (a lost estimate): start a new span
            return
        d = self.disturbance.estimate
        for _, _, f in history:
            x = self.nmpc.ocp.propagate(x, f, d)
        self.disturbance.update(nu, x[3:6], PREDICTION_PERIODS)

    def _answer_disturbance(self, f_ref: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The feed-forward plus the leader's steady answer to d (``roboat_leader.disturbance``)
        where the thrusters reach it."""
        if self.disturbance is None or not self.cfg.thrust_feedforward or not np.any(d):
            return f_ref
        answer = self.allocator.B_pinv @ disturbance_answer(self.team, tuple(self.cfg.leader_offset), d)
        limit = self.module.thrust_max_n
        return np.clip(f_ref + answer, -limit, limit)

    def _observe_followers(self, thrusts_n: np.ndarray) -> None:
        lagged = self.nmpc.spec.lagged  # the recursion the NMPC predicts with
        if lagged is not None:
            # their law reads the unmodelled wrench in the motion as it reads the leader's
            sensed = self.B @ thrusts_n + self.disturbance_estimate
            self.follower_wrench = lagged.pole * self.follower_wrench + lagged.input_gain * sensed
