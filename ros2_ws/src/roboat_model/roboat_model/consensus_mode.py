"""The followers' consensus common mode, shared by the followers' law and the leader's model of it.

Discrete share update of each follower (paper eq. DistributedControlLawWithLocalMeasurement over
one control period, ``roboat_follower.consensus``): d_i += g (S_i / N - d_i). With N - 1 identical
followers whose model is alpha x the structure's, S = alpha (d_L + (N - 1) d_F), and their common
wrench obeys

    d_F[k+1] = lambda d_F[k] + b_F d_L[k],   lambda = 1 - g beta / N,   b_F = g alpha / N,
    beta = N - alpha (N - 1),

settling at alpha / beta of the leader's wrench d_L; stable for 0 < alpha < N / (N - 1). The
followers' analysis and the leader's NMPC (team model "consensus") both read these functions.

The law ``margin`` applies a fraction c of that share, d_i += g (c S_i / N - d_i), with
c = min(1, L* N / (N - 1)) (``share_scale``): the followers' loop gain c alpha (N - 1) / N is then
at most L* alpha whatever N, where the paper's, alpha (N - 1) / N, reaches 1 - 1/N. Every formula
above holds for it with alpha replaced by c alpha (``effective_alpha``).
"""

from __future__ import annotations

import math

LAWS = ("paper", "fixed_gain", "margin")


def share_gain(law: str, robots: int, dt_s: float, period_s: float, fixed_gain: float) -> float:
    """g of the share update over a step of dt_s: ``paper`` = the law solved exactly (rate N),
    ``fixed_gain`` = ``fixed_gain`` per period; ``margin`` integrates as ``paper``."""
    if law in ("paper", "margin"):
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


def share_scale(law: str, robots: int, loop_gain: float) -> float:
    """c, the fraction of its measured share S / N a follower applies: 1 for ``paper`` and
    ``fixed_gain``; for ``margin`` the largest c <= 1 whose loop gain c (N - 1) / N is at most
    ``loop_gain`` (L*), min(1, L* N / (N - 1))."""
    if law not in LAWS:
        raise ValueError(f"unknown law {law!r} (use one of {', '.join(LAWS)})")
    if law != "margin" or robots < 2:
        return 1.0
    return min(1.0, loop_gain * robots / (robots - 1))


def effective_alpha(law: str, robots: int, loop_gain: float, alpha: float) -> float:
    """c alpha: the model scale the common-mode formulas take for a law with share scale c."""
    return share_scale(law, robots, loop_gain) * alpha


def followers_loop_gain(robots: int, alpha: float) -> float:
    """The followers' DC loop gain alpha (N - 1) / N (alpha: effective); the team's steady
    follower thrust fraction, and stable below 1."""
    return alpha * (robots - 1) / robots
