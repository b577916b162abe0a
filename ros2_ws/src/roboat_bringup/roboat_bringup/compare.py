"""``./scripts/roboat compare DIR [DIR ...]``: recorded runs side by side (pure: reads JSON only).

One row per run: what differs from the first run's configuration (scenario, trajectory file, seed,
noise, mode and every node parameter from ``manifest.json``) and the key figures of its
``metrics.json``, as a Markdown table, so that comparing controllers is one command and the table
says what was changed.

A DIR may be a repeat (``run --repeat K``: ``summary.json`` and ``seed-S/``): its row shows each
figure as mean ± sd over its seeds (``Spread``), its configuration is its seeds' (what differs
between them, ``seed`` and the plant's seed, as the list of their values), and a figure whose
difference from the baseline's is no larger than the two rows' sds together (the seeds' spread:
their ±1 sd bars overlap) is marked ≈, a difference these seeds do not show.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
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
WITHIN_SPREAD = "≈"
SPREAD_NOTE = (f"{WITHIN_SPREAD}: differs from the baseline by no more than the two rows' sample sds together "
               "(the seeds' spread): not a difference these seeds show")


@dataclass(frozen=True)
class Spread:
    """A figure of a repeat: mean and sample sd over its ``n`` seeds (sd None below 2)."""

    mean: float
    sd: float | None
    n: int


def is_group(run_dir: Path) -> bool:
    return (Path(run_dir) / "summary.json").exists()


def group_manifest(manifests: list[dict[str, Any]]) -> dict[str, Any]:
    """The first seed's manifest, with every run field and parameter that differs between the
    seeds (``seed``, the plant's ``seed``) as the list of their values."""
    merged = dict(manifests[0])
    for key in RUN_FIELDS:
        values = [m.get(key) for m in manifests]
        if any(v != values[0] for v in values):
            merged[key] = values
    parameters = {}
    for kind, own in (merged.get("parameters") or {}).items():
        parameters[kind] = dict(own)
        for key, value in own.items():
            values = [(m.get("parameters") or {}).get(kind, {}).get(key) for m in manifests]
            if any(v != value for v in values):
                parameters[kind][key] = values
    merged["parameters"] = parameters
    return merged


def load_group(run_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """(manifest, metrics) of a repeat directory: its good seeds' manifests as one
    (``group_manifest``), and a Spread for every metric of its summary.json."""
    run_dir = Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    seeds = summary.get("seeds_ok") or []
    if not seeds:
        raise ConfigError("compare", f"{run_dir}: no seed of the repeat ran ok (summary.json)")
    manifests = []
    for seed in seeds:
        path = run_dir / f"seed-{seed}" / "manifest.json"
        if not path.exists():
            raise ConfigError("compare", f"{run_dir} has no seed-{seed}/manifest.json")
        manifests.append(json.loads(path.read_text()))
    manifest = group_manifest(manifests)
    metrics = {key: Spread(stat["mean"], stat.get("sd"), int(stat.get("n", 0)))
               for key, stat in (summary.get("metrics") or {}).items() if stat.get("mean") is not None}
    return manifest, metrics


def load_entry(run_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """A run directory or a repeat directory."""
    return load_group(run_dir) if is_group(run_dir) else load_run(run_dir)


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


def entry_label(run_dir: Path, manifest: dict[str, Any]) -> str:
    """The directory's name; a repeat's with its seeds."""
    seeds = manifest.get("seed")
    if isinstance(seeds, list):
        return f"{Path(run_dir).name} (seeds {set_value_text(seeds)})"
    return Path(run_dir).name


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


def number_text(value: float | None, digits: int = 3) -> str:
    """``digits`` significant digits, a large number whole; — for none."""
    if value is None:
        return "—"
    return f"{value:.{digits}g}" if abs(value) < 10**digits else f"{value:.0f}"


def mean_sd_text(mean: float | None, sd: float | None) -> str:
    """'0.0508 ± 0.0031' (the sd to 2 significant digits); the mean alone without an sd."""
    return number_text(mean) if sd is None else f"{number_text(mean)} ± {number_text(sd, 2)}"


def _cell(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, Spread):
        return mean_sd_text(value.mean, value.sd)
    if isinstance(value, float):
        return number_text(value)
    return str(value)


def _mean_sd(value: Any) -> tuple[float, float | None] | None:
    """(mean, sd) of a figure: a single run's number has no sd."""
    if isinstance(value, Spread):
        return value.mean, value.sd
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value), None
    return None


def within_spread(base: Any, other: Any) -> bool:
    """|mean - base mean| <= sd + base sd, when at least one of them has an sd (a repeat)."""
    a, b = _mean_sd(base), _mean_sd(other)
    if a is None or b is None or (a[1] is None and b[1] is None):
        return False
    return abs(b[0] - a[0]) <= (a[1] or 0.0) + (b[1] or 0.0)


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
    base_metrics = runs[0][2]
    rows = ["| run | differs from the first | " + " | ".join(keys) + " |",
            "|---|---|" + "---|" * len(keys)]
    marked = False
    for i, (label, manifest, metrics) in enumerate(runs):
        what = "(baseline)" if i == 0 else differences(base, configuration(manifest))
        cells = []
        for k in keys:
            cell = _cell(metrics.get(k))
            if i > 0 and within_spread(base_metrics.get(k), metrics.get(k)):
                cell, marked = f"{cell} {WITHIN_SPREAD}", True
            cells.append(cell)
        rows.append(f"| {label} | {what} | " + " | ".join(cells) + " |")
    if any(isinstance(v, Spread) for _, _, metrics in runs for v in metrics.values()):
        rows += ["", "mean ± sd: a repeat's seeds (sample sd)" + (f"; {SPREAD_NOTE}" if marked else "")]
    return "\n".join(rows)
