"""The reference over one prediction horizon: q_r at t_k + j T (j = 0..H) and f_ref (j = 0..H-1).

The reference (``roboat_model.trajectory.Trajectory``) describes the structure's centre of mass;
its t = 0 is the ROS time ``start_s``. Before the start it holds its first pose, after the end its
last pose at rest (``Trajectory.sample_many``), so the leader station-keeps at both ends.

Heading: the yaw error is wrapped by moving the whole window by a multiple of 2 pi so that its
first heading is within pi of the current one (the window itself is continuous, the trajectory
is unwrapped). The error then stays a plain difference - smooth for the solver - and a
reference that turns through +-pi never makes the structure spin the long way round.

Lead-in (``lead_in_from``): a way from where the structure is to the reference's first pose,
planned once when the structure is away from it before the start (after the team's
identification manoeuvre, whose open-loop wrench leaves the team wherever its truth and any
current took it). Without it the window holds the first pose, a step in position that the NMPC
closes at the pace of its position weight, gentle in the pool (about 25 s for 1 m), so the mission
would start off its path. The lead-in is a rest-to-rest minimum-jerk move
(``roboat_model.trajectory``) that arrives LEAD_IN_SETTLE_S before the start and then holds the
pose: a reference the NMPC tracks like any other, its velocities the move's exact derivatives,
with its own feed-forward (without it the cost would trade the move's error against its thrust).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from roboat_leader.feedforward import FeedForwardTable
from roboat_model.trajectory import Trajectory, TrajectoryBuilder
from roboat_model.vessel import wrap_angle

LEAD_IN_SETTLE_S = 2.0  # the lead-in arrives this long before the start: the team at rest on its first pose
LEAD_IN_MIN_S = 1.0  # a lead-in shorter than this is not planned (the window holds the first pose)


@dataclass(frozen=True)
class Window:
    q_ref: np.ndarray  # (H + 1) x 6: x, y, psi, u, v, r of the centre of mass
    f_ref: np.ndarray  # H x 4: thrust feed-forward (zeros without feed-forward)
    ff_unreachable: np.ndarray  # H bools: the feed-forward share is beyond the thrusters' reach
    t_rel_s: float  # t_k on the reference's own clock (< 0 before its start)


class ReferenceWindow:
    def __init__(self, traj: Trajectory, start_s: float, dt: float, steps: int,
                 feedforward: FeedForwardTable | None) -> None:
        self.traj = traj
        self.start_s = float(start_s)
        self.dt = float(dt)
        self.steps = int(steps)
        self.feedforward = feedforward
        self._offsets = self.dt * np.arange(self.steps + 1)
        self.lead_in: Trajectory | None = None  # on its own clock, t = 0 at self.lead_in_from_s
        self.lead_in_feedforward: FeedForwardTable | None = None
        self.lead_in_from_s = 0.0

    def lead_in_from(self, eta: np.ndarray, t_s: float,
                     feedforward: Callable[[Trajectory], FeedForwardTable] | None = None) -> bool:
        """Plan the lead-in (module docstring) from the pose ``eta`` at ROS time ``t_s``, with the
        feed-forward ``feedforward`` builds for it when the reference has one; False, and nothing
        planned, when the start is nearer than LEAD_IN_MIN_S + LEAD_IN_SETTLE_S."""
        move_s = self.start_s - float(t_s) - LEAD_IN_SETTLE_S
        if not move_s >= LEAD_IN_MIN_S:
            return False
        first = self.traj.eta[0]
        delta = first - np.asarray(eta, dtype=float)
        delta[2] = float(wrap_angle(delta[2]))
        # start on the first pose's heading branch, so the lead-in ends on the reference's heading exactly
        start = np.array([eta[0], eta[1], first[2] - delta[2]])
        self.lead_in = TrajectoryBuilder(start, dt=self.dt).move(*delta, move_s).build()  # then held, at rest
        self.lead_in_from_s = float(t_s)
        if self.feedforward is not None and feedforward is not None:
            self.lead_in_feedforward = feedforward(self.lead_in)
        return True

    @property
    def end_s(self) -> float:
        """ROS time at which the reference comes to its final rest."""
        return self.start_s + float(self.traj.t[-1])

    def at(self, t_s: float, psi_now: float) -> Window:
        t_rel = float(t_s) - self.start_s
        times = t_rel + self._offsets
        eta, nu, _ = self.traj.sample_many(times)
        # the lead-in's part of the window (None once the window lies wholly at or after the start)
        early = times < 0.0 if self.lead_in is not None and times[0] < 0.0 else None
        if early is not None:
            eta[early], nu[early], _ = self.lead_in.sample_many(times[early] + self.start_s - self.lead_in_from_s)
        q_ref = np.hstack([eta, nu])
        q_ref[:, 2] += 2.0 * math.pi * round((psi_now - q_ref[0, 2]) / (2.0 * math.pi))
        if self.feedforward is None:
            f_ref = np.zeros((self.steps, 4))
            unreachable = np.zeros(self.steps, dtype=bool)
        else:
            f_ref, unreachable = self.feedforward.at(times[:-1])
            if early is not None and self.lead_in_feedforward is not None:
                lead = early[:-1]
                f_ref[lead], unreachable[lead] = self.lead_in_feedforward.at(
                    times[:-1][lead] + self.start_s - self.lead_in_from_s)
        return Window(q_ref, f_ref, unreachable, t_rel)
