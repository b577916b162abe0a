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
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from roboat_model.trajectory import Trajectory
from roboat_model.vessel import wrap_angle

CONSENSUS_FROM_S = 10.0
FORCE_FLOOR_N = 1.0
TORQUE_FLOOR_NM = 0.5
PHASES = ("cruise", "turning", "transition")
TURNING_RATE_RAD_S = 0.01  # 0.6 deg/s
CRUISE_ACCEL_M_S2 = 0.005  # |nu_dot_ref| below this (and moving) is cruise
CRUISE_SPEED_M_S = 0.05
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
