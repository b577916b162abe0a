"""The leader's health, one status per concern, as plain data (the node turns it into a
diagnostic_msgs/DiagnosticArray). Keys carry their units."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roboat_leader.leader_core import LeaderCommand, LeaderController

OK, WARN, ERROR = 0, 1, 2


@dataclass(frozen=True)
class Status:
    concern: str  # "nmpc" | "estimate" | "reference" | "actuation"
    level: int
    message: str
    values: dict[str, str]


def _fmt(value: float, digits: int = 4) -> str:
    return "nan" if not math.isfinite(value) else f"{value:.{digits}g}"


def leader_statuses(core: LeaderController, last: LeaderCommand | None, recent_solve_ms: list[float],
                    rejected: dict[str, int], reference_source: str) -> list[Status]:
    """``recent_solve_ms``: the solve times since the previous report (wall time, reporting only)."""
    c = core.nmpc.counters
    s = core.stats
    res = last.nmpc if last is not None else None
    times = np.asarray(recent_solve_ms, dtype=float)
    nmpc_level = OK if c.consecutive_failures == 0 else (ERROR if last is not None and last.outcome == "hold" else WARN)
    nmpc = Status("nmpc", nmpc_level, f"last solve: {res.outcome if res else 'none'}", {
        "solver": f"{core.cfg.solver}" + (f"+{core.cfg.qp_solver}" if core.cfg.solver.startswith("sqp") else ""),
        "team_model": core.cfg.team_model,
        "solve_ms": _fmt(res.solve_ms if res else float("nan")),
        "solve_ms_median": _fmt(float(np.median(times)) if times.size else float("nan")),
        "solve_ms_max": _fmt(float(np.max(times)) if times.size else float("nan")),
        "iterations": str(res.iterations if res else 0),
        "status": res.solver_status if res else "",
        "outcome": last.outcome if last else "",
        "cost": _fmt(res.cost if res else float("nan"), 6),
        "solves": str(c.solves),
        "failures": str(c.failures),
        "consecutive_failures": str(c.consecutive_failures),
        "fallback_plan_steps": str(c.fallback_steps),
        "safe_holds": str(c.holds),
        "failure_statuses": ",".join(f"{k}:{v}" for k, v in sorted(c.statuses.items())),
    })
    holding = last is not None and last.hold_reason in ("invalid_estimate", "stale_estimate")
    estimate = Status("estimate", WARN if holding else OK,
                      f"holding: {last.hold_reason}" if holding else "ok", {
        "age_s": _fmt(s.last_age_s),
        "commands": str(s.commands),
        "invalid_holds": str(s.holds["invalid_estimate"]),
        "stale_holds": str(s.holds["stale_estimate"]),
        "ignored_old_stamps": str(s.ignored_old_stamps),
        "rejected_count": str(rejected.get("ekf/odom", 0)),
    })
    ref = core.reference
    reference = Status("reference", OK if ref is not None else WARN, "loaded" if ref is not None else "no reference", {
        "source": reference_source,
        "duration_s": _fmt(ref.traj.duration_s if ref else float("nan")),
        "start_s": _fmt(ref.start_s if ref else float("nan")),
        "end_s": _fmt(ref.end_s if ref else float("nan")),
        "no_reference_holds": str(s.holds["no_reference"]),
        "rejected_count": str(rejected.get("reference", 0)),
    })
    at_limit = last.at_limit_fraction if last else 0.0
    ff_out = last.ff_unreachable_fraction if last else 0.0
    beyond = ff_out > 0.0
    actuation = Status("actuation", WARN if beyond else OK,
                       "reference beyond the thrusters' reach: tracked as well as the limits allow" if beyond
                       else "ok", {
        "at_limit_fraction": _fmt(at_limit),
        "ff_unreachable_fraction": _fmt(ff_out),
        "thrusts_n": ",".join(_fmt(float(v)) for v in (last.thrusts_n if last else np.zeros(4))),
    })
    return [nmpc, estimate, reference, actuation]
