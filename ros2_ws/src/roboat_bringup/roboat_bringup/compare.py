"""``./scripts/roboat compare DIR [DIR ...]``: recorded runs side by side (pure: reads JSON only).

One row per run: what differs from the first run's configuration (scenario, trajectory file, seed,
noise, mode and every node parameter from ``manifest.json``) and the key figures of its
``metrics.json``, as a Markdown table, so that comparing controllers is one command and the table
says what was changed.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable

from roboat_bringup.set_syntax import set_value_text
from roboat_model.errors import ConfigError

DEFAULT_KEYS = ("position_rms_m", "heading_rms_deg", "max_position_error_m", "consensus_force_rel_error",
                "consensus_force_rel_error_floor", "consensus_torque_rel_error", "follower_force_share",
                "follower_thrust_fraction", "leader_force_sd_n", "min_wall_clearance_m", "messages_dropped", "rtf")
RUN_FIELDS = ("scenario", "trajectory_file", "seed", "noise", "mode", "plant")
# set by the orchestrator for every run, so they differ between any two runs and say nothing
PER_RUN_PARAMETERS = {"output_dir", "reference_file", "topics"}
_ABSENT = object()


def load_run(run_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """(manifest, metrics) of a run directory; a ConfigError naming what is missing."""
    run_dir = Path(run_dir)
    files = {}
    for name in ("manifest", "metrics"):
        path = run_dir / f"{name}.json"
        if not path.exists():
            raise ConfigError("compare", f"{run_dir} has no {name}.json (not a finished, recorded run)")
        files[name] = json.loads(path.read_text())
    return files["manifest"], files["metrics"]


def configuration(manifest: dict[str, Any]) -> dict[str, Any]:
    """The run's settings as flat 'key' / 'type.key' entries."""
    flat = {k: manifest.get(k) for k in RUN_FIELDS}
    flat["layout"] = (manifest.get("layout") or {}).get("name")
    for kind, values in (manifest.get("parameters") or {}).items():
        for key, value in values.items():
            if key not in PER_RUN_PARAMETERS:
                flat[f"{kind}.{key}"] = value
    return flat


def differences(base: dict[str, Any], other: dict[str, Any]) -> str:
    changed = [f"{k}={set_value_text(other[k], 6) if k in other else '(absent)'}"
               for k in sorted(set(base) | set(other)) if base.get(k, _ABSENT) != other.get(k, _ABSENT)]
    return ", ".join(changed) if changed else "(same configuration)"


def _cell(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    return str(value)


def compare_table(runs: Iterable[tuple[str, dict[str, Any], dict[str, Any]]],
                  keys: tuple[str, ...] = DEFAULT_KEYS) -> str:
    """Markdown: one row per (label, manifest, metrics); the first run is the baseline. A key no run
    has is refused, unless it is one of DEFAULT_KEYS (runs recorded before the key existed: —)."""
    runs = list(runs)
    if not runs:
        raise ConfigError("compare", "needs at least one run directory")
    unknown = [k for k in keys if k not in DEFAULT_KEYS and all(k not in metrics for _, _, metrics in runs)]
    if unknown:
        raise ConfigError("compare.keys", f"no run has {', '.join(unknown)} in its metrics.json")
    base = configuration(runs[0][1])
    rows = ["| run | differs from the first | " + " | ".join(keys) + " |",
            "|---|---|" + "---|" * len(keys)]
    for i, (label, manifest, metrics) in enumerate(runs):
        what = "(baseline)" if i == 0 else differences(base, configuration(manifest))
        rows.append(f"| {label} | {what} | " + " | ".join(_cell(metrics.get(k)) for k in keys) + " |")
    return "\n".join(rows)
