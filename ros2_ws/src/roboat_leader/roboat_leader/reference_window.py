"""The reference over one prediction horizon: q_r at t_k + j T (j = 0..H) and f_ref (j = 0..H-1).

The reference (``roboat_model.trajectory.Trajectory``) describes the structure's centre of mass;
its t = 0 is the ROS time ``start_s``. Before the start it holds its first pose, after the end its
last pose at rest (``Trajectory.sample_many``), so the leader station-keeps at both ends.

Heading: the yaw error is wrapped by moving the whole window by a multiple of 2 pi so that its
first heading is within pi of the current one (the window itself is continuous, the trajectory
is unwrapped). The error then stays a plain difference - smooth for the solver - and a
reference that turns through +-pi never makes the structure spin the long way round.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roboat_leader.feedforward import FeedForwardTable
from roboat_model.trajectory import Trajectory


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

    @property
    def end_s(self) -> float:
        """ROS time at which the reference comes to its final rest."""
        return self.start_s + float(self.traj.t[-1])

    def at(self, t_s: float, psi_now: float) -> Window:
        t_rel = float(t_s) - self.start_s
        times = t_rel + self._offsets
        eta, nu, _ = self.traj.sample_many(times)
        q_ref = np.hstack([eta, nu])
        q_ref[:, 2] += 2.0 * math.pi * round((psi_now - q_ref[0, 2]) / (2.0 * math.pi))
        if self.feedforward is None:
            f_ref = np.zeros((self.steps, 4))
            unreachable = np.zeros(self.steps, dtype=bool)
        else:
            f_ref, unreachable = self.feedforward.at(times[:-1])
        return Window(q_ref, f_ref, unreachable, t_rel)
