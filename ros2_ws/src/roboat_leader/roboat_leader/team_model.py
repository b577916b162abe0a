"""What the leader's NMPC assumes the followers add: one tagged variant, derived from their own
variant (``roboat_follower.variant``), never set apart from it (pure).

* :class:`LeaderAlone` (followers' baseline ``passive``): tau = H_1^T B f, the leader's wrench at
  its offset r_1, moment included (eq. NForce).
* :class:`InstantFollowers` (baseline ``oracle``): every robot applies the leader's wrench at once,
  tau = N B f (the moments of equal wrenches cancel, sum r_i = 0): what a communicating team does.
* :class:`LaggedFollowers` (baseline ``none``, the communication-free law): the N - 1 followers'
  common wrench d_F follows the leader's through the consensus law's discrete common mode
  (``roboat_model.consensus_mode``):

      tau = H_1^T B f + F d_F,   d_F[k+1] = lambda d_F[k] + b_F B f[k],

  lambda = 1 - g beta / N, b_F = g alpha / N, beta = N - alpha (N - 1), g the law's share gain
  (alpha: the followers' model scale times their law's share scale c, 1 but for law margin), and
  F = ``followers_wrench_map`` (their forces act, summed, at -r_1). It settles at alpha / beta of
  the leader's wrench.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Union

import numpy as np

from roboat_follower.variant import FollowerVariant
from roboat_model.consensus_mode import common_input_gain, common_pole, share_gain, steady_fraction

TEAM_MODELS = ("leader_only", "instant", "consensus")


@dataclass(frozen=True)
class LeaderAlone:
    kind: ClassVar[str] = "leader_only"


@dataclass(frozen=True)
class InstantFollowers:
    robots: int  # N
    kind: ClassVar[str] = "instant"


@dataclass(frozen=True)
class LaggedFollowers:
    followers: int  # N - 1
    share_gain: float  # g of their law per control period
    pole: float  # lambda
    input_gain: float  # b_F
    steady_fraction: float  # alpha / beta: the followers' steady wrench over the leader's
    kind: ClassVar[str] = "consensus"


TeamModel = Union[LeaderAlone, InstantFollowers, LaggedFollowers]


def team_model_for(followers: FollowerVariant, robots: int, period_s: float) -> TeamModel:
    """The team model of N robots whose N - 1 followers run ``followers``."""
    if followers.baseline == "passive" or robots < 2:
        return LeaderAlone()
    if followers.baseline == "oracle":
        return InstantFollowers(robots)
    g = share_gain(followers.law, robots, period_s, period_s, followers.share_gain)
    alpha = followers.effective_alpha(robots)  # c alpha: the share scale of law margin included
    return LaggedFollowers(robots - 1, g, common_pole(g, robots, alpha), common_input_gain(g, robots, alpha),
                           steady_fraction(robots, alpha))


def offset_wrench_map(offset: tuple[float, float]) -> np.ndarray:
    """H(r)^T: a module's wrench [X, Y, N] at body offset r -> the wrench about the centre of mass
    (eq. NForce: the moment r x F added to the torque)."""
    rx, ry = offset
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-ry, rx, 1.0]])


def followers_wrench_map(leader_offset: tuple[float, float], followers: int) -> np.ndarray:
    """F: the structure's wrench from N - 1 followers applying the same wrench d_F: (N - 1) d_F with
    their forces' moments, which (sum r_i = 0) add up to -r_1 x F_F."""
    rx, ry = leader_offset
    return followers * np.eye(3) + (offset_wrench_map((-rx, -ry)) - np.eye(3))


def steady_team_map(team: TeamModel, leader_offset: tuple[float, float]) -> np.ndarray:
    """A: the structure's steady wrench per leader wrench d_1 for this team model."""
    h1 = offset_wrench_map(leader_offset)
    if isinstance(team, LeaderAlone):
        return h1
    if isinstance(team, InstantFollowers):
        return team.robots * np.eye(3)
    return h1 + team.steady_fraction * followers_wrench_map(leader_offset, team.followers)
