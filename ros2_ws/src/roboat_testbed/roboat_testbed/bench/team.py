"""Benchmark of whole runs: real-time factor, wall time, CPU per process and peak memory of the
paper's scenarios (``./scripts/roboat bench --only team``). Timing targets live here, never in
tests."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

from roboat_bringup.orchestrator import Team
from roboat_bringup.team_plan import RunOptions


def _run(scenario: str, duration_s: float | None, root: Path) -> dict[str, Any]:
    run_dir = root / scenario
    team = Team(RunOptions(scenario=scenario, duration_s=duration_s, seed=1), run_dir=run_dir, echo=None)
    summary = team.run_to_end()
    metrics = summary.metrics
    stats = json.loads((run_dir / "run_stats.json").read_text())
    prefix = f"team.{scenario}"
    out = {
        f"{prefix}.rtf": metrics.get("rtf"),
        f"{prefix}.wall_s": metrics.get("wall_s"),
        f"{prefix}.sim_s": metrics.get("duration_s"),
        f"{prefix}.peak_rss_mb": metrics.get("peak_rss_mb"),
        f"{prefix}.messages_recorded": metrics.get("messages_recorded"),
        f"{prefix}.messages_dropped": metrics.get("messages_dropped"),
        f"{prefix}.nmpc_solve_ms_median": metrics.get("nmpc_solve_ms_median"),
        f"{prefix}.nmpc_solve_ms_p99": metrics.get("nmpc_solve_ms_p99"),
        f"{prefix}.ok": summary.ok,
    }
    for name, cpu_s in stats.get("cpu_s_by_process", {}).items():
        out[f"{prefix}.cpu_s.{name}"] = cpu_s
    return out


def run(quick: bool = False) -> dict[str, Any]:
    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="roboat-bench-") as tmp:
        root = Path(tmp)
        result.update(_run("parallel3", 30.0 if quick else None, root))
        if not quick:
            result.update(_run("series3", None, root))
            result.update(_run("canal65", 30.0, root))
    return result
