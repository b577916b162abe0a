"""What the follower reports on /diagnostics, one status per concern, law and estimate (pure: the
node only publishes it)."""

from __future__ import annotations

from collections import Counter

from roboat_model.consensus_mode import common_pole
from roboat_model.identification import AXES
from roboat_follower.controller import FollowerController
from roboat_runtime.diagnostics import ERROR, OK, WARN, Status


def law_status(controller: FollowerController) -> Status:
    cfg = controller.config
    variant = cfg.variant
    g = controller.law.gain()
    alpha = variant.effective_alpha(cfg.robots)
    values: dict[str, object] = {
        "law": variant.law,
        "model": variant.model,
        "baseline": variant.baseline,
        "robots": cfg.robots,
        "model_scale": variant.model_scale,
        "share_gain": g,
        "share_scale": controller.law.share_scale,
        "common_pole": common_pole(g, cfg.robots, alpha),
        "convergence_time_s": controller.law.convergence_time_s(),
        "wrench_x_n": float(controller.state[0]),
        "wrench_y_n": float(controller.state[1]),
        "torque_z_nm": float(controller.state[2]),
        "saturated_count": controller.counts["saturated"],
    }
    values.update({f"{mode}_count": controller.counts[mode] for mode in ("law", "decay", "oracle", "passive",
                                                                        "identify")})
    identified = controller.identified
    values["identification"] = variant.identification
    if identified is not None:
        for axis, name in enumerate(AXES):
            values[f"identified_scale_{name}"] = float(identified.alpha[axis])
            values[f"identified_fit_{name}"] = identified.fit[axis]
            values[f"identified_relative_se_{name}"] = identified.relative_se[axis]
            values[f"identified_samples_{name}"] = identified.samples[axis]
        refused = [name for name, ok in zip(AXES, identified.ok) if not ok]
        if refused:
            return Status.from_values("law", WARN, f"identification without a fit on {', '.join(refused)}: the "
                                      "model as given there", values)
    return Status.from_values("law", OK, f"{variant.law} law, {variant.model} model, N = {cfg.robots}", values)


def estimate_status(controller: FollowerController, age_s: float | None, rejected: Counter[str],
                    matcher_counts: Counter[str], last_reason: str) -> Status:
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
        return Status.from_values("estimate", WARN, "no estimate yet", values)
    if age_s > controller.config.estimate_timeout_s:
        return Status.from_values("estimate", ERROR, "estimate stale: decaying to zero", values)
    if controller.last_mode == "decay":
        return Status.from_values("estimate", ERROR, f"decaying to zero: {controller.last_reason}", values)
    return Status.from_values("estimate", OK, "ok", values)
