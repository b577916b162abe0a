"""The leader's health, one status per concern (nmpc, estimate, reference, actuation, disturbance),
as plain data (the node publishes it on /diagnostics). Keys carry their units."""

from __future__ import annotations

import numpy as np

from roboat_leader.leader_core import LeaderCommand, LeaderController
from roboat_runtime.diagnostics import ERROR, OK, WARN, Status

NAN = float("nan")


def leader_statuses(core: LeaderController, last: LeaderCommand | None, recent_solve_ms: list[float],
                    rejected: dict[str, int], reference_source: str, reference_digest: str = "") -> list[Status]:
    """``recent_solve_ms``: the solve times since the previous report (wall time, reporting only);
    ``reference_digest``: of the reference in use (roboat_model.reference_digest), which the run
    report matches against the recorded ones."""
    c = core.nmpc.counters
    s = core.stats
    res = last.nmpc if last is not None else None
    times = np.asarray(recent_solve_ms, dtype=float)
    nmpc_level = OK if c.consecutive_failures == 0 else (ERROR if last is not None and last.outcome == "hold" else WARN)
    nmpc = Status.from_values("nmpc", nmpc_level, f"last solve: {res.outcome if res else 'none'}", {
        "solver": f"{core.cfg.solver}" + (f"+{core.cfg.qp_solver}" if core.cfg.solver.startswith("sqp") else ""),
        "team_model": core.team.kind,
        "solve_ms": float(res.solve_ms) if res else NAN,
        "solve_ms_median": float(np.median(times)) if times.size else NAN,
        "solve_ms_max": float(np.max(times)) if times.size else NAN,
        "iterations": res.iterations if res else 0,
        "status": res.solver_status if res else "",
        "outcome": last.outcome if last else "",
        "cost": float(res.cost) if res else NAN,
        "solves": c.solves,
        "failures": c.failures,
        "consecutive_failures": c.consecutive_failures,
        "fallback_plan_steps": c.fallback_steps,
        "safe_holds": c.holds,
        "failure_statuses": ",".join(f"{k}:{v}" for k, v in sorted(c.statuses.items())),
    })
    holding = last is not None and last.hold_reason in ("invalid_estimate", "stale_estimate")
    estimate = Status.from_values("estimate", WARN if holding else OK,
                                  f"holding: {last.hold_reason}" if holding else "ok", {
        "age_s": float(s.last_age_s),
        "commands": s.commands,
        "invalid_holds": s.holds["invalid_estimate"],
        "stale_holds": s.holds["stale_estimate"],
        "ignored_old_stamps": s.ignored_old_stamps,
        "rejected_count": rejected.get("ekf/odom", 0),
    })
    ref = core.reference
    reference = Status.from_values("reference", OK if ref is not None else WARN,
                                   "loaded" if ref is not None else "no reference", {
        "source": reference_source,
        "digest": reference_digest,
        "duration_s": float(ref.traj.duration_s) if ref else NAN,
        "start_s": float(ref.start_s) if ref else NAN,
        "end_s": float(ref.end_s) if ref else NAN,
        "no_reference_holds": s.holds["no_reference"],
        "rejected_count": rejected.get("reference", 0),
    })
    at_limit = last.at_limit_fraction if last else 0.0
    ff_out = last.ff_unreachable_fraction if last else 0.0
    beyond = ff_out > 0.0
    beyond_message = "reference beyond the thrusters' reach: tracked as well as the limits allow"
    actuation = Status.from_values("actuation", WARN if beyond else OK, beyond_message if beyond else "ok", {
        "at_limit_fraction": float(at_limit),
        "ff_unreachable_fraction": float(ff_out),
        "thrusts_n": np.asarray(last.thrusts_n if last else np.zeros(4), dtype=float),
    })
    return [nmpc, estimate, reference, actuation, disturbance_status(core)]


def disturbance_status(core: LeaderController) -> Status:
    """The estimated unmodelled wrench on the structure (offset-free); WARN while it sits at its
    bound (the whole team's thrust: the disturbance is beyond what any command can answer)."""
    obs = core.disturbance
    if obs is None:
        return Status.from_values("disturbance", OK, "not estimated (disturbance_model none)", {"model": "none"})
    at_bound = bool(np.any(np.abs(obs.estimate) >= obs.bound))
    d = obs.estimate
    return Status.from_values("disturbance", WARN if at_bound else OK,
                              "at the bound: beyond the team's thrust" if at_bound else "ok", {
        "model": core.cfg.disturbance_model,
        "force_x_n": float(d[0]), "force_y_n": float(d[1]), "torque_z_nm": float(d[2]),
        "bound_force_n": float(obs.bound[0]), "bound_torque_nm": float(obs.bound[2]),
        "updates_count": obs.updates, "bound_hits_count": obs.bound_hits,
        "time_constant_s": core.cfg.disturbance_time_constant_s,
    })
