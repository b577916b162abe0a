"""The followers' consensus common mode, shared by the followers' law and the leader's model of it.

Discrete share update of each follower (paper eq. DistributedControlLawWithLocalMeasurement over
one control period, ``roboat_follower.consensus``): d_i += g (S_i / N - d_i). With N - 1 identical
followers whose model is alpha x the structure's, S = alpha (d_L + (N - 1) d_F), and their common
wrench obeys

    d_F[k+1] = lambda d_F[k] + b_F d_L[k],   lambda = 1 - g beta / N,   b_F = g alpha / N,
    beta = N - alpha (N - 1),

settling at alpha / beta of the leader's wrench d_L; stable for 0 < alpha < N / (N - 1). The
followers' analysis and the leader's NMPC (team model "consensus") both read these functions.
"""

from __future__ import annotations

import math

LAWS = ("paper", "fixed_gain")


def share_gain(law: str, robots: int, dt_s: float, period_s: float, fixed_gain: float) -> float:
    """g of the share update over a step of dt_s: ``paper`` = the law solved exactly (rate N),
    ``fixed_gain`` = ``fixed_gain`` per period."""
    if law == "paper":
        return 1.0 - math.exp(-robots * dt_s)
    if law == "fixed_gain":
        return 1.0 - (1.0 - fixed_gain) ** (dt_s / period_s)
    raise ValueError(f"unknown law {law!r} (use one of {', '.join(LAWS)})")


def common_pole(gain: float, robots: int, alpha: float = 1.0) -> float:
    """lambda = 1 - g beta / N."""
    beta = robots - alpha * (robots - 1)
    return 1.0 - gain * beta / robots


def common_input_gain(gain: float, robots: int, alpha: float = 1.0) -> float:
    """b_F = g alpha / N: how much of the leader's wrench enters the common mode per period."""
    return gain * alpha / robots


def steady_fraction(robots: int, alpha: float) -> float:
    """Follower's steady wrench over the leader's, alpha / (N - alpha (N - 1)) (stable cases only)."""
    return alpha / (robots - alpha * (robots - 1))


def alpha_limit(robots: int) -> float:
    """The share update (any gain in (0, 2)) is stable for 0 < alpha < N / (N - 1)."""
    return robots / (robots - 1)
