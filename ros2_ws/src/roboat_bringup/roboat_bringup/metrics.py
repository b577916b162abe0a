"""The run's figures of merit (pure numpy; see docs for definitions).

Tracking errors compare the ground truth of the structure's centre of mass with the reference
at the same time: the reference describes the centre of mass.
consensus_*_rel_error: median over t >= 10 s of the mean over followers of
||F_i - F_1|| / (||F_1|| + 1 N) (torque: |N_i - N_1| / (|N_1| + 0.5 N m)), on each robot's
published wrench, matched by stamp.
consensus_*_rel_error_by_phase: the same median within each phase of the reference (PHASES):
``cruise`` (constant velocity, not turning), ``turning`` (|r_ref| above TURNING_RATE_RAD_S: local
measurements then differ by omega x r_i, so the followers' forces do too) and ``transition``
(speed ramps and holds, where the leader's force changes and the followers' law lags it);
``consensus_phase_share`` is the fraction of the compared periods in each. The overall median
depends on that mix as much as on the controllers.

The team's share of the work (``team_span_from``, ``follower_thrust_fraction``,
``leader_force_sd``, ``leader_saturated_fraction``): how much of the structure's force the
followers carry, and what is left to the leader, once the followers' law has converged.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from roboat_follower.consensus import convergence_periods
from roboat_model.consensus_mode import share_gain
from roboat_model.trajectory import Trajectory
from roboat_model.vessel import wrap_angle

CONSENSUS_FROM_S = 10.0
FORCE_FLOOR_N = 1.0
TORQUE_FLOOR_NM = 0.5
PHASES = ("cruise", "turning", "transition")
TURNING_RATE_RAD_S = 0.01  # 0.6 deg/s
CRUISE_ACCEL_M_S2 = 0.005  # |nu_dot_ref| below this (and moving) is cruise
CRUISE_SPEED_M_S = 0.05
TEAM_WINDOW_S = 10.0
# the ``paper`` noise preset's actuation noise: std of each module's force, per axis and period
ACTUATION_NOISE_N = 0.1
SATURATION_TOLERANCE = 1e-3  # a thrust within this fraction of thrust_max_n is at its limit
BY_PHASE_KEYS = ("consensus_force_rel_error_by_phase", "consensus_torque_rel_error_by_phase", "consensus_phase_share")


def tracking_errors(t: np.ndarray, eta: np.ndarray, ref: Trajectory) -> dict[str, float]:
    ref_eta, _, _ = ref.sample_many(t)
    pos = np.linalg.norm(eta[:, :2] - ref_eta[:, :2], axis=1)
    head = np.degrees(np.abs(wrap_angle(eta[:, 2] - ref_eta[:, 2])))
    return {
        "position_rms_m": float(np.sqrt(np.mean(pos**2))),
        "max_position_error_m": float(np.max(pos)),
        "heading_rms_deg": float(np.sqrt(np.mean(head**2))),
        "max_heading_error_deg": float(np.max(head)),
    }


def velocity_errors(t: np.ndarray, nu: np.ndarray, ref: Trajectory) -> dict[str, float]:
    _, ref_nu, _ = ref.sample_many(t)
    err = nu - ref_nu
    return {
        "speed_rms_m_s": float(np.sqrt(np.mean(np.sum(err[:, :2] ** 2, axis=1)))),
        "yaw_rate_rms_deg_s": float(np.degrees(np.sqrt(np.mean(err[:, 2] ** 2)))),
    }


def _matched(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float):
    """(period index, follower's wrench, leader's wrench) for every follower sample at t >= t_from
    whose stamp the leader also published."""
    t1, w1 = wrench[1]
    index = {round(t * 1e9): k for k, t in enumerate(t1)}
    for robot, (ti, wi) in wrench.items():
        if robot == 1:
            continue
        for t, w in zip(ti, wi):
            k = index.get(round(t * 1e9))
            if k is not None and t >= t_from:
                yield k, w, w1[k]


def per_period_errors(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float = CONSENSUS_FROM_S
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(leader period times, force error, torque error): the mean over followers, per period."""
    force: dict[int, list[float]] = {}
    torque: dict[int, list[float]] = {}
    for k, w, lead in _matched(wrench, t_from):
        force.setdefault(k, []).append(np.linalg.norm(w[:2] - lead[:2]) / (np.linalg.norm(lead[:2]) + FORCE_FLOOR_N))
        torque.setdefault(k, []).append(abs(w[2] - lead[2]) / (abs(lead[2]) + TORQUE_FLOOR_NM))
    periods = sorted(force)
    return (wrench[1][0][periods], np.array([np.mean(force[k]) for k in periods]),
            np.array([np.mean(torque[k]) for k in periods]))


def consensus_errors(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float = CONSENSUS_FROM_S,
                     ref: Trajectory | None = None) -> dict[str, Any]:
    """consensus_*_rel_error; with the reference also consensus_*_rel_error_by_phase and
    consensus_phase_share (see the module docstring). None where there is nothing to compare."""
    out: dict[str, Any] = {"consensus_force_rel_error": None, "consensus_torque_rel_error": None}
    if ref is not None:
        out |= {key: {p: None for p in PHASES} for key in BY_PHASE_KEYS}
    if 1 not in wrench or len(wrench) < 2:
        return out
    t, force, torque = per_period_errors(wrench, t_from)
    if not len(t):
        return out
    out["consensus_force_rel_error"] = float(np.median(force))
    out["consensus_torque_rel_error"] = float(np.median(torque))
    if ref is not None:
        phase = reference_phases(t, ref)
        for p in PHASES:
            sel = phase == p
            out["consensus_phase_share"][p] = float(np.mean(sel))
            if sel.any():
                out["consensus_force_rel_error_by_phase"][p] = float(np.median(force[sel]))
                out["consensus_torque_rel_error_by_phase"][p] = float(np.median(torque[sel]))
    return out


def reference_phases(t: np.ndarray, ref: Trajectory) -> np.ndarray:
    """The phase (one of PHASES) of the reference at each time."""
    _, nu, nu_dot = ref.sample_many(t)
    turning = np.abs(nu[:, 2]) > TURNING_RATE_RAD_S
    cruise = ~turning & (np.linalg.norm(nu_dot[:, :2], axis=1) < CRUISE_ACCEL_M_S2) & \
        (np.linalg.norm(nu[:, :2], axis=1) > CRUISE_SPEED_M_S)
    return np.where(turning, "turning", np.where(cruise, "cruise", "transition"))


def follower_share(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float = CONSENSUS_FROM_S) -> float | None:
    """Mean follower force along the leader's force, as a fraction of the leader's (1 = perfect help)."""
    if 1 not in wrench or len(wrench) < 2:
        return None
    num = den = 0.0
    for _k, w, lead in _matched(wrench, t_from):
        num += float(w[:2] @ lead[:2])
        den += float(lead[:2] @ lead[:2])
    return num / den if den > 0 else None


def team_span_from(law: str, robots: int, period_s: float, fixed_gain: float, t_first_s: float = 0.0) -> float:
    """Start [s] of the span the team-share figures cover: when the followers' law has converged.

    The paper's law (or ``fixed_gain``) converges geometrically with the common pole
    1 - g / N (``roboat_model.consensus_mode``): ``convergence_periods`` control periods after
    the leader's first command (at ``t_first_s``) a step of the leader's force is shared to within
    5 %. Before that the fraction measures the law's start-up, not its steady share: about 3.3 s at
    N = 3 and 19.4 s at N = 65 (10 Hz, law ``paper``). The span never starts before
    CONSENSUS_FROM_S, where the consensus errors start too: at N = 3 the law has converged
    earlier, but the EKFs and the leader's start from rest settle over the first seconds, and one
    start keeps the figures of a small team comparable with its consensus errors.
    """
    gain = share_gain(law, robots, period_s, period_s, fixed_gain)
    return max(CONSENSUS_FROM_S, t_first_s + convergence_periods(gain, robots) * period_s)


def _window_mean(t: np.ndarray, v: np.ndarray, start: float, stop: float) -> np.ndarray | None:
    sel = (t >= start - 1e-6) & (t < stop - 1e-6)
    return v[sel].mean(axis=0) if sel.any() else None


def thrust_fraction_windows(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float,
                            window_s: float = TEAM_WINDOW_S, floor_n_per_module: float = ACTUATION_NOISE_N
                            ) -> list[tuple[float, float | None]]:
    """(window start, the followers' fraction or None if skipped) for every window: see
    ``follower_thrust_fraction``."""
    if 1 not in wrench or len(wrench) < 2 or not len(wrench[1][0]):
        return []
    t1 = wrench[1][0]
    period = float(np.median(np.diff(t1))) if len(t1) > 1 else 0.0
    t_end = float(t1[-1]) + period  # the last command holds for one period
    floor = floor_n_per_module * len(wrench)
    out: list[tuple[float, float | None]] = []
    start = t_from
    while start + window_s <= t_end + 1e-6:
        means = {k: _window_mean(t, w[:, :2], start, start + window_s) for k, (t, w) in wrench.items()}
        fraction = None
        if all(m is not None for m in means.values()):
            f_f = sum(m for k, m in means.items() if k != 1)
            f_tot = means[1] + f_f
            if np.linalg.norm(f_tot) >= floor:
                fraction = float(f_f @ f_tot / (f_tot @ f_tot))
        out.append((start, fraction))
        start += window_s
    return out


def follower_thrust_fraction(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float,
                             window_s: float = TEAM_WINDOW_S,
                             floor_n_per_module: float = ACTUATION_NOISE_N) -> float | None:
    """The followers' part of the structure's force: the median over windows of
    (F_f . F_tot) / |F_tot|^2 (the ideal consensus gives (N - 1) / N).

    ``wrench`` is each robot's published ``/r<k>/wrench`` (robot -> (t, [X, Y, N]), the force in
    the shared body axes, one sample per control period; robot 1 is the leader). The span from
    ``t_from`` (``team_span_from``) to the end of the leader's last period is cut into
    consecutive, non-overlapping windows of ``window_s``; a last, shorter remnant is dropped. Per
    window, each robot's force is averaged over its samples in the window; F_f is the sum of the
    followers' means and F_tot = F_leader + F_f. The fraction is the component of F_f along F_tot
    over |F_tot|: a follower force across the total (a tug of war) does not count as help. The
    window mean keeps the leader's period-to-period chatter, which the followers' law does not
    follow by design, from deciding the figure; the median keeps one manoeuvre from doing so.

    A window is skipped if a robot published nothing in it, or if |F_tot| < N x
    ``floor_n_per_module``: 0.1 N per module is the ``paper`` preset's actuation noise (std per
    module, axis and period), so below it the structure is standing still, and what the
    controllers command answers the noise, not the reference. (The noise's own window mean,
    0.1 N sqrt(N / periods), is far smaller: the floor is conservative.) None when there are no
    followers or no window qualifies.
    """
    fractions = [f for _start, f in thrust_fraction_windows(wrench, t_from, window_s, floor_n_per_module)
                 if f is not None]
    return float(np.median(fractions)) if fractions else None


def leader_force_sd(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float) -> float | None:
    """sqrt((var X + var Y) / 2) [N] of the leader's published force (``/r1/wrench``) at
    t >= ``t_from``: its chatter, what the followers' consensus leaves to it period by period (it
    also holds the reference's slower changes over the span). None with fewer than two samples."""
    if 1 not in wrench:
        return None
    t, w = wrench[1]
    f = w[t >= t_from - 1e-6, :2]
    if len(f) < 2:
        return None
    return float(np.sqrt(np.mean(np.var(f, axis=0))))


def leader_saturated_fraction(t: np.ndarray, thrust: np.ndarray, t_from: float, thrust_max_n: float) -> float | None:
    """Fraction of the leader's commanded periods (``/r1/thrusters/command``, (t, the four
    thrusts [N])) at t >= ``t_from`` in which a thruster is at its limit,
    |f| >= thrust_max_n (1 - SATURATION_TOLERANCE). None without commands in the span."""
    sel = np.asarray(t) >= t_from - 1e-6
    if not sel.any():
        return None
    limit = thrust_max_n * (1.0 - SATURATION_TOLERANCE)
    return float(np.mean(np.any(np.abs(np.asarray(thrust)[sel]) >= limit, axis=1)))


def percentile(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def rounded(metrics: dict[str, object], digits: int = 6) -> dict[str, object]:
    out: dict[str, object] = {}
    for k, v in metrics.items():
        if isinstance(v, float):
            out[k] = None if math.isnan(v) else round(v, digits)
        elif isinstance(v, dict):
            out[k] = rounded(v, digits)
        else:
            out[k] = v
    return out
