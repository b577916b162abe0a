"""Closed loop without ROS: the leader's controller on a simulated structure (tests and bench).

The plant is the structure's centre of mass, q = [x, y, psi, u, v, r], under eq. NRobotDynamics
(``roboat_model.structure``; the paper's model by default, or the composite rigid body), integrated
with the paper's plant integrator (``roboat_model.integrators.gauss_legendre2_step``) at the wrench
tau_g of the period. The leader sees its own module's pose and body twist (``roboat_model.kinematics``
at its offset r_1), exactly, and commands its thrusts f. The followers' wrench, per ``team``:

* ``instant``     every follower applies the leader's wrench at once: tau_g = N B f (the NMPC's
                  ``InstantFollowers`` team model).
* ``consensus``   the followers run eq. ConsensusLawWithoutCommunication,
                  d_i' = M_g nu_dot + C_g nu + D_g nu - N d_i, measured at the centre of mass at the
                  period boundary (the wrench of the period just ended) and integrated exactly over
                  the period. Identical followers share d_F, so tau_g = B f + (N - 1) d_F and
                  d_F <- a d_F + (1 - a) B f (one period late), 1 - a = (1 - e^{-NT}) / N: a lag
                  of about 1.1 s at N = 3 and 6.5 s at N = 65 at 10 Hz (1 s in continuous time).
                  ``follower_gain`` g instead: the fixed-gain share update d_F += g (S / N - d_F).
                  Followers of law ``margin`` (the leader config's ``followers.*``) take the
                  fraction c of that share, S -> c S (``roboat_model.consensus_mode.share_scale``).
* ``leader_only`` the followers are passive hulls: tau_g = B f.

The followers' law uses the paper's structure model (what the robots know); with the composite
plant it therefore carries the paper model's error, as the real team would. ``external_wrench``
adds a constant wrench on the structure that no controller models (a current, wind): the
followers' measured motion includes it, as on the water.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboat_leader.feedforward import steady_wrench
from roboat_leader.leader_config import LeaderConfig
from roboat_leader.leader_core import LeaderCommand, LeaderController
from roboat_leader.team_model import TEAM_MODELS, followers_wrench_map, offset_wrench_map
from roboat_model.integrators import ConvergenceError, gauss_legendre2_step, linear_decay_step
from roboat_model.kinematics import local_velocity, module_pose
from roboat_model.params import ModuleParams
from roboat_model.structure import paper_structure_model
from roboat_model.trajectory import Trajectory
from roboat_model.vessel import Dof3Model, state_derivative, state_jacobian, thrust_matrix, wrap_angle

TEAMS = TEAM_MODELS
DIVERGED_SPEED = 50.0  # [m/s, rad/s] a structure this fast has left the physics behind


class TeamDiverged(RuntimeError):
    """The simulated structure blew up (e.g. followers whose model error breaks the consensus)."""


class SimulatedTeam:
    def __init__(self, plant_model: Dof3Model, follower_model: Dof3Model, module: ModuleParams, robots: int,
                 team: str, period_s: float, q0: np.ndarray, follower_gain: float | None = None,
                 substeps: int = 2, leader_offset: tuple[float, float] = (0.0, 0.0),
                 external_wrench: np.ndarray | None = None, share_scale: float = 1.0) -> None:
        if team not in TEAMS:
            raise ValueError(f"team must be one of {TEAMS}, got {team!r}")
        self.plant_model = plant_model
        self.follower_model = follower_model
        self.B = thrust_matrix(module)
        self.robots = robots
        self.team = team
        self.period_s = period_s
        self.substeps = substeps
        self.q = np.asarray(q0, dtype=float).copy()
        # g of the followers' share update; None = the paper's law solved exactly over the period
        self.follower_gain = follower_gain
        self.share_scale = share_scale  # c of the followers' law (1 but for law margin)
        self.follower_wrench = np.zeros(3)  # d_F, each follower's wrench
        self.external_wrench = np.zeros(3) if external_wrench is None else np.asarray(external_wrench, float)
        self._last_tau = np.zeros(3)
        # the leader's wrench acts at r_1 (eq. NForce); the followers' forces, summed, at -r_1
        self._h1 = offset_wrench_map(leader_offset)
        self._hf = followers_wrench_map(leader_offset, robots - 1)

    def step(self, thrusts_n: np.ndarray) -> np.ndarray:
        """Apply the leader's thrusts for one period; returns tau_g of that period."""
        d1 = self.B @ np.asarray(thrusts_n, dtype=float)
        n = self.robots
        if self.team == "instant":
            tau = n * d1  # the same wrench everywhere: the moments cancel
        elif self.team == "leader_only" or n == 1:
            tau = self._h1 @ d1
        else:
            nu = self.q[3:]
            nu_dot_end = state_derivative(self.plant_model, self.q, self._last_tau)[3:]
            measured = self.share_scale * steady_wrench(self.follower_model, nu, nu_dot_end)[0]
            if self.follower_gain is None:
                self.follower_wrench = linear_decay_step(self.follower_wrench, measured, float(n), self.period_s)
            else:
                self.follower_wrench = self.follower_wrench + self.follower_gain * (measured / n - self.follower_wrench)
            tau = self._h1 @ d1 + self._hf @ self.follower_wrench
        tau = tau + self.external_wrench
        h = self.period_s / self.substeps
        for _ in range(self.substeps):
            self.q = gauss_legendre2_step(lambda _t, s: state_derivative(self.plant_model, s, tau), 0.0, self.q, h,
                                          jac=lambda _t, s: state_jacobian(self.plant_model, s))
        if not np.all(np.isfinite(self.q)) or np.max(np.abs(self.q[3:])) > DIVERGED_SPEED:
            raise TeamDiverged(f"the simulated team diverged: q = {self.q}")
        self._last_tau = tau
        return tau


@dataclass
class ClosedLoopResult:
    t: np.ndarray  # t_{k+1} [s]
    q: np.ndarray  # plant state at t_{k+1}
    q_ref: np.ndarray  # reference at t_{k+1}
    thrusts_n: np.ndarray  # leader's thrusts during [t_k, t_{k+1})
    outcomes: list[str]
    solve_ms: np.ndarray  # per solve of the controller (first call included; drop it for statistics)
    iterations: np.ndarray
    at_limit_fraction: np.ndarray
    ff_unreachable_fraction: np.ndarray
    shadow_solve_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    shadow_max_thrust_diff_n: float = float("nan")
    diverged_at_s: float = float("nan")  # the simulation stopped here: the team became unstable

    @property
    def position_errors(self) -> np.ndarray:
        return np.linalg.norm(self.q[:, :2] - self.q_ref[:, :2], axis=1)

    @property
    def heading_errors(self) -> np.ndarray:
        return np.abs(wrap_angle(self.q[:, 2] - self.q_ref[:, 2]))

    @property
    def position_rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.position_errors ** 2)))

    @property
    def heading_rms_rad(self) -> float:
        return float(np.sqrt(np.mean(self.heading_errors ** 2)))

    @property
    def velocity_rms(self) -> float:
        """RMS of |nu - nu_r| (u, v in m/s and r in rad/s together)."""
        return float(np.sqrt(np.mean(np.sum((self.q[:, 3:] - self.q_ref[:, 3:]) ** 2, axis=1))))


def _observe(q: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What the leader module's (perfect) estimate reports: its own pose and body twist."""
    return module_pose(q[:3], offset), local_velocity(q[3:], offset)


def run_closed_loop(
    cfg: LeaderConfig,
    module: ModuleParams,
    traj: Trajectory,
    duration_s: float | None = None,
    team: str = "instant",
    plant_model: Dof3Model | None = None,
    q0: np.ndarray | None = None,
    shadow: LeaderConfig | None = None,
    corrupt: dict[int, str] | None = None,
    follower_gain: float | None = None,
    external_wrench: np.ndarray | None = None,
) -> ClosedLoopResult:
    """Simulate ``duration_s`` (default: the reference plus 5 s). ``shadow``: a second controller
    (e.g. IPOPT) solving the very same problems each period, for timing side by side; it never
    drives the plant. ``corrupt``: {period index: "nan"} replaces that period's estimate by NaN.
    A team that blows up ends the run early (``diverged_at_s``)."""
    leader = LeaderController(cfg, module)
    leader.set_reference(traj, cfg.reference_start_s)
    twin = None
    if shadow is not None:
        twin = LeaderController(shadow, module)
        twin.set_reference(traj, shadow.reference_start_s)
    if q0 is None:
        q0 = np.r_[traj.eta[0], np.zeros(3)]
    # the simulated structure, and the model its followers (sensing at the centre of mass) know: the
    # paper's, whatever the leader itself predicts with (e.g. the moment-corrected team yaw)
    truth = paper_structure_model(module, cfg.dims)
    sim = SimulatedTeam(plant_model or truth, truth, module, cfg.robots, team, cfg.period_s, q0,
                        follower_gain, leader_offset=tuple(cfg.leader_offset), external_wrench=external_wrench,
                        share_scale=cfg.followers.share_scale(cfg.robots))
    steps = int(round((duration_s if duration_s is not None else traj.duration_s + 5.0) * cfg.control_rate_hz))
    offset = cfg.leader_offset
    rows: dict[str, list] = {k: [] for k in ("t", "q", "q_ref", "f", "outcome", "ms", "it", "lim", "ff", "sms")}
    max_diff = 0.0
    diverged_at = float("nan")
    for k in range(steps):
        stamp_ns = k * cfg.period_ns
        t_s = stamp_ns * 1e-9
        eta_1, nu_1 = _observe(sim.q, offset)
        if corrupt and corrupt.get(k) == "nan":
            eta_1 = eta_1 * np.nan
        cmd: LeaderCommand = leader.step(stamp_ns, eta_1, nu_1, t_s)
        if twin is not None:
            other = twin.step(stamp_ns, eta_1, nu_1, t_s)
            rows["sms"].append(other.nmpc.solve_ms if other.nmpc else np.nan)
            max_diff = max(max_diff, float(np.max(np.abs(other.thrusts_n - cmd.thrusts_n))))
        try:
            sim.step(cmd.thrusts_n)
        except (TeamDiverged, ConvergenceError):
            diverged_at = t_s
            break
        t_next = (k + 1) * cfg.period_ns * 1e-9
        ref = traj.sample(t_next - cfg.reference_start_s)
        rows["t"].append(t_next)
        rows["q"].append(sim.q.copy())
        rows["q_ref"].append(np.r_[ref.eta, ref.nu])
        rows["f"].append(cmd.thrusts_n)
        rows["outcome"].append(cmd.outcome)
        rows["ms"].append(cmd.nmpc.solve_ms if cmd.nmpc else np.nan)
        rows["it"].append(cmd.nmpc.iterations if cmd.nmpc else 0)
        rows["lim"].append(cmd.at_limit_fraction)
        rows["ff"].append(cmd.ff_unreachable_fraction)
    return ClosedLoopResult(
        np.array(rows["t"]), np.array(rows["q"]), np.array(rows["q_ref"]), np.array(rows["f"]), rows["outcome"],
        np.array(rows["ms"]), np.array(rows["it"]), np.array(rows["lim"]), np.array(rows["ff"]),
        np.array(rows["sms"]), max_diff if twin is not None else float("nan"), diverged_at,
    )
