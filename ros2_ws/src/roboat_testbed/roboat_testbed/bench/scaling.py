"""How a team's cost grows with N (``./scripts/roboat bench --only scaling``): the team of each
of ROBOTS, in the most nearly square layout of N modules (``squareN``,
``roboat_model.layout.square_layout``; N = 65 is canal65's own), runs the first DURATION_S of the
``basin`` scenario (canal65's hold, its 10 s ramp to 0.4 m/s and a straight: the same reference
for every N), seed 1, paper noise, lockstep, recorder on. The basin has canal65's parameters,
those set for large teams (20 Hz IMUs, the followers' model_scale 0.9), so every N runs the same
node settings; its open water keeps the 129-robot square (12 x 11 modules, 10.8 x 4.95 m) over
4 m from its walls along the reference (tested), where canal65's 7 m canal would leave it 1 m,
less than its heading swings in those 20 s take (±10° at N = 17 on that reference). Each row's
``min_wall_clearance_m`` says what the run kept.

The JSON key ``scaling`` holds one row per N (:func:`scaling_row`): ``robots``, ``rtf``,
``cpu_ms_per_period``, ``peak_rss_mb``, ``ready_s``, ``messages_dropped``,
``nmpc_solve_ms_median`` and a few more. ``cpu_ms_per_period`` is what docs/performance.md calls
it: the team's CPU time (every process, every thread: user + system) from the plant's start to
the end of the simulated run, divided by the control periods simulated. The processes' whole
lives (``run_stats.json``'s ``cpu_s_by_process``) also hold their start-up (imports, the NMPC's
set-up, discovery) and their shutdown, which would swamp a short run's periods at small N; their
sum is kept as ``cpu_s_total``. ``scaling.png`` beside ``--out`` draws the RTF and the CPU per
period against N. ``--quick`` runs N = 1 and 3 (a smoke run).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from roboat_bringup.orchestrator import Team, TeamError
from roboat_bringup.team import process_group
from roboat_bringup.team_plan import RunOptions

ROBOTS = (1, 3, 9, 17, 33, 65, 129)
QUICK_ROBOTS = (1, 3)
SCENARIO = "basin"
DURATION_S = 20.0  # simulated: the hold, the ramp and 7 s at speed
READY_TIMEOUT_S = 300.0  # the start-up of 129 robots' nodes on two cores (the orchestrator's default: 90 s)
PROCESS_TYPES = ("plant", "robots", "recorder")
# taken from metrics.json as they are (run_stats.json for the first four when there is no report)
METRIC_KEYS = ("rtf", "peak_rss_mb", "ready_s", "messages_dropped", "nmpc_solve_ms_median", "nmpc_solve_ms_p99",
               "lockstep_timeouts", "min_wall_clearance_m", "position_rms_m", "duration_s", "wall_s")
STATS_FALLBACK = ("peak_rss_mb", "ready_s", "messages_dropped", "wall_s")


def team_options(robots: int) -> RunOptions:
    """The run of one row: the basin's first DURATION_S with N robots in the squareN layout."""
    return RunOptions(scenario=SCENARIO, layout=f"square{robots}", duration_s=DURATION_S, seed=1)


def cpu_s_by_process(team: Team) -> dict[str, float]:
    """Every process's CPU time so far (user + system, s), sampled now."""
    team.rss.sample()
    return {p.name: team.rss.cpu_s_by_pid.get(p.pid, 0.0) for p in team.processes}


def scaling_row(robots: int, metrics: dict[str, Any], run_stats: dict[str, Any], cpu_s_at_start: dict[str, float] | None,
                cpu_s_at_end: dict[str, float] | None, control_rate_hz: float) -> dict[str, Any]:
    """One row of the table from a run's metrics.json and run_stats.json and the processes' CPU
    times at the plant's start and at the end of the simulated run (None: the run never got
    there; the CPU figures are then None)."""
    row: dict[str, Any] = {"robots": robots, "layout": metrics.get("layout"),
                           "processes": len(run_stats.get("cpu_s_by_process", {}))}
    row.update({key: metrics.get(key) for key in METRIC_KEYS})
    for key in STATS_FALLBACK:
        if row[key] is None:
            row[key] = run_stats.get(key)
    periods = round(metrics["duration_s"] * control_rate_hz) if metrics.get("duration_s") else 0
    row["periods"] = periods
    row["cpu_ms_per_period"] = None
    row["cpu_ms_per_period_by_type"] = None
    if cpu_s_at_start is not None and cpu_s_at_end is not None and periods > 0:
        by_type = dict.fromkeys(PROCESS_TYPES, 0.0)
        for name, end_s in cpu_s_at_end.items():
            by_type[process_group(name)] += end_s - cpu_s_at_start.get(name, 0.0)
        row["cpu_ms_per_period"] = round(1e3 * sum(by_type.values()) / periods, 2)
        row["cpu_ms_per_period_by_type"] = {k: round(1e3 * v / periods, 2) for k, v in by_type.items()}
    row["cpu_s_total"] = round(sum(run_stats.get("cpu_s_by_process", {}).values()), 2)
    return row


def run_row(robots: int, root: Path) -> dict[str, Any]:
    """Run the team of ``robots`` (start, wait for the graph, start the plant, run to the end,
    finish: the orchestrator's API) with the CPU read at the plant's start and at the end of the
    simulated run, and make its row."""
    run_dir = root / f"n{robots}"
    team = Team(team_options(robots), run_dir=run_dir, echo=None)
    at_start = at_end = None
    try:
        team.start()
        team.wait_ready(timeout_s=READY_TIMEOUT_S)
        at_start = cpu_s_by_process(team)
        team.start_plant()
        if team.wait_done():
            at_end = cpu_s_by_process(team)
    except TeamError as err:
        team.failures.append(str(err))
    except BaseException:
        team.finish()
        raise
    summary = team.finish()
    stats_path = run_dir / "run_stats.json"
    run_stats = json.loads(stats_path.read_text()) if stats_path.exists() else {}
    row = scaling_row(robots, summary.metrics, run_stats, at_start, at_end, team.plan.control_rate_hz)
    row.update({"ok": summary.ok, "failures": summary.failures, "load_avg_1min": round(os.getloadavg()[0], 2)})
    return row


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import LogFormatter, NullLocator, ScalarFormatter

    rows = sorted(rows, key=lambda r: r["robots"])
    n = [r["robots"] for r in rows]
    nan = float("nan")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    axes[0].plot(n, [r["rtf"] if r["rtf"] is not None else nan for r in rows], marker="o")
    axes[0].axhline(1.0, color="0.5", lw=0.8, ls="--")
    axes[0].set_ylabel("real-time factor (simulated s / wall s)")
    axes[1].plot(n, [r["cpu_ms_per_period"] if r["cpu_ms_per_period"] is not None else nan for r in rows],
                 marker="o", color="k", label="team")
    for kind in PROCESS_TYPES:
        axes[1].plot(n, [(r["cpu_ms_per_period_by_type"] or {}).get(kind, nan) for r in rows], marker=".", lw=1,
                     label=kind)
    axes[1].set_ylabel("CPU per control period [ms]")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(n, [str(k) for k in n])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(LogFormatter(labelOnlyBase=False))
        ax.set_xlabel("robots N (squareN layout)")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Team cost against N ({SCENARIO}'s first {DURATION_S:g} s, seed 1, lockstep, recorder on)")
    fig.savefig(path, dpi=200)
    plt.close(fig)
    return path


def run(quick: bool = False, out: Path | None = None) -> dict[str, Any]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="roboat-bench-scaling-") as tmp:
        for robots in QUICK_ROBOTS if quick else ROBOTS:
            rows.append(run_row(robots, Path(tmp)))
    result: dict[str, Any] = {"scaling": rows}
    if out is not None:
        result["scaling.png"] = str(plot(rows, out.with_name("scaling.png")))
    return result
