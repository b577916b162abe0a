"""``./scripts/roboat bench --only nmpc``: the leader's NMPC in closed loop on the structure model.

Timing (N = 3 ``parallel3`` and N = 65 ``canal65``): the default configuration drives a simulated
team (``roboat_testbed.leader_loop``, followers running the paper's consensus law) while a second
controller with ``solver: ipopt`` solves the very same problem every period (same state, same
reference, its own warm start), so both solvers are measured side by side in one run. The first
solve of each (cold start, lazy initialisation) is excluded.

Tracking: position / heading RMS of the centre of mass against the reference for each team model
the NMPC can assume (``roboat_leader.team_model``: ``instant``, ``consensus``, ``leader_only``,
obtained by telling the leader the followers' baseline that implies it) and with / without the
thrust feed-forward, on the same simulated consensus team, so the effect of each assumption is
measured. The full run adds the other solvers' timings, a plant with the composite (rigid-body
sum) model (the followers keep the paper's: at N = 65 that team diverges, reported as
``diverged_at_s``) and followers on the deadbeat fixed-gain law while the leader assumes the
paper's.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from roboat_testbed.leader_loop import ClosedLoopResult, run_closed_loop
from roboat_leader.leader_config import PARAM_SPECS, LeaderConfig, leader_config
from roboat_leader.team_model import TEAM_MODELS
from roboat_model.layout import parse_layout
from roboat_model.params import ModuleParams, load_module_params
from roboat_model.structure import composite_structure_model
from roboat_model.trajectory import Trajectory, TrajectoryBuilder

LAYOUTS = {3: "parallel3", 65: "canal65"}
DEFAULTS = {s.name: s.default for s in PARAM_SPECS}
# the followers' baseline that makes the leader assume each team model
BASELINE_OF_TEAM_MODEL = {"leader_only": "passive", "instant": "oracle", "consensus": "none"}


def bench_reference(robots: int, quick: bool) -> Trajectory:
    """N = 3: translations, a rotation in place, a combined move (as the pool experiments).
    N = 65: a canal-like run at 0.4 m/s, a straight and a bend (as the paper's simulation)."""
    if robots <= 3:
        if quick:
            return TrajectoryBuilder().hold(1.0).move(3.0, 1.5, 0.0, 12.0).move(0.0, 0.0, math.pi / 2, 12.0).build()
        return (TrajectoryBuilder().hold(2.0).move(4.0, 2.0, 0.0, 20.0).move(0.0, 0.0, math.pi / 2, 15.0)
                .move(-3.0, 3.0, -math.pi / 4, 20.0).hold(5.0).build())
    if quick:
        pieces = (("line", 2.0, 0.0), ("arc", 12.0, math.pi / 12))
        return TrajectoryBuilder().hold(1.0).path(pieces, speed=0.4, ramp_s=5.0).build()
    pieces = (("line", 10.0, 0.0), ("arc", 12.0, math.pi / 2), ("line", 5.0, 0.0))
    return TrajectoryBuilder().hold(2.0).path(pieces, speed=0.4, ramp_s=10.0).hold(5.0).build()


def team_config(robots: int, module: ModuleParams, **overrides: Any) -> LeaderConfig:
    """The defaults for a preset layout's dimensions and leader offset (as the orchestrator sets them)."""
    layout = parse_layout(LAYOUTS.get(robots, f"{robots}x1"))
    dims, offset = layout.dims(module), layout.offsets(module)[0]
    values = {
        "robots": robots, "structure_length_m": dims.length_m, "structure_width_m": dims.width_m,
        "leader_offset_x_m": float(offset[0]), "leader_offset_y_m": float(offset[1]),
        "reference_source": "topic",
        # the simulated followers of leader_loop sense at the centre of mass (no omega x r_i): the
        # leader then predicts the uncorrected team yaw they have
        "followers.model": "paper_verbatim",
    }
    return leader_config(values | overrides)


def _stats(values: np.ndarray) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    return float(np.median(values)), float(np.percentile(values, 99))


def _timing(prefix: str, res: ClosedLoopResult) -> dict[str, Any]:
    med, p99 = _stats(res.solve_ms[1:])
    imed, ip99 = _stats(res.shadow_solve_ms[1:])
    return {
        f"{prefix}median_ms": round(med, 3), f"{prefix}p99_ms": round(p99, 3),
        f"{prefix}ipopt_median_ms": round(imed, 3), f"{prefix}ipopt_p99_ms": round(ip99, 3),
        f"{prefix}speedup_vs_ipopt": round(imed / med, 2),
        f"{prefix}ipopt_max_thrust_diff_n": round(res.shadow_max_thrust_diff_n, 4),
        f"{prefix}solves": int(res.solve_ms.size),
        f"{prefix}fallbacks": int(sum(o != "solved" for o in res.outcomes)),
        f"{prefix}median_iterations": float(np.median(res.iterations)),
    }


def _tracking(prefix: str, res: ClosedLoopResult) -> dict[str, Any]:
    if math.isfinite(res.diverged_at_s):
        return {f"{prefix}.diverged_at_s": round(res.diverged_at_s, 1)}
    return {
        f"{prefix}.position_rms_m": round(res.position_rms_m, 4),
        f"{prefix}.position_max_m": round(float(res.position_errors.max()), 4),
        f"{prefix}.heading_rms_rad": round(res.heading_rms_rad, 4),
        f"{prefix}.at_limit_fraction": round(float(res.at_limit_fraction.mean()), 4),
        f"{prefix}.ff_unreachable_fraction": round(float(res.ff_unreachable_fraction.mean()), 4),
        f"{prefix}.fallbacks": int(sum(o != "solved" for o in res.outcomes)),
    }


def run(quick: bool) -> dict[str, Any]:
    module = load_module_params()
    out: dict[str, Any] = {
        "nmpc.solver": f"{DEFAULTS['solver']}+{DEFAULTS['qp_solver']}", "nmpc.team_model": "consensus",
        "nmpc.thrust_feedforward": str(DEFAULTS["thrust_feedforward"]).lower(),
        "nmpc.horizon_steps": int(round(DEFAULTS["horizon_s"] * DEFAULTS["control_rate_hz"])),
        "nmpc.simulated_team": "paper structure model + N-1 followers on the paper's consensus law, exact at 10 Hz",
    }
    for robots in (3, 65):
        traj = bench_reference(robots, quick)
        duration = traj.duration_s + 1.0
        prefix = "nmpc." if robots == 3 else f"nmpc.n{robots}."
        out[f"{prefix}reference_s"] = round(traj.duration_s, 1)
        cfg = team_config(robots, module)
        ipopt = replace(cfg, solver="ipopt", max_iter=100)
        out.update(_timing(prefix, run_closed_loop(cfg, module, traj, duration, team="consensus", shadow=ipopt)))
        if not quick:
            for name, other in (("sqp_qrqp", replace(cfg, qp_solver="qrqp")),
                                ("sqp_exact", replace(cfg, solver="sqp_exact", max_iter=100)),
                                ("fatrop", replace(cfg, solver="fatrop", max_iter=100))):
                res = run_closed_loop(cfg, module, traj, duration, team="consensus", shadow=other)
                med, p99 = _stats(res.shadow_solve_ms[1:])
                out[f"{prefix}{name}_median_ms"] = round(med, 3)
                out[f"{prefix}{name}_p99_ms"] = round(p99, 3)
        out.update(_comparison(module, robots, traj, duration, quick))
    out["nmpc.tracking.summary"] = "; ".join(out.pop(f"_summary{n}") for n in (3, 65))
    return out


def _comparison(module: ModuleParams, robots: int, traj: Trajectory, duration: float,
                quick: bool) -> dict[str, Any]:
    """Tracking on the simulated consensus team for each team model, with / without feed-forward."""
    out: dict[str, Any] = {}
    rms = {}
    for team_model in TEAM_MODELS:
        for ff in (True, False):
            if quick and not ff and team_model != "consensus":
                continue
            cfg = team_config(robots, module, thrust_feedforward=ff,
                              **{"followers.baseline": BASELINE_OF_TEAM_MODEL[team_model]})
            res = run_closed_loop(cfg, module, traj, duration, team="consensus")
            key = f"nmpc.tracking.n{robots}.{team_model}.ff_{'on' if ff else 'off'}"
            out.update(_tracking(key, res))
            rms[(team_model, ff)] = (res.position_rms_m, res.heading_rms_rad)
    if not quick:
        cfg = team_config(robots, module)
        # what the paper's model leaves out: the plant is the rigid-body sum of the modules
        res = run_closed_loop(cfg, module, traj, duration, team="consensus",
                              plant_model=composite_structure_model(module, parse_layout(LAYOUTS[robots])))
        out.update(_tracking(f"nmpc.tracking.n{robots}.composite_plant", res))
        # the followers run the deadbeat fixed-gain law (g = 1) while the leader assumes the paper's
        res = run_closed_loop(cfg, module, traj, duration, team="consensus", follower_gain=1.0)
        out.update(_tracking(f"nmpc.tracking.n{robots}.followers_fixed_gain_g1", res))
    out[f"_summary{robots}"] = f"N={robots} position/heading RMS on a simulated consensus team: " + ", ".join(
        f"{tm}{'' if ff else ' (no ff)'} {p:.3f} m/{h:.3f} rad" for (tm, ff), (p, h) in rms.items())
    return out
