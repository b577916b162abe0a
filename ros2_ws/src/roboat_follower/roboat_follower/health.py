"""What the follower reports on /diagnostics, one entry per concern (pure: the node only wraps it)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from roboat_follower.consensus import convergence_periods
from roboat_model.consensus_mode import common_pole
from roboat_follower.controller import FollowerController


@dataclass(frozen=True)
class Concern:
    name: str  # "law" | "estimate"
    level: str  # "ok" | "warn" | "error"
    message: str
    values: dict[str, object]


def law_concern(controller: FollowerController) -> Concern:
    cfg = controller.config
    g = controller.law.gain()
    values: dict[str, object] = {
        "law": cfg.law,
        "structure_model": cfg.structure_model,
        "baseline": cfg.baseline,
        "robots": cfg.robots,
        "model_scale": cfg.model_scale,
        "share_gain": g,
        "common_pole": common_pole(g, cfg.robots, cfg.model_scale),
        "convergence_time_s": convergence_periods(g, cfg.robots) * cfg.period_s,
        "wrench_x_n": float(controller.state[0]),
        "wrench_y_n": float(controller.state[1]),
        "torque_z_nm": float(controller.state[2]),
        "saturated_count": controller.counts["saturated"],
    }
    values.update({f"{mode}_count": controller.counts[mode] for mode in ("law", "decay", "oracle", "passive")})
    if cfg.baseline != "none":
        return Concern("law", "warn", f"baseline {cfg.baseline}: outside the communication-free system", values)
    if not cfg.model_stable:
        return Concern("law", "warn", f"model_scale {cfg.model_scale:g} >= N/(N-1): the law diverges", values)
    return Concern("law", "ok", f"{cfg.law} law, N = {cfg.robots}", values)


def estimate_concern(controller: FollowerController, age_s: float | None, rejected: Counter[str],
                     matcher_counts: Counter[str], last_reason: str) -> Concern:
    values: dict[str, object] = {
        "age_s": float("nan") if age_s is None else age_s,
        "timeout_s": controller.config.estimate_timeout_s,
        "rejected_count": sum(rejected.values()),
        "old_stamp_count": matcher_counts["old"],
        "incomplete_count": matcher_counts["dropped"],
        "late_count": matcher_counts["late"],
        "last_reject": last_reason,
    }
    values.update({f"rejected_{source}_count": n for source, n in sorted(rejected.items())})
    if age_s is None:
        return Concern("estimate", "warn", "no estimate yet", values)
    if age_s > controller.config.estimate_timeout_s:
        return Concern("estimate", "error", "estimate stale: decaying to zero", values)
    if controller.last_mode == "decay":
        return Concern("estimate", "error", f"decaying to zero: {controller.last_reason}", values)
    return Concern("estimate", "ok", "ok", values)
