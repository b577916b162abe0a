"""The leader's estimate of the unmodelled wrench on the structure: what makes it offset-free (pure).

A boat is not its model: heavier or draggier hulls, a water current or wind add a wrench the
NMPC's model does not have, and with a plain NMPC that leaves a steady tracking error while the
thrusters still have force to spare. The leader therefore estimates that wrench, d (about the
centre of mass, body axes, Fossen's tau), as a disturbance state held constant over the horizon
(the offset-free MPC of Pannocchia and Rawlings: an integrating disturbance model and an observer
of it), and the NMPC predicts with it (``roboat_leader.ocp``): the structure under
H_1^T B f + F d_F + d, the followers reading d in the measured motion as they read the leader's
wrench (their law sees the wrench the motion implies in their model, and an unmodelled wrench is
part of it).

The observer, once per control period t_k: the NMPC's prediction over the last m periods (from the
state at t_k-m with the thrusts applied since and d), nu_hat(t_k), is compared with the estimate
nu(t_k); the wrench that would have closed the gap over those m periods, M (nu - nu_hat) / (m T)
(M the model's mass matrix), moves d a fraction g = 1 - exp(-T / tau_d) of the way:

    d <- clip(d + g M (nu - nu_hat) / (m T), -d_max, d_max)    (per axis)

At a steady state the prediction is exact, so the NMPC's prediction is the structure's motion, and
tracking it is tracking the reference: no steady error from any constant model error or external
force within reach. tau_d sets how fast d follows, and how much of the velocity estimate's noise
reaches d; a longer span m (``PREDICTION_PERIODS``) passes less noise but answers a changing
disturbance later (measured in docs/results.md: one period tracks a heavier structure best). The bound d_max is the whole team's thrust (N modules at full
thrust along each axis): beyond it no command can answer d, and an estimate there would only wind
up. The yaw torque's gain is that of a TORQUE_TIME_FACTOR times longer time constant: the yaw
channel's one-period prediction error is mostly the followers' answers to a rotation (their local
omega x r_i), which a constant torque does not describe, and a torque estimate as fast as the
forces' fed it back through the followers' modelled common mode and made the series structure's
heading oscillate; a slow one still takes up a steady torque, e.g. the Munk moment of a hull
moving through a current (docs/results.md, the offset-free leader).

The feed-forward (``feedforward``) is the thrust the reference needs without d; the leader adds the
steady answer to d, the share Delta d_1 with A Delta d_1 = -E d (A the team's steady map, E = I +
s F with lagging followers, their steady share s, or I), so that at a steady state the NMPC's
cost asks for no offset to trade against thrust.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roboat_leader.team_model import LaggedFollowers, TeamModel, followers_wrench_map, steady_team_map
from roboat_model.params import ModuleParams
from roboat_model.vessel import Dof3Model, mass_matrix

DISTURBANCE_MODELS = ("wrench", "none")
PREDICTION_PERIODS = 1  # m: the span of the prediction the observer compares with the estimate
# the yaw torque's estimate follows this many times slower than the forces' (module docstring)
TORQUE_TIME_FACTOR = 25.0


def team_wrench_bound(module: ModuleParams, robots: int, length_m: float, width_m: float) -> np.ndarray:
    """d_max: N modules at full thrust along each axis, [X, Y, N]; the yaw bound adds each module's
    force at half the structure's diagonal to the modules' own torque."""
    f_max = module.thrust_max_n
    own_torque = (module.length_a_m + module.width_b_m) / 2.0 * 2.0 * f_max
    lever = 0.5 * math.hypot(length_m, width_m)
    return robots * np.array([2.0 * f_max, 2.0 * f_max, own_torque + 2.0 * f_max * lever])


@dataclass
class DisturbanceObserver:
    """d, the estimated unmodelled wrench, and its update from the one-period prediction error."""

    model: Dof3Model  # the NMPC's structure model (its mass matrix converts the gap to a wrench)
    period_s: float
    time_constant_s: float
    bound: np.ndarray  # d_max, [X, Y, N]
    estimate: np.ndarray = field(default_factory=lambda: np.zeros(3))
    updates: int = 0
    bound_hits: int = 0  # updates whose result was clipped to the bound

    def __post_init__(self) -> None:
        time_constants = self.time_constant_s * np.array([1.0, 1.0, TORQUE_TIME_FACTOR])
        self.gain = 1.0 - np.exp(-self.period_s / time_constants)  # per axis X, Y, N
        self._mass = np.diag(mass_matrix(self.model))

    def update(self, nu_measured: np.ndarray, nu_predicted: np.ndarray, periods: int = 1) -> None:
        """One correction from the estimated body velocity and the one predicted ``periods`` ago."""
        gap = np.asarray(nu_measured, dtype=float) - np.asarray(nu_predicted, dtype=float)
        if not np.all(np.isfinite(gap)):
            return
        moved = self.estimate + self.gain * self._mass * gap / (periods * self.period_s)
        clipped = np.clip(moved, -self.bound, self.bound)
        self.bound_hits += int(not np.array_equal(clipped, moved))
        self.estimate = clipped
        self.updates += 1


def disturbance_answer(team: TeamModel, leader_offset: tuple[float, float], disturbance: np.ndarray) -> np.ndarray:
    """Delta d_1: the leader's steady wrench that answers d for this team (module docstring)."""
    d = np.asarray(disturbance, dtype=float)
    exposure = np.eye(3)
    if isinstance(team, LaggedFollowers):
        exposure = exposure + team.steady_fraction * followers_wrench_map(leader_offset, team.followers)
    return -np.linalg.solve(steady_team_map(team, leader_offset), exposure @ d)
