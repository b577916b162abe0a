"""``DIR/metrics.json`` and ``DIR/report/`` (figures as PNG and SVG, ``run.gif``) of a recorded run
(``./scripts/roboat report DIR``).

Everything comes from the bag, the manifest and ``run_stats.json`` (what the orchestrator measured
while it ran), so a report can be regenerated at any time.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from roboat_follower.stability import plant_structure_model
from roboat_model.errors import ConfigError
from roboat_model.layout import parse_layout
from roboat_model.params import module_params_from_mapping

from roboat_bringup.fault_report import fault_metrics
from roboat_bringup.consensus_floor import Wrenches, floor_metrics, ideal_run
from roboat_bringup.geometry import footprint_clearance
from roboat_bringup.metrics import (CONSENSUS_FROM_S, consensus_errors, follower_share, follower_thrust_fraction,
                                    leader_force_sd, leader_saturated_fraction, percentile, rounded, team_span_from,
                                    tracking_errors, velocity_errors)
from roboat_bringup.run_counters import counter_metrics
from roboat_bringup.run_data import RunData, read_run
from roboat_runtime.run_stats import write_json_atomic
from roboat_bringup.scenarios import get_scenario

TRACKING_KEYS = ("position_rms_m", "max_position_error_m", "heading_rms_deg", "max_heading_error_deg", "speed_rms_m_s",
                 "yaw_rate_rms_deg_s")
ANIMATION = "run.gif"
TIMING_FIELDS = ("wall_s", "rtf", "ready_s", "nmpc_solve_ms_median", "nmpc_solve_ms_p99", "peak_rss_mb")


def _solve_times(run_dir: Path, diagnostics: list[tuple[float, str, dict[str, str]]]) -> list[float]:
    path = run_dir / "stats" / "nmpc_solve_ms.json"
    if path.exists():
        return [float(v) for v in json.loads(path.read_text())]
    values = []
    for _t, name, kv in diagnostics:
        if "leader" in name and "solve_ms" in kv:
            try:
                values.append(float(kv["solve_ms"]))
            except ValueError:
                pass
    return values


def _plant_count(diagnostics: list[tuple[float, str, dict[str, str]]], key: str) -> int | None:
    """The plant's count ``key`` of its clock status, as of its last report (None if it sent none:
    --plant none, or a run of a version without it)."""
    counts = [int(kv[key]) for _t, _name, kv in diagnostics if kv.get(key, "").isdigit()]
    return max(counts) if counts else None


def deadline_metrics(diagnostics: list[tuple[float, str, dict[str, str]]]) -> dict[str, int | None]:
    """Did the team keep its deadlines? ``lockstep_timeouts``: periods a lockstep plant stepped
    without every command (non-zero: the run is not reproducible); ``late_commands``: commands
    that came too late for their period (lockstep: after it had run; realtime: more than one
    period after their stamp), of ``commands_received``; ``missed_periods``: periods the plant
    ran without some live robot's command for them."""
    return {
        "lockstep_timeouts": _plant_count(diagnostics, "lockstep_timeouts_count"),
        "commands_received": _plant_count(diagnostics, "commands_received_count"),
        "late_commands": _plant_count(diagnostics, "late_commands_count"),
        "missed_periods": _plant_count(diagnostics, "missed_periods_count"),
    }


def _ideal_run(manifest: dict[str, Any], data: RunData) -> Wrenches | None:
    """The wrenches of the ideal run (``consensus_floor``) at the run's leader periods."""
    params = manifest["parameters"]
    if 1 not in data.wrench or "follower" not in params:
        return None
    try:
        module = module_params_from_mapping(manifest["module_params"])
        layout = parse_layout(manifest["layout"]["rows"])
        # with --plant none the plant is not ours: the floor then assumes the paper's model
        plant = plant_structure_model(module, layout, params.get("plant", {}).get("structure_model", "paper"))
        return ideal_run(data.reference, data.wrench[1][0], layout, module, params["follower"], plant)
    except ConfigError:
        return None  # a run of an older version whose parameters this one no longer knows: no floor


def mission_start_s(data: RunData) -> float:
    """When the run's reference starts (after the team's identification manoeuvre, if it ran one):
    tracking and the team's figures are the mission's, from there on."""
    return float(data.reference.t[0]) if data.reference is not None and len(data.reference.t) else 0.0


def _team_span_from(manifest: dict[str, Any], data: RunData) -> float:
    """``metrics.team_span_from`` for the run's followers (law, gain, rate from the manifest), from
    the leader's first wrench; CONSENSUS_FROM_S without followers or with parameters this version
    does not know."""
    follower = manifest["parameters"].get("follower")
    t0 = mission_start_s(data)
    t_first = max(t0, float(data.wrench[1][0][0]) if 1 in data.wrench and len(data.wrench[1][0]) else 0.0)
    if not follower:
        return t0 + CONSENSUS_FROM_S
    try:
        span = team_span_from(follower["law"], int(manifest["layout"]["robots"]), 1.0 / float(follower["control_rate_hz"]),
                              float(follower["share_gain"]), t_first)
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        span = CONSENSUS_FROM_S
    return max(span, t0 + CONSENSUS_FROM_S)  # never before the consensus errors' start


def team_share_metrics(manifest: dict[str, Any], data: RunData) -> dict[str, Any]:
    """team_span_from_s, follower_thrust_fraction, leader_force_sd_n, leader_saturated_fraction."""
    t_from = _team_span_from(manifest, data)
    return {
        "team_span_from_s": t_from,
        "follower_thrust_fraction": follower_thrust_fraction(data.wrench, t_from),
        "leader_force_sd_n": leader_force_sd(data.wrench, t_from),
        "leader_saturated_fraction": leader_saturated_fraction(*data.leader_thrust, t_from,
                                                               float(manifest["module_params"]["thrust_max_n"])),
    }


def make_report(run_dir: Path, figures_too: bool = True) -> dict[str, Any]:
    """Write metrics.json and, with ``figures_too``, report/ (``write_figures``); return the metrics.
    (An interrupted run skips the figures: drawing them is most of a stop's time on a loaded machine.)"""
    run_dir = Path(run_dir)
    manifest = json.loads((run_dir / "manifest.json").read_text())
    stats = json.loads((run_dir / "run_stats.json").read_text()) if (run_dir / "run_stats.json").exists() else {}
    data = read_run(run_dir)
    if data.reference is None:
        print(f"roboat report: warning: {data.reference_note}", file=sys.stderr)
    module = manifest["module_params"]
    size = (module["length_a_m"], module["width_b_m"])
    scenario = get_scenario(manifest["scenario"])
    walls = [np.asarray(w) for w in scenario.walls]
    metrics: dict[str, Any] = {
        "scenario": manifest["scenario"],
        "robots": manifest["layout"]["robots"],
        "layout": manifest["layout"]["name"],
        "seed": manifest["seed"],
        "mode": manifest["mode"],
        "noise": manifest["noise"],
        "tracking_point": "structure centre of mass (ground truth vs reference)",
        # the reference the leader reported using (run_data.choose_reference), never any other
        "reference_scored": data.reference_note,
        "duration_s": float(data.truth_t[-1] - data.truth_t[0]) if len(data.truth_t) else None,
    }
    wall_s = stats.get("wall_s")
    metrics["wall_s"] = wall_s
    metrics["rtf"] = (metrics["duration_s"] / wall_s) if (wall_s and metrics["duration_s"]) else None
    t0 = mission_start_s(data)
    mission = data.truth_t >= t0 - 1e-9
    if data.reference is not None and np.any(mission):
        metrics.update(tracking_errors(data.truth_t[mission], data.truth_eta[mission], data.reference))
        metrics.update(velocity_errors(data.truth_t[mission], data.truth_nu[mission], data.reference))
    else:  # no mission (a run that ended within its identification manoeuvre): nothing tracked
        metrics.update(dict.fromkeys(TRACKING_KEYS))
    metrics.update(consensus_errors(data.wrench, t0 + CONSENSUS_FROM_S, ref=data.reference))
    ideal = _ideal_run(manifest, data)
    metrics.update(floor_metrics(ideal, data.reference, t0 + CONSENSUS_FROM_S))
    metrics["follower_force_share"] = follower_share(data.wrench, t0 + CONSENSUS_FROM_S)
    metrics.update(team_share_metrics(manifest, data))
    clearance = footprint_clearance(data.modules_eta[::5], *size, walls) if walls else None
    metrics["min_wall_clearance_m"] = clearance
    solves = _solve_times(run_dir, data.diagnostics)
    metrics["nmpc_solve_ms_median"] = percentile(solves, 50)
    metrics["nmpc_solve_ms_p99"] = percentile(solves, 99)
    metrics.update(deadline_metrics(data.diagnostics))
    metrics.update(counter_metrics(data.diagnostics))
    metrics["messages_recorded"] = data.message_count
    # per topic, so a reader can tell sim-time streams (equal for equal seeds) from /diagnostics,
    # which the plant also publishes on its wall clock (a stalled lockstep must still report)
    metrics["messages_recorded_by_topic"] = data.messages_by_topic
    metrics["messages_dropped"] = stats.get("messages_dropped")
    metrics["peak_rss_mb"] = stats.get("peak_rss_mb")
    metrics["ready_s"] = stats.get("ready_s")  # the start-up: from the command's start to every node ready
    metrics["abort_reason"] = stats.get("abort_reason")  # why the run ended early (a crash, the watchdog, ...)
    specs = manifest.get("faults", [])  # run --fault; without any, no second pass over the bag
    metrics["faults"] = fault_metrics(specs, run_dir / "bag") if specs else []
    metrics = rounded(metrics)
    write_json_atomic(run_dir / "metrics.json", metrics)  # whole or not at all (a full disk)
    if not figures_too:
        return metrics
    write_figures(run_dir / "report", data, manifest, walls, size, ideal, t0 + CONSENSUS_FROM_S)
    return metrics


def write_figures(out: Path, data: RunData, manifest: dict[str, Any], walls: list[np.ndarray],
                  size: tuple[float, float], ideal: Wrenches | None, consensus_from_s: float) -> list[Path]:
    """The paper's figures (``<name>.png`` and ``.svg``) and the animation ``run.gif`` in ``out``,
    each titled with the run's scenario, seed and commit; the paths written. ``consensus_from_s``:
    where metrics.json's consensus medians start."""
    # matplotlib: seconds to import, only for the figures
    from roboat_bringup import animation, figures
    from roboat_bringup.figure_style import RunLabel

    out.mkdir(exist_ok=True)
    label = RunLabel.from_manifest(manifest)
    written = [
        *figures.trajectory(data, walls, size, label, out / "trajectory"),
        *figures.orientation(data, label, out / "orientation"),
        *figures.velocities(data, label, out / "velocities"),
        *figures.forces(data, label, out / "forces"),
        *figures.consensus(data, label, out / "consensus", ideal, consensus_from_s),
    ]
    gif = animation.animate(data, walls, size, label, out / ANIMATION)
    return written + ([gif] if gif is not None else [])
