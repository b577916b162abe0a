"""The pool scenarios over seeds (``./scripts/roboat bench --only seeds``): what a figure of one
seed is worth. Each of parallel3 and series3 runs with seeds 1..5 (quick: 1..2, 30 s); the keys
give every seed's tracking and consensus and their medians, e.g.
``seeds.parallel3.consensus_force_rel_error.median``. Tuned figures are measured here, never
asserted in tests."""

from __future__ import annotations

import statistics
import tempfile
from pathlib import Path
from typing import Any

from roboat_bringup.orchestrator import Team
from roboat_bringup.team_plan import RunOptions

KEYS = ("position_rms_m", "heading_rms_deg", "consensus_force_rel_error", "consensus_force_rel_error_floor",
        "follower_force_share", "follower_thrust_fraction", "messages_dropped")


def seed_rows(scenario: str, seeds: range, duration_s: float | None, root: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    values: dict[str, list[float]] = {key: [] for key in KEYS}
    for seed in seeds:
        team = Team(RunOptions(scenario=scenario, seed=seed, duration_s=duration_s), run_dir=root / f"{scenario}-{seed}",
                    echo=None)
        metrics = team.run_to_end().metrics
        for key in KEYS:
            value = metrics.get(key)
            out[f"seeds.{scenario}.{key}.s{seed}"] = value
            if isinstance(value, (int, float)):
                values[key].append(float(value))
    for key, series in values.items():
        if series:
            out[f"seeds.{scenario}.{key}.median"] = round(statistics.median(series), 6)
            out[f"seeds.{scenario}.{key}.max"] = round(max(series), 6)
    return out


def run(quick: bool = False) -> dict[str, Any]:
    seeds, duration = (range(1, 3), 30.0) if quick else (range(1, 6), None)
    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="roboat-bench-seeds-") as tmp:
        for scenario in ("parallel3", "series3"):
            result.update(seed_rows(scenario, seeds, duration, Path(tmp)))
    return result
