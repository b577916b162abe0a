"""Robustness of the team to a plant that is not its model (``./scripts/roboat bench --only
robustness``): the plant's module mass and drag terms scaled by each of PLANT_SCALES while every
controller keeps the nominal model, for parallel3, series3 and canal65 (up to the end of its bend:
CANAL_DURATION_S), seed 1, paper noise, lockstep, recorder on, for each follower variant of
FOLLOWER_VARIANTS.

The JSON key ``robustness`` holds a list of rows (scenario, plant_scale, follower, position_rms_m,
heading_rms_deg, min_wall_clearance_m, follower_thrust_fraction, and a few more figures);
``robustness.png`` beside ``--out`` draws position and heading RMS against the scale. ``--quick``
runs the pool scenarios at 0.8, 1.0 and 1.2 for 30 s.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from roboat_bringup.orchestrator import Team
from roboat_bringup.team_plan import RunOptions
from roboat_sim.truth_model import write_scaled_module_params

PLANT_SCALES = (0.8, 0.9, 1.0, 1.1, 1.2, 1.3)
SCENARIOS = ("parallel3", "series3", "canal65")
CANAL_DURATION_S = 110.0  # the straight, the bend and the start of the second straight
# the followers' variants compared, as --set entries, both with the paper's alpha = 1 (model_scale
# 1.0): the paper's law on the model as given; the identification manoeuvre with the margin law
# (L* = 0.95; the paper's law itself for N <= 20)
FOLLOWER_VARIANTS: dict[str, tuple[str, ...]] = {
    "paper": ("follower.law=paper", "follower.model_scale=1.0", "follower.identification=none"),
    "identified": ("follower.law=margin", "follower.loop_gain=0.95", "follower.model_scale=1.0",
                   "follower.identification=manoeuvre"),
}
ROW_KEYS = ("position_rms_m", "heading_rms_deg", "max_position_error_m", "min_wall_clearance_m",
            "follower_thrust_fraction", "leader_force_sd_n", "leader_saturated_fraction",
            "consensus_force_rel_error", "messages_dropped")


def robustness_row(scenario: str, scale: float, follower: str, root: Path, duration_s: float | None) -> dict[str, Any]:
    """One run of ``scenario`` on a plant scaled by ``scale`` (mass and drag), as a table row."""
    module_file = write_scaled_module_params(None, root / f"module_x{scale:g}.yaml", scale, scale)
    sets = (f"plant.module_params_file={module_file}", *FOLLOWER_VARIANTS[follower])
    run_dir = root / f"{scenario}-x{scale:g}-{follower}"
    team = Team(RunOptions(scenario=scenario, seed=1, duration_s=duration_s, sets=sets), run_dir=run_dir, echo=None)
    summary = team.run_to_end()
    metrics = summary.metrics
    row: dict[str, Any] = {"scenario": scenario, "plant_scale": scale, "follower": follower, "ok": summary.ok,
                           "abort_reason": metrics.get("abort_reason")}
    row.update({key: metrics.get(key) for key in ROW_KEYS})
    return row


def plot(rows: list[dict[str, Any]], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for (scenario, follower) in sorted({(r["scenario"], r["follower"]) for r in rows}):
        mine = sorted((r for r in rows if r["scenario"] == scenario and r["follower"] == follower),
                      key=lambda r: r["plant_scale"])
        scales = [r["plant_scale"] for r in mine]
        for ax, key in zip(axes, ("position_rms_m", "heading_rms_deg")):
            ax.plot(scales, [r[key] if r[key] is not None else float("nan") for r in mine], marker="o",
                    label=f"{scenario}, {follower}")
    axes[0].set_ylabel("position RMS [m]")
    axes[1].set_ylabel("heading RMS [deg]")
    for ax in axes:
        ax.set_xlabel("plant mass and drag / the controllers' model")
        ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Tracking of a plant that is not its model (seed 1, paper noise, lockstep)")
    fig.savefig(path, dpi=200)
    plt.close(fig)
    return path


def run(quick: bool = False, out: Path | None = None) -> dict[str, Any]:
    scales = (0.8, 1.0, 1.2) if quick else PLANT_SCALES
    scenarios = ("parallel3", "series3") if quick else SCENARIOS
    rows = []
    with tempfile.TemporaryDirectory(prefix="roboat-bench-robustness-") as tmp:
        root = Path(tmp)
        for scenario in scenarios:
            duration = 30.0 if quick else (CANAL_DURATION_S if scenario == "canal65" else None)
            for follower in FOLLOWER_VARIANTS:
                for scale in scales:
                    rows.append(robustness_row(scenario, scale, follower, root, duration))
    result: dict[str, Any] = {"robustness": rows}
    if out is not None:
        result["robustness.png"] = str(plot(rows, out.with_name("robustness.png")))
    return result
