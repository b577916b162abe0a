"""Thrust feed-forward: the leader's thrusts that would keep the structure on the reference.

With ``R`` penalising absolute thrust, cruising against drag leaves a steady tracking error: the
optimum trades a little error for a little less thrust. Penalising ``f - f_ref`` instead, with
f_ref the thrust the reference itself needs, removes that offset without changing the weights.

Notation (Fossen; paper eqs. NRobotDynamics, AppliedForceMaxtrix): the reference's body velocity
nu_r and its rate nu_dot_r need the structure wrench

    tau_r = M_g nu_dot_r + C_g(nu_r) nu_r + D_g nu_r        (eq. NRobotDynamics read backwards)

of which the leader supplies the wrench d_1 with A d_1 = tau_r, A the steady map of the team the NMPC
assumes: A = N I when the whole team ends up applying the leader's wrench ("team", and "consensus"
once converged: the moments of equal wrenches cancel, sum r_i = 0), A = H_1^T (eq. NForce: d_1 at
the leader's offset r_1, its moment r_1 x F_1 included) for the leader alone. d_1 is allocated to
the four thrusters with the shared allocator (``roboat_model.allocation``). A share beyond the thrusters' reach is scaled into
reach and flagged: the reference is then faster than the team can follow.

With the followers' consensus lag (:class:`FollowerLag`, team model
``roboat_leader.team_model.LaggedFollowers``) the share is the one that makes the total tau_r
while the followers' common wrench d_F lags as the NMPC predicts it, from its value when the
reference is set (rest at a run's start; the leader's running estimate of it for a reference
that replaces another):

    H_1^T d_1[k] + F d_F[k] = tau_r[k],    d_F[k+1] = lambda d_F[k] + b_F B f[k]

(F = ``team_model.followers_wrench_map``; lambda, b_F the common mode of
``roboat_model.consensus_mode``; B f the wrench the allocated thrusts achieve, d_1 where it is
within reach). While the wrench the
reference needs rises the followers lag behind it and the leader's share is larger than
A^-1 tau_r; while it falls, smaller; it settles to A^-1 tau_r. The steady share would ask the
leader, in every ramp, for less than the reference then needs, and the cost would trade tracking
against that thrust (docs/design.md). Without lagging followers the share is the steady one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboat_model.allocation import ThrustAllocator
from roboat_model.trajectory import Trajectory
from roboat_model.vessel import Dof3Model, mass_matrix, nu_dot


def steady_wrench(model: Dof3Model, nu: np.ndarray, nu_dot_ref: np.ndarray) -> np.ndarray:
    """tau = M nu_dot_r + C(nu_r) nu_r + D nu_r for rows of (nu, nu_dot) (n x 3 each).

    Written through ``vessel.nu_dot`` (tau = M (nu_dot_r - nu_dot(nu_r, tau=0))) so the inverse
    dynamics come from the one model code, not a second transcription.
    """
    nu = np.atleast_2d(np.asarray(nu, dtype=float))
    nu_dot_ref = np.atleast_2d(np.asarray(nu_dot_ref, dtype=float))
    free = np.asarray(nu_dot(model, nu.T, np.zeros_like(nu.T))).T  # -M^-1 (C + D) nu, row-wise
    return (nu_dot_ref - free) @ mass_matrix(model).T


@dataclass(frozen=True)
class FollowerLag:
    """The followers' common mode as the NMPC models it (module docstring)."""

    pole: float  # lambda
    input_gain: float  # b_F
    leader_map: np.ndarray  # H_1^T (3 x 3)
    followers_map: np.ndarray  # F (3 x 3)
    initial_wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))  # d_F at the first sample

    def allocate(self, tau_r: np.ndarray, allocator: ThrustAllocator) -> tuple[np.ndarray, np.ndarray]:
        """(thrusts, saturated) per row of tau_r (one per control period). The followers take up
        what the leader's thrusters achieve, so where its share is out of reach they follow the
        wrench it really applies, as they would."""
        tau_r = np.atleast_2d(np.asarray(tau_r, dtype=float))
        thrusts = np.empty((tau_r.shape[0], 4))
        saturated = np.zeros(tau_r.shape[0], dtype=bool)
        d_f = np.asarray(self.initial_wrench, dtype=float).copy()
        for k, tau in enumerate(tau_r):
            alloc = allocator.allocate(np.linalg.solve(self.leader_map, tau - self.followers_map @ d_f))
            thrusts[k], saturated[k] = alloc.thrusts_n, alloc.saturated
            d_f = self.pole * d_f + self.input_gain * alloc.wrench
        return thrusts, saturated


@dataclass(frozen=True)
class FeedForwardTable:
    """f_ref and "out of reach" sampled every ``dt`` over the reference; linear in between."""

    t: np.ndarray  # reference time [s] (the trajectory's own clock)
    thrusts_n: np.ndarray  # len(t) x 4
    saturated: np.ndarray  # len(t) bools: the leader's share of tau_r is out of its thrusters' reach

    @classmethod
    def build(cls, traj: Trajectory, model: Dof3Model, allocator: ThrustAllocator, steady_map: np.ndarray,
              dt: float, follower_lag: FollowerLag | None = None) -> "FeedForwardTable":
        """``steady_map``: A (3 x 3), the structure's steady wrench per leader wrench; with
        ``follower_lag`` the share follows the followers' lag instead (module docstring). ``dt``
        is the control period (the lag's recursion steps once per sample)."""
        t = np.arange(traj.t[0], traj.t[-1] + 0.5 * dt, dt)
        _, nu, nu_dot_ref = traj.sample_many(t)
        tau_r = steady_wrench(model, nu, nu_dot_ref)
        if follower_lag is not None:
            return cls(t, *follower_lag.allocate(tau_r, allocator))
        wrenches = np.linalg.solve(np.asarray(steady_map, dtype=float), tau_r.T).T
        thrusts = np.empty((t.size, 4))
        saturated = np.zeros(t.size, dtype=bool)
        for k, tau in enumerate(wrenches):  # allocation is per sample; done once per reference
            alloc = allocator.allocate(tau)
            thrusts[k], saturated[k] = alloc.thrusts_n, alloc.saturated
        return cls(t, thrusts, saturated)

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f_ref len(times) x 4, saturated len(times)); before the start the first sample holds,
        after the end the reference rests (zero thrust), as ``Trajectory.sample`` does."""
        times = np.asarray(times, dtype=float)
        f = np.stack([np.interp(times, self.t, self.thrusts_n[:, j], right=0.0) for j in range(4)], axis=1)
        idx = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 1)
        sat = self.saturated[idx] & (times <= self.t[-1])
        return f, sat
