"""The run's figures of merit (pure numpy; see docs for definitions).

Tracking errors compare the ground truth of the structure's centre of mass with the reference
at the same time: the reference describes the centre of mass.
consensus_*_rel_error: median over t >= 10 s of the mean over followers of
||F_i - F_1|| / (||F_1|| + 1 N) (torque: |N_i - N_1| / (|N_1| + 0.5 N m)), on each robot's
published wrench, matched by stamp.
"""

from __future__ import annotations

import math

import numpy as np

from roboat_model.trajectory import Trajectory
from roboat_model.vessel import wrap_angle

CONSENSUS_FROM_S = 10.0
FORCE_FLOOR_N = 1.0
TORQUE_FLOOR_NM = 0.5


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


def consensus_errors(wrench: dict[int, tuple[np.ndarray, np.ndarray]], t_from: float = CONSENSUS_FROM_S) -> dict[str, float | None]:
    none = {"consensus_force_rel_error": None, "consensus_torque_rel_error": None}
    if 1 not in wrench or len(wrench) < 2:
        return none
    force: dict[int, list[float]] = {}
    torque: dict[int, list[float]] = {}
    for k, w, lead in _matched(wrench, t_from):
        force.setdefault(k, []).append(np.linalg.norm(w[:2] - lead[:2]) / (np.linalg.norm(lead[:2]) + FORCE_FLOOR_N))
        torque.setdefault(k, []).append(abs(w[2] - lead[2]) / (abs(lead[2]) + TORQUE_FLOOR_NM))
    if not force:
        return none
    return {
        "consensus_force_rel_error": float(np.median([np.mean(v) for v in force.values()])),
        "consensus_torque_rel_error": float(np.median([np.mean(v) for v in torque.values()])),
    }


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
        else:
            out[k] = v
    return out
